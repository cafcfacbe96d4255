"""Biot-Savart kernels for straight vortex segments (numba, private) and their wrappers.

A segment runs from ``A`` to ``B`` with circulation ``Gamma`` (right-hand rule about
A->B). Its induced velocity at ``P`` is (Katz & Plotkin, Eq. 10.115)

    v = Gamma/(4 pi) (r1 x r2)/|r1 x r2|^2 * r0 . (r1/|r1| - r2/|r2|),
    r0 = B - A, r1 = P - A, r2 = P - B,

regularised with the Vatistas n = 2 core of radius ``r_c``: the factor D^2/sqrt(D^4 +
r_c^4) with D the distance of P from the segment (from its line, h, where P projects inside
it, so that there ``v ~ (r1 x r2) / sqrt(|r1 x r2|^4 + r_c^4 |r0|^4)``; from the nearer end
beyond it). Measured from the segment, the core damps only segments within a few r_c of P
(1 - factor < r_c^4 / (2 D^4)), so a far-field expansion may drop it (uvlm.treecode); a core
measured from the line would also damp distant segments nearly collinear with P. Points on
the segment line get zero velocity, also for ``r_c = 0``.

Segment arrays are passed as (3, S) structure-of-arrays so the inner loop vectorises;
the wrappers below take and return (n, 3) arrays. Units: m, m^2/s, m/s.
"""
import numba as nb
import numpy as np

_INV_FOUR_PI = 1.0 / (4.0 * np.pi)
_TINY = 1e-300
_ON_LINE = 1e-16  # (h / |r0|)^2 below which P is on the segment line
# point-segment pairs above which induced_velocity runs threaded (1.25-1.9x faster on 2 cores from
# 3e6 pairs, bench/bench_cold_start.py; a launch stalls when the cores are busy); below, one thread:
# a run that stays below compiles no parallel kernel and starts no thread pool
PARALLEL_PAIRS = 500_000


@nb.njit(cache=True, fastmath=True, inline="always")
def segment_factor(px, py, pz, ax, ay, az, rx, ry, rz, l4, rc4):
    """(r1 x r2) and the scalar multiplying it for a unit-circulation segment.

    Written with a single division: (r0.r1 |r2| - r0.r2 |r1|) / (|r1||r2| sqrt(...)); beyond the
    segment's ends the core's D^2 is the nearer end's |r|^2 (module docstring) and the numerator
    takes its cancellation-free form (comment below).
    """
    r1x = px - ax
    r1y = py - ay
    r1z = pz - az
    r2x = r1x - rx
    r2y = r1y - ry
    r2z = r1z - rz
    cx = r1y * r2z - r1z * r2y
    cy = r1z * r2x - r1x * r2z
    cz = r1x * r2y - r1y * r2x
    c2 = cx * cx + cy * cy + cz * cz
    n1s = r1x * r1x + r1y * r1y + r1z * r1z
    n2s = r2x * r2x + r2y * r2y + r2z * r2z
    n1 = np.sqrt(n1s)
    n2 = np.sqrt(n2s)
    d1 = rx * r1x + ry * r1y + rz * r1z
    d2 = rx * r2x + ry * r2y + rz * r2z
    # where P projects inside the segment the core's D = h (D^4 = c2^2 / l4); beyond an end D^2 = m,
    # the nearer end's |r|^2, and num = d1 n2 - d2 n1 = c2 (d1 + d2) / (d1 n2 + d2 n1) (d1, d2 of one
    # sign: no cancellation near the line's extension, where num and c2 both vanish)
    m = min(n1s, n2s)
    inside = (d1 > 0.0) & (d2 < 0.0)
    top = d1 * n2 - d2 * n1 if inside else (d1 + d2) * m
    root = c2 * c2 + rc4 * l4 if inside else m * m + rc4
    bottom = n1 * n2 if inside else (d1 * n2 + d2 * n1) * n1 * n2
    f = top / (bottom * np.sqrt(root) + _TINY)  # one square root, one division
    # |r1 x r2|^2 = h^2 |r0|^2 and l4 = |r0|^4
    return cx, cy, cz, (f if c2 > _ON_LINE * l4 else 0.0)


@nb.njit(fastmath=True, inline="always")
def _velocity_at(px, py, pz, A, R, l4, Gamma, rc4):
    """sum_s v(P; segment s) times 4 pi at one point P = (px, py, pz)."""
    ux = 0.0
    uy = 0.0
    uz = 0.0
    for s in range(Gamma.shape[0]):
        cx, cy, cz, f = segment_factor(px, py, pz, A[0, s], A[1, s], A[2, s],
                                       R[0, s], R[1, s], R[2, s], l4[s], rc4)
        f *= Gamma[s]
        ux += f * cx
        uy += f * cy
        uz += f * cz
    return ux, uy, uz


@nb.njit(cache=True, fastmath=True, parallel=True)
def _velocity_from_segments(P, A, R, l4, Gamma, rc4, out):
    """out[t] = sum_s v(P[t]; segment s); P (T,3), A (3,S) start, R = B - A (3,S), l4 = |R|^4."""
    for t in nb.prange(P.shape[0]):
        ux, uy, uz = _velocity_at(P[t, 0], P[t, 1], P[t, 2], A, R, l4, Gamma, rc4)
        out[t, 0] = ux * _INV_FOUR_PI
        out[t, 1] = uy * _INV_FOUR_PI
        out[t, 2] = uz * _INV_FOUR_PI


@nb.njit(cache=True, fastmath=True)
def _velocity_from_segments_serial(P, A, R, l4, Gamma, rc4, out):
    """``_velocity_from_segments`` in one thread, for small sums (no thread start, no parallel compile)."""
    for t in range(P.shape[0]):
        ux, uy, uz = _velocity_at(P[t, 0], P[t, 1], P[t, 2], A, R, l4, Gamma, rc4)
        out[t, 0] = ux * _INV_FOUR_PI
        out[t, 1] = uy * _INV_FOUR_PI
        out[t, 2] = uz * _INV_FOUR_PI


@nb.njit(cache=True, fastmath=True)
def _normal_influence(P, n, A, R, l4, plus, minus, rc4, out):
    """out[t, k, plus[s]] += n[t, k] . v(P[t]; unit segment s) and out[t, k, minus[s]] -= the same
    (a lattice line between two rings) for the K directions n[t, k]; a column < 0 is skipped.
    Serial: a prange loop ran 4x slower on the 8 x 32 plate's matrix (256 x 1024 segments, loaded machine)."""
    S = plus.shape[0]
    K = n.shape[1]
    for t in range(P.shape[0]):
        px = P[t, 0]
        py = P[t, 1]
        pz = P[t, 2]
        for s in range(S):
            cx, cy, cz, f = segment_factor(px, py, pz, A[0, s], A[1, s], A[2, s],
                                           R[0, s], R[1, s], R[2, s], l4[s], rc4)
            f *= _INV_FOUR_PI
            a = plus[s]
            b = minus[s]
            for k in range(K):
                v = f * (n[t, k, 0] * cx + n[t, k, 1] * cy + n[t, k, 2] * cz)
                if a >= 0:
                    out[t, k, a] += v
                if b >= 0:
                    out[t, k, b] -= v


def _prepare(A, B):
    """Segment starts A (3,S), directions R = B - A (3,S) and |R|^4 (S,)."""
    A = np.asarray(A, dtype=float).reshape(-1, 3)
    R = np.asarray(B, dtype=float).reshape(-1, 3) - A
    l2 = np.einsum("ij,ij->i", R, R)
    return np.ascontiguousarray(A.T), np.ascontiguousarray(R.T), l2 * l2


def induced_velocity(P, A, B, Gamma, core_radius):
    """Velocity (T, 3) [m/s] induced at points P (T, 3) by segments A->B (S, 3) of circulation Gamma (S,).

    Segments of zero circulation (e.g. the lines between wake rows of equal strength) are skipped.
    """
    P = np.ascontiguousarray(P, dtype=float).reshape(-1, 3)
    out = np.empty_like(P)
    Gamma = np.asarray(Gamma, dtype=float)
    carrying = Gamma != 0.0
    if not carrying.any():
        out[:] = 0.0
        return out
    A, B = np.asarray(A, dtype=float).reshape(-1, 3), np.asarray(B, dtype=float).reshape(-1, 3)
    A, B, Gamma = A[carrying], B[carrying], Gamma[carrying]
    kernel = _velocity_from_segments if P.shape[0] * Gamma.size > PARALLEL_PAIRS else _velocity_from_segments_serial
    kernel(P, *_prepare(A, B), Gamma, float(core_radius) ** 4, out)
    return out


def normal_influence_matrix(P, n, A, B, column, n_columns, core_radius, column_minus=None):
    """Matrix (T, n_columns): column c holds n . v at P induced by all segments with ``column == c``
    minus that of the segments with ``column_minus == c`` (default: none), unit circulation.

    Used for the aerodynamic influence coefficients A_b of Eq. (2): pass the four
    segments of every ring with the ring index as column (``ring_segments``), or every lattice
    line once with the rings on its two sides (``ring_lines``).
    """
    n = np.ascontiguousarray(n, dtype=float).reshape(-1, 1, 3)
    return _influence(P, n, A, B, column, n_columns, core_radius, column_minus)[:, 0]


def velocity_influence_matrix(P, A, B, column, n_columns, core_radius):
    """Matrix (T, 3, n_columns): column c holds the velocity at P induced by all segments with
    ``column == c``, unit circulation (components of the segments' frame)."""
    P = np.asarray(P, dtype=float).reshape(-1, 3)
    return _influence(P, np.broadcast_to(np.eye(3), (P.shape[0], 3, 3)), A, B, column, n_columns, core_radius)


def _influence(P, n, A, B, column, n_columns, core_radius, column_minus=None):
    """(T, K, n_columns) influence of unit segments on the K directions n (T, K, 3) at P."""
    P = np.ascontiguousarray(P, dtype=float).reshape(-1, 3)
    n = np.ascontiguousarray(n, dtype=float)
    column = np.ascontiguousarray(column, dtype=np.int64)
    minus = np.full_like(column, -1) if column_minus is None else np.ascontiguousarray(column_minus, dtype=np.int64)
    out = np.zeros((P.shape[0], n.shape[1], int(n_columns)))
    if column.size:
        _normal_influence(P, n, *_prepare(A, B), column, minus, float(core_radius) ** 4, out)
    return out


def ring_segments(X):
    """The four segments of every ring of a corner grid X (R+1, C+1, 3).

    Ring (r, c) has corners 0:(r,c) 1:(r,c+1) 2:(r+1,c+1) 3:(r+1,c), circulation
    0->1->2->3->0. Returns A, B (R*C*4, 3) and the ring index (R*C*4,) of each segment.
    """
    c0 = X[:-1, :-1]
    c1 = X[:-1, 1:]
    c2 = X[1:, 1:]
    c3 = X[1:, :-1]
    A = np.stack([c0, c1, c2, c3], axis=2).reshape(-1, 3)
    B = np.stack([c1, c2, c3, c0], axis=2).reshape(-1, 3)
    ring = np.repeat(np.arange(c0.shape[0] * c0.shape[1]), 4)
    return A, B, ring


def ring_lines(X, ring_column):
    """Every lattice line of a ring grid X (R+1, C+1, 3) once, with the columns of the rings on its two
    sides: A, B (L, 3), plus, minus (L,) such that a unit circulation of column c is the sum of the
    lines with plus == c minus those with minus == c (-1: no ring on that side). ``ring_column``
    (R, C) int gives each ring's column; a line between two rings of one column cancels and is left
    out (the lines between the rows of a steady wake strip). About half the segments of
    ``ring_segments``: spanwise lines (r, c)->(r, c+1) carry +ring (r, c) and -ring (r-1, c),
    chordwise lines (r, c)->(r+1, c) +ring (r, c-1) and -ring (r, c) (the orientation of ring_segments).
    """
    R, C = ring_column.shape
    pad = np.full((R + 2, C + 2), -1, dtype=np.int64)
    pad[1:-1, 1:-1] = ring_column
    plus = np.concatenate([pad[1:, 1:-1].ravel(), pad[1:-1, :-1].ravel()])
    minus = np.concatenate([pad[:-1, 1:-1].ravel(), pad[1:-1, 1:].ravel()])
    A = np.concatenate([X[:, :-1].reshape(-1, 3), X[:-1, :].reshape(-1, 3)])
    B = np.concatenate([X[:, 1:].reshape(-1, 3), X[1:, :].reshape(-1, 3)])
    keep = plus != minus
    return A[keep], B[keep], plus[keep], minus[keep]


def grid_segments(X, Gamma, Gamma_upstream=None):
    """Unique segments of a ring grid with their net circulation.

    X (R+1, C+1, 3) corners, Gamma (R, C) ring circulations; ``Gamma_upstream`` (C,)
    is the circulation of rings ahead of row 0 (default 0). Returns a pair of
    (A, B, Gamma_segment) tuples: the C-direction ("spanwise") lines and the
    R-direction ("chordwise"/streamwise) lines.
    """
    R, C = Gamma.shape
    up = np.zeros(C) if Gamma_upstream is None else Gamma_upstream
    padded = np.concatenate([up[None, :], Gamma, np.zeros((1, C))], axis=0)
    span = (X[:, :-1].reshape(-1, 3), X[:, 1:].reshape(-1, 3),
            (padded[1:] - padded[:-1]).ravel())
    side = np.concatenate([np.zeros((R, 1)), Gamma, np.zeros((R, 1))], axis=1)
    chord = (X[:-1, :].reshape(-1, 3), X[1:, :].reshape(-1, 3),
             (side[:, :-1] - side[:, 1:]).ravel())
    return span, chord


def concat_segments(parts):
    """Concatenate a list of (A, B, Gamma) tuples into one (A, B, Gamma)."""
    if not parts:
        return np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0)
    return tuple(np.concatenate([p[k] for p in parts]) for k in range(3))
