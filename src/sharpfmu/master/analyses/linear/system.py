"""The coupled linear aeroelastic system x^{n+1} = A x^n + B u^{n+1} (Sec. IV.C, Eq. 41).

A ``LinearBeam`` (structure + rigid body, Newmark) and a ``LinearUVLM`` (bound, wake and
dGamma/dt states) about the same reference, closed through the beam -> lattice kinematics
(T_beam, Eqs. 33-34) and the lattice -> node loads (Eqs. 35-36), and stepped monolithically:
the aerodynamic loads of t^{n+1} act in the Newmark step to t^{n+1}.

State ``x = [x_S, x_A]``: LinearBeam's ``[eta, eta_dot, (v_a, omega_a, theta_a), eta_ddot,
(v_a_dot, omega_a_dot)]`` then LinearUVLM's ``[Gamma_b, Gamma_w, Gamma_b_dot, (Gamma_b_old)]``.
Inputs ``u = [delta (controls) [rad], delta_dot (their rates) [rad/s], u_g_G (n_panels x 3) [m/s],
extra beam inputs (thrust)]``.

One step, with the wake shed explicitly (Eq. 6) and the bound circulation eliminated:

    Gamma_w' = B_b Gamma_b + B_w Gamma_w
    Gamma_b' = H_S x_S' - H_w Gamma_w' + H_u u'          (A_b^-1 of Eqs. 2-3)
    y'       = H x_S' + r(Gamma_w', Gamma_b, Gamma_b_old) + Y_u u'    (loads, Eqs. 7-9, 35-36)
    (E_S - G_y H) x_S' = F_S x_S + G_y (r + Y_u u') + G_e u_e'

so a step costs one small dense solve (the structure) and the dense wake products. In free
flight the attitude theta_a of frame a enters as the relative wind turning at every panel
(``attitude_wind``).
"""
from functools import cached_property

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
from scipy.sparse.linalg import LinearOperator

from sharpfmu.common.rotations import quat_to_rotation, skew
from sharpfmu.common.validation import finite_array


def beam_to_lattice_fields(beam):
    """Matrix (12 n + 6, n_S) from the beam state x_S to the beam-level UVLM inputs
    ``[R_a, Psi, R_a_dot, Psi_dot (n x 3 each), v_a, omega_a]`` (zero rows for a clamped beam)."""
    n = beam.system.model.n_nodes
    cols = []
    for e in np.eye(beam.n_states):
        inc = beam.increments(e)
        dq, dqd = inc[0], inc[1]
        rigid = np.r_[inc[2], inc[3]] if len(inc) > 2 else np.zeros(6)
        cols.append(np.r_[dq[:, :3].ravel(), dq[:, 3:].ravel(), dqd[:, :3].ravel(), dqd[:, 3:].ravel(), rigid])
    return sp.csr_matrix(np.array(cols).T.reshape(12 * n + 6, beam.n_states))


def attitude_wind(aero):
    """d u_g_G / d theta_a (3 n_panels x 3): turning frame a by theta_a in the still-flowing air is,
    seen from the frozen lattice, the air turned the other way: the relative wind at every panel
    changes by ``u_inf_G x (C^{Ga} theta_a)`` (G), a uniform gust. Through the normal-wash (Eq. 3)
    this is the angle-of-attack change; through the loads (Eqs. 7-9) it turns the lift with the
    wind, and the lattice and its loads keep their orientation in a (exact to first order for a
    rigid rotation, unlike rotating the frozen lattice in G with its loads fixed in G)."""
    C_Ga = quat_to_rotation(aero.inputs_ref.quat)
    block = skew(aero.params.u_inf_G) @ C_Ga
    return np.tile(block, (aero.n_b, 1))


class AeroelasticSystem:
    """Monolithic discrete-time linear model of ``beam`` (LinearBeam) and ``aero`` (LinearUVLM)
    with the same dt; see the module docstring for states, inputs and the step."""

    def __init__(self, beam, aero):
        if not np.isclose(beam.dt, aero.dt, rtol=1e-12):
            raise ValueError(f"dt: the beam's {beam.dt} s and the uvlm's {aero.dt} s differ")
        n = beam.system.model.n_nodes
        if aero.params.n_nodes != n:
            raise ValueError(f"the uvlm has {aero.params.n_nodes} nodes, the beam {n}")
        self.beam, self.aero, self.dt = beam, aero, beam.dt
        self.n_S, self.n_A = beam.n_states, aero.n_x
        n_y, k, nb = aero.n_y, aero.params.n_controls, aero.n_b
        self.n_u = self.n_u_A + beam.n_inputs - n_y
        T = aero.T_beam.tocsc()
        L = T[:, :12 * n + 6] @ beam_to_lattice_fields(beam)               # u_A from x_S
        T_u = T[:, 12 * n + 6:]                                               # u_A from [delta, delta_dot, u_g]
        if beam.system.free_flight:
            gust = aero.n_u - 3 * nb                                      # u_A = [zeta, zeta_dot, u_g_G]
            Z = sp.vstack([sp.csr_matrix((gust, 3)), sp.csr_matrix(attitude_wind(aero))])
            L = L + Z @ _selector(beam.slices["theta_a"], self.n_S)
        self.L, self.T_u = L.tocsr(), T_u.tocsr()
        c1, c0, cm1 = aero.rate
        i_b, i_w = slice(0, nb), slice(nb, nb + aero.n_w)
        i_d = slice(nb + aero.n_w, 2 * nb + aero.n_w)
        C_bd = aero.C[:, i_b] + c1 * aero.C[:, i_d]
        solve = lambda rhs: sla.lu_solve(aero.lu, rhs, check_finite=False)  # noqa: E731
        self.H_S = solve((aero.W @ L).toarray())
        H_w = aero.H_w
        self.H_u = solve((aero.W @ T_u).toarray())
        H = C_bd @ self.H_S + (aero.D @ L).toarray()
        self.HK_w = np.vstack([-H_w, aero.C[:, i_w] - C_bd @ H_w])  # Gamma_w' -> [Gamma_b', y'] parts
        self.C_d = aero.C[:, i_d]
        self.Y_u = C_bd @ self.H_u + (aero.D @ T_u).toarray()
        G = beam.G.tocsc()
        self.G_y, self.G_e = G[:, :n_y], G[:, n_y:]
        self._S_lu = sla.lu_factor(beam.E.toarray() - self.G_y @ H)
        self._rate = (c1, c0, cm1)
        self._second_order = aero.params.second_order_Gamma_dot

    @property
    def n_states(self):
        return self.n_S + self.n_A

    @property
    def n_u_A(self):
        """Inputs that reach the lattice: [delta, delta_dot, u_g_G] (the first of u)."""
        return 2 * self.aero.params.n_controls + 3 * self.aero.n_b

    def _split(self, x):
        nb, nw = self.aero.n_b, self.aero.n_w
        xA = x[self.n_S:]
        G_old = xA[2 * nb + nw:] if self._second_order else np.zeros(nb)
        return x[:self.n_S], xA[:nb], xA[nb:nb + nw], G_old

    def _step(self, x, u=None):
        """x^{n+1} from x^n and the inputs u^{n+1}; u None: zero, its products skipped (the
        eigensolver's steps: 14-17 % of one on the Figure 10 HALE, bench/fig10_point.py)."""
        x_S, G_b, G_w, G_old = self._split(x)
        c1, c0, cm1 = self._rate
        nb = self.aero.n_b
        G_w1 = self.aero.B_b @ G_b + self.aero.B_w @ G_w
        past = c0 * G_b + cm1 * G_old
        wake = self.HK_w @ G_w1
        r = wake[nb:] + self.C_d @ past
        if u is not None:
            u_A, u_e = u[:self.n_u_A], u[self.n_u_A:]
            r += self.Y_u @ u_A
        rhs = self.beam.F @ x_S + self.G_y @ r
        if u is not None:
            rhs += self.G_e @ u_e
        x_S1 = sla.lu_solve(self._S_lu, rhs, check_finite=False)
        G_b1 = self.H_S @ x_S1 + wake[:nb]
        if u is not None:
            G_b1 += self.H_u @ u_A
        parts = [x_S1, G_b1, G_w1, c1 * G_b1 + past] + ([G_b] if self._second_order else [])
        return np.concatenate(parts)

    def step(self, x, u=None):
        """x^{n+1} from x^n and the inputs u^{n+1} (None: zero)."""
        x = finite_array("x", x, (self.n_states,))
        u = np.zeros(self.n_u) if u is None else finite_array("u", u, (self.n_u,))
        return self._step(x, u)

    def lattice_inputs(self, x, u=None):
        """LinearUVLM inputs u_A = [zeta_G, zeta_dot_G, u_g_G] of a state x (and inputs u)."""
        u = np.zeros(self.n_u) if u is None else u
        return self.L @ x[:self.n_S] + self.T_u @ u[:self.n_u_A]

    def aero_loads(self, x, u=None):
        """Nodal aerodynamic load increments y = [F_a, M_a] (6 n_nodes) at a state x and inputs u."""
        return self.aero.C @ x[self.n_S:] + self.aero.D @ self.lattice_inputs(x, u)

    @cached_property
    def operator(self):
        """A as a LinearOperator (one step without inputs per product)."""
        return LinearOperator((self.n_states, self.n_states), matvec=lambda x: self._step(np.ravel(x)), dtype=float)

    def dense(self):
        """A as a dense matrix (small models only: n_states products)."""
        return np.column_stack([self.operator.matvec(e) for e in np.eye(self.n_states)])

    # -- for the wake-eliminated eigenproblem (sharpfmu.master.analyses.linear.tracking) --
    def structure_matrix(self):
        """S = E_S - G_y H (dense), the matrix of the structure's implicit solve in a step, with
        H = C_bd H_S + D L the loads' dependence on x_S' (as built in __init__)."""
        a, nb, nw = self.aero, self.aero.n_b, self.aero.n_w
        C_bd = a.C[:, :nb] + a.rate[0] * a.C[:, nb + nw:2 * nb + nw]
        return self.beam.E.toarray() - self.G_y @ (C_bd @ self.H_S + (a.D @ self.L).toarray())


def _selector(sl, n):
    """Sparse (len, n) matrix picking the slice ``sl`` of a vector of size n."""
    idx = np.arange(sl.start, sl.stop)
    return sp.csr_matrix((np.ones(idx.size), (np.arange(idx.size), idx)), shape=(idx.size, n))
