"""Numba kernels: element and nodal residuals of Eq. (31) and their complex-step Jacobians.

Residual convention ``r = Q_inertia + Q_gyr + Q_stif - Q_ext`` (Eq. 31), per node
``[r_R (3, in a), r_Psi (3, conjugate to the CRV)]`` and rigid-body rows
``[r_v, r_omega]`` (3 + 3, in a) of frame a:

* internal forces from the strains of Eqs. (10)-(12) (``strains_B``) and Eq. (18), with
  the variations ``d(C^{Ba} R') = C^{Ba} dR' + (C^{Ba} R')~ T dPsi`` and
  ``d(T Psi') = T dPsi' + A dPsi``;
* section inertia ``(d/dt + Omega~) P_B`` and ``(d/dt + Omega~) H_B + V~ P_B`` with the
  momenta of Eq. (19) and the velocities of Eq. (14) (``crv_kernels.section_velocities``),
  weighted by ``dR`` and by the virtual rotation ``dPhi_B = T dPsi`` (Eq. 25);
* rigid-body rows ``(d/dt + omega~) P_a - F_a`` and ``(d/dt + omega~) H_a + v~ P_a - M_a``
  (Eq. 27 with the momenta of Eq. 26 about the origin of a; ``v~ P_a`` because that
  origin moves).

Each Jacobian column is one complex-step evaluation of the element with a perturbation
``(dq, dqd, dqdd) = (c_q, c_qd, c_qdd) i h`` of one local DOF (rigid DOFs: ``(dv, dv_dot)
= (c_qd, c_qdd) i h``), exact to round-off.
"""
import numpy as np
from numba import njit

from sharpfmu.common.crv_kernels import (add, axpy, coefficients, cross, dtan, dtan_t, equivalent_near, rot, rot_t,
                                         scale, section_velocities, sub, tan, tan_t)

_H = 1e-30
# compiled functions of their own, linked and partly inlined by LLVM: numba's inline="always"
# (kept for the one-line accessors below) retypes a body at every call site: the Table 1 frame's
# first run compiled 41 s (CPU) with it, 26 s without (bench/bench_cold_start.py --baseline), for
# a Jacobian 15-19 % faster (HALE wing, 32 elements); inlining only part of the CRV operators
# buys at most 6 % (bench/bench_inline.py, docs/running.md). error_model="numpy": no
# ZeroDivisionError branches.
_J = dict(cache=True, error_model="numpy")


@njit(**_J)
def _mv6(M, a, b):
    """``M [a; b]`` for a 6x6 array M and 3-tuples a, b; returns two 3-tuples."""
    return ((_dot6(M, 0, a, b), _dot6(M, 1, a, b), _dot6(M, 2, a, b)),
            (_dot6(M, 3, a, b), _dot6(M, 4, a, b), _dot6(M, 5, a, b)))


@njit(inline="always")
def _dot6(M, i, a, b):
    return M[i, 0] * a[0] + M[i, 1] * a[1] + M[i, 2] * a[2] + M[i, 3] * b[0] + M[i, 4] * b[1] + M[i, 5] * b[2]


@njit(inline="always")
def _row(X, i, k):
    """3-tuple ``X[i, k:k+3]``."""
    return (X[i, k], X[i, k + 1], X[i, k + 2])


@njit(inline="always")
def _acc(r, k, x):
    r[k] += x[0]
    r[k + 1] += x[1]
    r[k + 2] += x[2]


@njit(**_J)
def strains_B(co, Psi, Psi_p, Rp_a, R0p_a):
    """Eqs. (10)-(12) at one point, the allocation-free twin of ``element.strains_B``:
    ``(C^{Ba} R_a', gamma, kappa)`` (C^{Ba} R_a' for the variation of gamma) from
    ``co = coefficients(Psi)``."""
    CRp = rot_t(co, Psi, Rp_a)
    return CRp, sub(CRp, R0p_a), tan(co, Psi, Psi_p)


@njit(**_J)
def section_dynamics(Psi, R, Rd, Rdd, Psid, Psidd, MB, rb, g_a):
    """Inertia minus gravity per unit length (or per point mass) in the node triad B.

    Returns ``(co, e_lin, e_ang)`` (``co`` the CRV coefficients of Psi) with
    ``e_lin = dP/dt + Omega~P - f_g`` and ``e_ang = dH/dt + Omega~H + V~P - m_g``;
    ``rb = [v_a, omega_a, v_a_dot, omega_a_dot]`` (12,).
    """
    v, w, vd, wd = _row(rb, 0, 0), _row(rb, 0, 3), _row(rb, 0, 6), _row(rb, 0, 9)
    co = coefficients(Psi)
    V, Omega, omega_rel, w_B = section_velocities(co, Psi, R, Rd, Psid, v, w)
    V_dot = sub(rot_t(co, Psi, add(add(add(Rdd, cross(wd, R)), cross(w, Rd)), vd)), cross(omega_rel, V))
    Omega_dot = add(add(dtan(co, Psi, Psid, Psid), tan(co, Psi, Psidd)),
                    sub(rot_t(co, Psi, wd), cross(omega_rel, w_B)))
    P, H = _mv6(MB, V, Omega)
    P_dot, H_dot = _mv6(MB, V_dot, Omega_dot)
    f_g, m_g = _mv6(MB, rot_t(co, Psi, g_a), (0j, 0j, 0j))
    e_lin = sub(add(P_dot, cross(Omega, P)), f_g)
    e_ang = sub(add(add(H_dot, cross(Omega, H)), cross(V, P)), m_g)
    return co, e_lin, e_ang


@njit(**_J)
def _element(Ns, dNs, wJs, SB, R0p, Nm, wJm, MB, q, qd, qdd, rb, g_a, r, Psi_work, stiffness):
    """Residual of one element into r (6 nn + 6, zeroed here); nodal arrays (nn, 6);
    ``Psi_work`` (nn, 3) receives the element-continuous CRVs; ``stiffness``: include the
    internal forces (off: inertia and gravity only)."""
    nn = q.shape[0]
    r[:] = 0
    ref = _row(q, 0, 3)
    for j in range(nn):  # by component (see element_blocks)
        Psi_work[j, 0], Psi_work[j, 1], Psi_work[j, 2] = equivalent_near(_row(q, j, 3), ref)
    z = (0j, 0j, 0j)
    for g in range(Ns.shape[0] if stiffness else 0):
        Pg, Pp, Rp = z, z, z
        for j in range(nn):
            Pg = axpy(Ns[g, j], _row(Psi_work, j, 0), Pg)
            Pp = axpy(dNs[g, j], _row(Psi_work, j, 0), Pp)
            Rp = axpy(dNs[g, j], _row(q, j, 0), Rp)
        co = coefficients(Pg)
        CRp, gamma, kappa = strains_B(co, Pg, Pp, Rp, _row(R0p, g, 0))
        F, M = _mv6(SB[g], gamma, kappa)
        f_R = scale(wJs[g], rot(co, Pg, F))
        f_N = scale(wJs[g], add(tan_t(co, Pg, cross(F, CRp)), dtan_t(co, Pg, Pp, M)))
        f_dN = scale(wJs[g], tan_t(co, Pg, M))
        for j in range(nn):
            _acc(r, 6 * j, scale(dNs[g, j], f_R))
            _acc(r, 6 * j + 3, axpy(Ns[g, j], f_N, scale(dNs[g, j], f_dN)))
    for g in range(Nm.shape[0]):
        Pg, R, Rd, Rdd, Pd, Pdd = z, z, z, z, z, z
        for j in range(nn):
            N = Nm[g, j]
            Pg = axpy(N, _row(Psi_work, j, 0), Pg)
            R = axpy(N, _row(q, j, 0), R)
            Rd = axpy(N, _row(qd, j, 0), Rd)
            Rdd = axpy(N, _row(qdd, j, 0), Rdd)
            Pd = axpy(N, _row(qd, j, 3), Pd)
            Pdd = axpy(N, _row(qdd, j, 3), Pdd)
        co, e_lin, e_ang = section_dynamics(Pg, R, Rd, Rdd, Pd, Pdd, MB[g], rb, g_a)
        lin_a = scale(wJm[g], rot(co, Pg, e_lin))
        ang_T = scale(wJm[g], tan_t(co, Pg, e_ang))
        for j in range(nn):
            _acc(r, 6 * j, scale(Nm[g, j], lin_a))
            _acc(r, 6 * j + 3, scale(Nm[g, j], ang_T))
        _acc(r, 6 * nn, lin_a)
        _acc(r, 6 * nn + 3, add(cross(R, lin_a), scale(wJm[g], rot(co, Pg, e_ang))))


@njit(**_J)
def _node(ML, has_mass, q, qd, qdd, rb, g_a, F_a, F_B, r):
    """Residual of the lumped mass (if ``has_mass``) and nodal loads of one node into r (12):
    [node, rigid]."""
    Psi, R = _row(q, 0, 3), _row(q, 0, 0)
    if has_mass:
        co, e_lin, e_ang = section_dynamics(Psi, R, _row(qd, 0, 0), _row(qdd, 0, 0), _row(qd, 0, 3),
                                            _row(qdd, 0, 3), ML, rb, g_a)
    else:
        co, e_lin, e_ang = coefficients(Psi), (0j, 0j, 0j), (0j, 0j, 0j)
    lin_a = sub(rot(co, Psi, sub(e_lin, _row(F_B, 0, 0))), _row(F_a, 0, 0))
    ang_B = sub(sub(e_ang, _row(F_B, 0, 3)), rot_t(co, Psi, _row(F_a, 0, 3)))
    r[:] = 0
    _acc(r, 0, lin_a)
    _acc(r, 3, tan_t(co, Psi, ang_B))
    _acc(r, 6, lin_a)
    _acc(r, 9, add(cross(R, lin_a), rot(co, Psi, ang_B)))


@njit(**_J)
def element_blocks(conn, Ns, dNs, wJs, SB, R0p, Nm, wJm, MB, q, qd, qdd, rb, g_a, coef, with_jacobian, active,
                   stiffness):
    """Residuals (e, 6 nn + 6) and, if asked, Jacobian blocks (e, 6 nn + 6, 6 nn + 6) of all
    elements; ``coef = (c_q, c_qd, c_qdd)`` weights the complex-step perturbation; only the
    columns of the local DOFs ``active`` (e, 6 nn + 6) are evaluated (the others stay 0: DOFs
    that are fixed). ``stiffness``: include the internal forces (off: inertia and gravity; the
    rigid-body columns never need them, they depend on q alone). Serial: a numba parallel loop
    halves the Jacobian on an idle 2-core machine but stalls ~20 ms per call when the cores are
    busy (measured), against 0.1-1.5 ms serial."""
    ne, nn = conn.shape
    nl = 6 * nn + 6
    res = np.zeros((ne, nl))
    jac = np.zeros((ne, nl, nl) if with_jacobian else (0, nl, nl))
    ga = (g_a[0] + 0j, g_a[1] + 0j, g_a[2] + 0j)
    # arrays are copied element by element: an array (or tuple) assigned to an array row compiles
    # numba's shape broadcasting with its error messages, 3.6-3.8 s CPU at the first run (measured)
    for e in range(ne):
        qe = np.zeros((3, nn, 6), dtype=np.complex128)
        for j in range(nn):
            for k in range(6):
                qe[0, j, k], qe[1, j, k], qe[2, j, k] = q[conn[e, j], k], qd[conn[e, j], k], qdd[conn[e, j], k]
        rbe = np.zeros((1, 12), dtype=np.complex128)
        for k in range(12):
            rbe[0, k] = rb[k]
        r = np.zeros(nl, dtype=np.complex128)
        work = np.zeros((nn, 3), dtype=np.complex128)
        args = (Ns, dNs[e], wJs[e], SB[e], R0p[e], Nm, wJm[e], MB[e])
        _element(*args, qe[0], qe[1], qe[2], rbe, ga, r, work, stiffness)
        for i in range(nl):
            res[e, i] = r[i].real
        if with_jacobian:
            for col in range(nl):
                if not active[e, col]:
                    continue
                if col < 6 * nn:
                    j, k = col // 6, col % 6
                    for d in range(3):
                        qe[d, j, k] += coef[d] * _H * 1j
                    _element(*args, qe[0], qe[1], qe[2], rbe, ga, r, work, stiffness)
                    for d in range(3):
                        qe[d, j, k] = qe[d, j, k].real
                else:
                    k = col - 6 * nn
                    rbe[0, k] += coef[1] * _H * 1j
                    rbe[0, 6 + k] += coef[2] * _H * 1j
                    _element(*args, qe[0], qe[1], qe[2], rbe, ga, r, work, False)
                    rbe[0, k], rbe[0, 6 + k] = rb[k], rb[6 + k]
                for i in range(nl):
                    jac[e, i, col] = r[i].imag / _H
    return res, jac


@njit(**_J)
def _node_state(q, qd, qdd, rb, i, x, rbc):
    """``x[:, 0] = q[i], qd[i], qdd[i]`` and ``rbc[0] = rb``, element by element (see element_blocks)."""
    for k in range(6):
        x[0, 0, k], x[1, 0, k], x[2, 0, k] = q[i, k], qd[i, k], qdd[i, k]
    for k in range(12):
        rbc[0, k] = rb[k]


@njit(**_J)
def node_blocks(ML, q, qd, qdd, rb, g_a, F_a, F_B, coef, with_jacobian, active):
    """Residuals (n, 12) and, if asked, Jacobian blocks (n, 12, 12) of every node; only the
    columns ``active`` (n, 12) are evaluated, and the rigid-body ones only at a lumped mass
    (nodal loads do not depend on v_a, omega_a)."""
    n = q.shape[0]
    res = np.zeros((n, 12))
    jac = np.zeros((n, 12, 12) if with_jacobian else (0, 12, 12))
    ga = (g_a[0] + 0j, g_a[1] + 0j, g_a[2] + 0j)
    x = np.zeros((3, 1, 6), dtype=np.complex128)
    rbc = np.zeros((1, 12), dtype=np.complex128)
    r = np.zeros(12, dtype=np.complex128)
    for i in range(n):
        has_mass = ML[i].any()
        if not (has_mass or F_a[i].any() or F_B[i].any()):
            continue
        _node_state(q, qd, qdd, rb, i, x, rbc)
        Fa, FB = F_a[i:i + 1].astype(np.complex128), F_B[i:i + 1].astype(np.complex128)
        _node(ML[i], has_mass, x[0], x[1], x[2], rbc, ga, Fa, FB, r)
        for k in range(12):
            res[i, k] = r[k].real
        if with_jacobian:
            for col in range(12):
                if not active[i, col] or (col >= 6 and not has_mass):
                    continue
                if col < 6:
                    for d in range(3):
                        x[d, 0, col] += coef[d] * _H * 1j
                else:
                    rbc[0, col - 6] += coef[1] * _H * 1j
                    rbc[0, col] += coef[2] * _H * 1j
                _node(ML[i], has_mass, x[0], x[1], x[2], rbc, ga, Fa, FB, r)
                _node_state(q, qd, qdd, rb, i, x, rbc)
                for k in range(12):
                    jac[i, k, col] = r[k].imag / _H
    return res, jac
