"""Treecode (Barnes-Hut) summation of the segment Biot-Savart sum, and the direct/tree choice.

The velocity of S segments at T points (kernels.induced_velocity) costs T x S kernel
evaluations; the treecode costs about T log S cluster evaluations plus T x (leaf size) exact ones
(Barnes & Hut, Nature 324, 1986; the Cartesian Taylor treecode of Lindsay & Krasny, "A particle
method and adaptive treecode for vortex sheet motion in three-dimensional flow", J. Comput. Phys.
172, 2001, here with straight segments as the sources):

* Tree. A kd-tree of the segments' midpoints, split at the median of the longest side down to
  ``leaf`` segments, built in numba at every call. Node j has a centre c (its segments' box
  centre), a radius rho (farthest segment end from c) and the moments of its vector charges
  Gamma dl (R = B - A),

      M_k,m = sum over its segments and their Gauss points y (weights w) of w Gamma R_m (y - c)^k,

  multi-indices k with |k| <= p (order p = ORDER; p // 2 + 1 Gauss points are exact for a straight
  segment's moments of degree p).
* Far field. A segment's uncored velocity is the curl of its vector potential,
  u = curl int Gamma dl / (4 pi |x - y|) (Katz & Plotkin Eq. 2.68). With the Taylor coefficients
  a_k(x - c) of 1/|x - y| in y about c (1/|x - y| = sum_k a_k (y - c)^k, from Lindsay & Krasny's
  recurrence) the node's potential is psi_m = sum_k a_k M_k,m / (4 pi) and, since
  d a_k / d x_l = -(k_l + 1) a_(k + e_l),

      4 pi u_i = -eps_ilm sum_k (k_l + 1) a_(k + e_l) M_k,m,

  with error O((rho / |x - c|)^(p + 1)) of the node's velocity. A node is far from x when
  rho < theta |x - c| (Barnes & Hut's criterion: the node's size against its distance only) and
  its segments (inside the ball rho about c) are at least ``near_core`` r_c away. A far node
  with rho / |x - c| = q takes the lowest order p' with q^(p' + 1) <= theta^(p + 1) (the same
  error bound; 19 % less CPU time at 1e4 wake panels).
* Near field. The leaves that are not far, exactly with the cored kernel (kernels.segment_factor).

The core (kernels: Vatistas, measured from the segment) scales a segment's velocity by
D^2 / sqrt(D^4 + r_c^4), D the distance of x from the segment; the far field leaves it out. For
D > near_core r_c = 10 r_c the factor differs from 1 by less than 1 / (2 near_core^4) = 5e-5, so
leaving it out changes each far node's velocity by less than 5e-5 of it, below issue 15's 1e-4
(measured: the near-core radius 10, 20 or 40 r_c gives the same error). Relative error
max|u_tree - u_direct| / max|u_direct| at theta = THETA, p = ORDER: 6e-6 .. 3e-5 (module tests,
bench/bench_wake_summation.py; docs/uvlm.md, Free-wake summation).
"""
import numba as nb
import numpy as np

from sharpfmu.uvlm import kernels

THETA = 0.3       # acceptance: cluster radius < THETA x distance
ORDER = 5         # Taylor order of the far field
LEAF = 32         # segments per leaf
NEAR_CORE = 10.0  # far clusters are at least this many core radii from the target
_INV_FOUR_PI = 1.0 / (4.0 * np.pi)
_TINY = 1e-300
_STACK = 128      # traversal stack (depth of a tree of 1e9 segments is 27)


@nb.njit(cache=True)
def _build(Mid, leaf):
    """kd-tree of the points Mid (S, 3): permutation (S,), node ranges lo, hi and children
    (-1 for a leaf), the root is node 0."""
    S = Mid.shape[0]
    n_max = 2 * (S // max(leaf // 2, 1) + 1)
    perm = np.arange(S)
    lo = np.zeros(n_max, np.int64)
    hi = np.zeros(n_max, np.int64)
    child = -np.ones((n_max, 2), np.int64)
    hi[0] = S
    n = 1
    stack = np.zeros(_STACK, np.int64)
    top = 1
    while top > 0:
        top -= 1
        k = stack[top]
        a, b = lo[k], hi[k]
        if b - a <= leaf:
            continue
        idx = perm[a:b]
        ext = np.zeros(3)
        for d in range(3):
            ext[d] = Mid[idx, d].max() - Mid[idx, d].min()
        axis = np.argmax(ext)
        idx[:] = idx[np.argsort(Mid[idx, axis])]
        half = a + (b - a) // 2
        child[k, 0], child[k, 1] = n, n + 1
        lo[n], hi[n], lo[n + 1], hi[n + 1] = a, half, half, b
        stack[top], stack[top + 1] = n, n + 1
        top += 2
        n += 2
    return perm, lo[:n], hi[:n], child[:n]


def _multi_indices(order):
    """Multi-indices k (n, 3) with |k| <= order + 1, by increasing |k|, and the tables of the
    recurrence and the curl: row of k - e_i (n, 3) and of k - 2 e_i (n, 3) (n: none, a zero
    coefficient appended to the n), row of k + e_l (n_moments, 3) for the n_moments rows with |k| <= order."""
    k = np.array([(a, b, n - a - b) for n in range(order + 2) for a in range(n, -1, -1) for b in range(n - a, -1, -1)],
                 dtype=np.int64)
    row = {tuple(x): i for i, x in enumerate(k)}
    e = np.eye(3, dtype=np.int64)
    minus1 = np.array([[row.get(tuple(x - e[i]), len(k)) for i in range(3)] for x in k])
    minus2 = np.array([[row.get(tuple(x - 2 * e[i]), len(k)) for i in range(3)] for x in k])
    n_moments = int(np.sum(k.sum(axis=1) <= order))
    plus1 = np.array([[row[tuple(x + e[i])] for i in range(3)] for x in k[:n_moments]])
    return k, minus1, minus2, plus1


@nb.njit(cache=True)
def _moments(A, R, Gamma, lo, hi, s_q, w_q, k, minus1, n_moments):
    """Centre (n, 3), radius (n,) and moments M (n, n_moments, 3) of every node: M_k,m = sum over
    the Gauss points y (s_q, w_q) of its segments A, R, Gamma (tree order) of w Gamma R_m (y - c)^k."""
    n = lo.shape[0]
    c = np.zeros((n, 3))
    rho = np.zeros(n)
    M = np.zeros((n, n_moments, 3))
    power = np.empty(n_moments)
    first = np.argmax(k[:n_moments] > 0, axis=1)  # power_k = power_(k - e_d) delta_d, d the first k_d > 0
    for j in range(n):
        a, b = lo[j], hi[j]
        for d in range(3):
            e0 = min(A[a:b, d].min(), (A[a:b, d] + R[a:b, d]).min())
            e1 = max(A[a:b, d].max(), (A[a:b, d] + R[a:b, d]).max())
            c[j, d] = 0.5 * (e0 + e1)
        for s in range(a, b):
            for end in (0.0, 1.0):
                r2 = 0.0
                for d in range(3):
                    r2 += (A[s, d] + end * R[s, d] - c[j, d]) ** 2
                rho[j] = max(rho[j], np.sqrt(r2))
            for q in range(s_q.shape[0]):
                dx = A[s, 0] + s_q[q] * R[s, 0] - c[j, 0]
                dy = A[s, 1] + s_q[q] * R[s, 1] - c[j, 1]
                dz = A[s, 2] + s_q[q] * R[s, 2] - c[j, 2]
                power[0] = 1.0
                for i in range(1, n_moments):
                    d = first[i]
                    power[i] = power[minus1[i, d]] * (dx if d == 0 else (dy if d == 1 else dz))
                g = w_q[q] * Gamma[s]
                for i in range(n_moments):
                    M[j, i, 0] += g * R[s, 0] * power[i]
                    M[j, i, 1] += g * R[s, 1] * power[i]
                    M[j, i, 2] += g * R[s, 2] * power[i]
    return c, rho, M


@nb.njit(fastmath=True, inline="always")
def _far(rx, ry, rz, M, n_coefficients, n_moments, k, minus1, minus2, plus1, c1, c2, a):
    """4 pi times the velocity at r = x - c of one node's expansion (module docstring): a (n + 1,) scratch
    receives the Taylor coefficients a_k of 1/|x - y| (Lindsay & Krasny 2001, Eq. 21 recurrence),
    c1, c2 (n,) = (2|k| - 1)/|k|, (|k| - 1)/|k|; only the first n_coefficients and n_moments rows
    (an expansion of lower order: rows are by increasing |k|)."""
    r2 = rx * rx + ry * ry + rz * rz
    inv2 = 1.0 / r2
    a[0] = np.sqrt(inv2)
    a[k.shape[0]] = 0.0
    for i in range(1, n_coefficients):
        s1 = rx * a[minus1[i, 0]] + ry * a[minus1[i, 1]] + rz * a[minus1[i, 2]]
        s2 = a[minus2[i, 0]] + a[minus2[i, 1]] + a[minus2[i, 2]]
        a[i] = (c1[i] * s1 - c2[i] * s2) * inv2
    ux = 0.0
    uy = 0.0
    uz = 0.0
    for i in range(n_moments):  # u_i = -eps_ilm sum_k (k_l + 1) a_(k + e_l) M_k,m
        gx = (k[i, 0] + 1) * a[plus1[i, 0]]
        gy = (k[i, 1] + 1) * a[plus1[i, 1]]
        gz = (k[i, 2] + 1) * a[plus1[i, 2]]
        ux -= gy * M[i, 2] - gz * M[i, 1]
        uy -= gz * M[i, 0] - gx * M[i, 2]
        uz -= gx * M[i, 1] - gy * M[i, 0]
    return ux, uy, uz


@nb.njit(cache=True, fastmath=True)
def _evaluate(P, A, R, l4, Gamma, rc4, lo, hi, child, c, rho, M, k, minus1, minus2, plus1, c1, c2, theta, near_core,
              out):
    """out[t] = velocity at P[t] (T, 3) of the tree's segments: far nodes by their expansion,
    near leaves exactly (module docstring). A far node with rho / |r| = q < theta takes the lowest
    order p' whose error bound q^(p' + 1) is within the bound theta^(p + 1) of the full order p."""
    order = 0
    while k[plus1.shape[0] - 1].sum() > order:
        order += 1
    n_rows = np.zeros(order + 2, np.int64)  # rows with |k| <= j
    for i in range(k.shape[0]):
        n_rows[k[i].sum():] += 1
    log_bound = (order + 1) * np.log(theta)
    theta2 = theta * theta
    stack = np.empty(_STACK, np.int64)
    a = np.empty(k.shape[0] + 1)
    for t in range(P.shape[0]):
        px, py, pz = P[t, 0], P[t, 1], P[t, 2]
        ux = 0.0
        uy = 0.0
        uz = 0.0
        stack[0] = 0
        top = 1
        while top > 0:
            top -= 1
            j = stack[top]
            rx, ry, rz = px - c[j, 0], py - c[j, 1], pz - c[j, 2]
            d2 = rx * rx + ry * ry + rz * rz
            gap = np.sqrt(d2) - rho[j]
            if rho[j] * rho[j] < theta2 * d2 and gap > near_core:
                q2 = rho[j] * rho[j] / d2
                p = min(order, max(1, int(np.ceil(2.0 * log_bound / np.log(q2 + _TINY))) - 1))
                vx, vy, vz = _far(rx, ry, rz, M[j], n_rows[p + 1], n_rows[p], k, minus1, minus2, plus1, c1, c2, a)
                ux += vx
                uy += vy
                uz += vz
            elif child[j, 0] < 0:
                for s in range(lo[j], hi[j]):
                    cx, cy, cz, f = kernels.segment_factor(px, py, pz, A[s, 0], A[s, 1], A[s, 2],
                                                           R[s, 0], R[s, 1], R[s, 2], l4[s], rc4)
                    f *= Gamma[s]
                    ux += f * cx
                    uy += f * cy
                    uz += f * cz
            else:
                stack[top], stack[top + 1] = child[j, 0], child[j, 1]
                top += 2
        out[t, 0] = ux * _INV_FOUR_PI
        out[t, 1] = uy * _INV_FOUR_PI
        out[t, 2] = uz * _INV_FOUR_PI


def tree_velocity(P, A, B, Gamma, core_radius, theta=THETA, order=ORDER, leaf=LEAF, near_core=NEAR_CORE):
    """Velocity (T, 3) [m/s] at P (T, 3) of segments A->B (S, 3), Gamma (S,), by the treecode."""
    P = np.ascontiguousarray(P, dtype=float).reshape(-1, 3)
    A = np.asarray(A, dtype=float).reshape(-1, 3)
    R = np.asarray(B, dtype=float).reshape(-1, 3) - A
    perm, lo, hi, child = _build(np.ascontiguousarray(A + 0.5 * R), int(leaf))
    A, R, Gamma = (np.ascontiguousarray(x[perm]) for x in (A, R, np.asarray(Gamma, dtype=float)))
    l2 = np.einsum("ij,ij->i", R, R)
    out = np.empty_like(P)
    k, minus1, minus2, plus1 = _multi_indices(int(order))
    x_q, w_q = np.polynomial.legendre.leggauss(order // 2 + 1)  # exact for the moments' degree <= order
    moments = _moments(A, R, Gamma, lo, hi, 0.5 * (x_q + 1.0), 0.5 * w_q, k, minus1, plus1.shape[0])
    n = np.maximum(k.sum(axis=1), 1).astype(float)
    _evaluate(P, A, R, l2 * l2, Gamma, float(core_radius) ** 4, lo, hi, child, *moments, k, minus1, minus2, plus1,
              (2 * n - 1) / n, (n - 1) / n, float(theta), near_core * float(core_radius), out)
    return out


def induced_velocity(P, A, B, Gamma, core_radius, method="auto", min_pairs=0):
    """kernels.induced_velocity (T, 3) [m/s] summed by method 'direct', 'tree', or 'auto': the tree
    when T x S >= min_pairs (segments of zero circulation are left out first)."""
    P = np.asarray(P, dtype=float).reshape(-1, 3)
    Gamma = np.asarray(Gamma, dtype=float)
    carrying = Gamma != 0.0
    n_pairs = P.shape[0] * int(carrying.sum())
    if method == "direct" or n_pairs == 0 or (method == "auto" and n_pairs < min_pairs):
        return kernels.induced_velocity(P, A, B, Gamma, core_radius)
    A, B = np.asarray(A, dtype=float).reshape(-1, 3), np.asarray(B, dtype=float).reshape(-1, 3)
    return tree_velocity(P, A[carrying], B[carrying], Gamma[carrying], core_radius)
