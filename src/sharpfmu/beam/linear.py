"""Linearised structure and rigid body as a discrete-time state space (Eqs. 28, 32, 41).

About a reference state (static or trimmed equilibrium, clamped or free flying) the beam
obeys Eq. (32),

    M da + C dw + K deta + K_theta dtheta_a = B_u du,

with ``eta`` the free nodal ``[R_a, Psi]``, ``w = [eta_dot, v_a, omega_a]`` (free flight:
frame-a velocities, for which only the velocity relation holds) and ``a = dw/dt``. M, C, K
are BeamSystem.tangent_matrices (K has zero rigid columns); ``theta_a`` is the small
rotation of frame a from its reference orientation, in a, ``C^{Ga} = C^{Ga}_0 (I +
theta_a~)`` (i.e. ``zeta = zeta_0 * (1, theta_a / 2)``, the body-side increment of the
quaternion of Eq. 28), through which gravity and the loads fixed in G turn in a. Eq. (28)
linearised about omega_a = 0 is ``theta_a_dot = omega_a``.

The Newmark scheme of src/sharpfmu/beam/dynamic.py (gamma = 1/2 + alpha, beta = (gamma + 1/2)^2 / 4,
the trapezoidal rule on theta_a as the exact quaternion step with the mean rate) gives one
step as ``E x^{n+1} = F x^n + G u^{n+1}`` on the state

    x = [eta, eta_dot, v_a, omega_a, theta_a, eta_ddot, v_a_dot, omega_a_dot]

(clamped: ``[eta, eta_dot, eta_ddot]``): Eq. (41)'s structural and rigid-body states, then
the accelerations that Newmark carries from step to step (as BeamState does). With only
u^{n+1} in the step, the accelerations must be states; they are algebraic (the equation of
motion at n fixes them), so A = E^-1 F has n_dof eigenvalues at 0 and its others are those
of ``A_min``, the step on ``y = [eta, eta_dot, v_a, omega_a, theta_a]`` with the
accelerations eliminated (what ``eigenvalues`` returns).
"""
from functools import cached_property

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from sharpfmu.beam.dynamic import NewmarkSettings
from sharpfmu.beam.loads import BeamLoads, engine_loads
from sharpfmu.common import ports
from sharpfmu.common.rotations import quat_to_rotation
from sharpfmu.common.validation import finite_array


def nodal_input_loads(n_nodes):
    """Unit loads of the inputs ``F_a`` then ``M_a`` (n_nodes x 3 each, row-major, dead in a)."""
    out = []
    for block in (slice(0, 3), slice(3, 6)):
        for i in range(n_nodes):
            for k in range(block.start, block.stop):
                dead = np.zeros((n_nodes, 6))
                dead[i, k] = 1.0
                out.append(BeamLoads(dead_a=dead))
    return out


def nodal_input_names(n_nodes):
    """Names of the nodal inputs as the beam FMU's structured variables (the ports F_a, M_a)."""
    return [name for port in ports.NODAL_LOADS for name in port.names(n_nodes=n_nodes)]


def attitude_loads(system, loads, quat):
    """Load changes per unit small rotation theta_a of frame a (three BeamLoads): gravity and
    the loads fixed in G turn in a as ``d g_a = g_a x theta_a``, ``d F_a = F_a x theta_a``
    (Eq. 29 with ``C^{aG} = (I - theta_a~) C^{aG}_0``; BeamSystem.gravity_and_dead_loads)."""
    g_a, F_a = system.gravity_and_dead_loads(BeamLoads(dead_G=loads.dead_G, gravity_G=loads.gravity_G), quat)
    C_Ga = quat_to_rotation(quat)
    out = []
    for e in np.eye(3):
        dF_a = np.hstack([np.cross(F_a[:, :3], e), np.cross(F_a[:, 3:], e)])
        out.append(BeamLoads(dead_a=dF_a, gravity_G=C_Ga @ np.cross(g_a, e)))
    return out


def thrust_input_loads(engines, n_nodes):
    """Unit loads of the beam FMU's ``thrust`` inputs of ``engines`` (follower, one per engine)."""
    unit = np.eye(len(engines))
    return {f"thrust[{k + 1}]": BeamLoads(follower_B=engine_loads(engines, e, n_nodes)) for k, e in enumerate(unit)}


def to_continuous(lam, dt):
    """Continuous eigenvalues of a discrete-time system: ``s = ln(lambda) / dt`` (principal branch)."""
    _check_dt(dt)
    return np.log(np.asarray(lam, dtype=complex)) / dt


def to_discrete(s, dt):
    """Discrete eigenvalues of continuous ones: ``lambda = exp(s dt)`` (inverse of to_continuous)."""
    _check_dt(dt)
    return np.exp(np.asarray(s, dtype=complex) * dt)


def frequency_and_damping(s):
    """Natural frequency ``|s|`` [rad/s] and damping ratio ``-Re(s) / |s|`` of continuous eigenvalues."""
    s = np.asarray(s, dtype=complex)
    omega = np.abs(s)
    with np.errstate(invalid="ignore", divide="ignore"):
        zeta = np.where(omega > 0, -s.real / omega, 0.0)
    return omega, zeta


def _check_dt(dt):
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt: must be finite and > 0, got {dt}")


def _check_reference(system, state):
    """ValueError naming the bad part of a reference BeamState."""
    n = system.model.n_nodes
    for name in ("q", "qd", "qdd"):
        finite_array(f"state.{name}", getattr(state, name), (n, 6))
    f = state.frame
    for name in ("v_a", "omega_a", "v_a_dot", "omega_a_dot"):
        finite_array(f"state.frame.{name}", getattr(f, name), (3,))
    quat = finite_array("state.frame.quat", f.quat, (4,))
    if abs(np.linalg.norm(quat) - 1) > 1e-9:
        raise ValueError(f"state.frame.quat: not a unit quaternion (norm {np.linalg.norm(quat)})")
    if system.free_flight and np.any(f.omega_a != 0):
        raise ValueError("state.frame.omega_a: free flight is linearised about a non-rotating frame a "
                         f"(omega_a = 0), got {f.omega_a}")


def _assemble(shape, blocks):
    """Sparse matrix of ``shape`` from (row offset, column offset, block) triples."""
    rows, cols, vals = [np.zeros(0, int)], [np.zeros(0, int)], [np.zeros(0)]
    for r0, c0, b in blocks:
        b = sp.coo_matrix(b)
        rows.append(b.row + r0), cols.append(b.col + c0), vals.append(b.data)
    return sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=shape)


class LinearBeam:
    """Eq. (32) about a reference state, discretised in time exactly as NewmarkIntegrator does.

    ``system`` BeamSystem; ``state`` the reference BeamState (free flight: omega_a = 0);
    ``loads`` the reference BeamLoads (they enter K: follower, gravity and moment terms);
    ``dt`` [s]; ``alpha`` Newmark damping; ``extra_inputs`` {name: BeamLoads per unit input}
    appended after the nodal inputs (e.g. ``thrust_input_loads(case)``).

    Inputs ``u = [F_a (n x 3), M_a (n x 3), extras]``: increments of the nodal force [N] and
    moment [N m] dead in a, as the beam FMU's inputs, held over a step (applied at t^{n+1}).
    Matrices (scipy sparse E, F, G; dense A, B): ``E x^{n+1} = F x^n + G u^{n+1}``,
    ``x^{n+1} = A x^n + B u^{n+1}``; state layout in ``slices``.
    """

    def __init__(self, system, state, loads, dt, alpha=0.0, extra_inputs=None):
        _check_dt(dt)
        _check_reference(system, state)
        if system.model.symmetry:
            raise ValueError("model.symmetry: the linear beam has no half model (its rigid-body states are all six)")
        loads.check_nodes(system.model.n_nodes)
        self.system, self.dt, self.settings = system, float(dt), NewmarkSettings(alpha)
        self.M, self.C, self.K = system.tangent_matrices(state.q, state.qd, state.qdd, state.frame, loads)
        extra = dict(extra_inputs or {})
        n = system.model.n_nodes
        self.input_names = nodal_input_names(n) + list(extra)
        self.B_u = -system.load_residuals(state.q, state.frame.quat, nodal_input_loads(n) + list(extra.values()))
        self.K_theta = (system.load_residuals(state.q, state.frame.quat, attitude_loads(system, loads, state.frame.quat))
                        if system.free_flight else np.zeros((system.n_dof, 0)))
        self.slices = self._layout()
        self.E, self.F, self.G = self._newmark_matrices()

    @classmethod
    def from_solver(cls, solver, loads, dt, extra_inputs=None):
        """About the current state of a BeamSolver, with its Newmark alpha."""
        return cls(solver.system, solver.state, loads, dt, solver.integrator.settings.alpha, extra_inputs)

    # ---- layout ---------------------------------------------------------------------
    def _layout(self):
        """Slices of the state vector: eta, eta_dot, v_a, omega_a, theta_a, eta_ddot, v_a_dot, omega_a_dot."""
        n_el = self.system.n_dof - (6 if self.system.free_flight else 0)
        sizes = [("eta", n_el), ("eta_dot", n_el)]
        if self.system.free_flight:
            sizes += [("v_a", 3), ("omega_a", 3), ("theta_a", 3), ("eta_ddot", n_el), ("v_a_dot", 3),
                      ("omega_a_dot", 3)]
        else:
            sizes += [("eta_ddot", n_el)]
        out, start = {}, 0
        for name, size in sizes:
            out[name] = slice(start, start + size)
            start += size
        return out

    @property
    def n_states(self):
        return self.slices["eta_ddot"].start + self.system.n_dof

    @property
    def n_inputs(self):
        return self.B_u.shape[1]

    @property
    def n_minimal(self):
        """Size of y (the states without the Newmark accelerations)."""
        return self.slices["eta_ddot"].start

    # ---- Newmark step -----------------------------------------------------------------
    def _newmark_matrices(self):
        """E, F, G of one Newmark step (dynamic.py's relations; module docstring)."""
        sl, dt, b, g = self.slices, self.dt, self.settings.beta, self.settings.gamma
        n_dof, n_el, N = self.system.n_dof, sl["eta"].stop, self.n_states
        i_w, i_a = sl["eta_dot"].start, sl["eta_ddot"].start
        P_eta = sp.eye(n_el, n_dof)
        E = [(0, 0, sp.eye(n_el)), (0, i_a, -dt ** 2 * b * P_eta),
             (i_w, i_w, sp.eye(n_dof)), (i_w, i_a, -dt * g * sp.eye(n_dof)),
             (i_a, 0, self.K[:, :n_el]), (i_a, i_w, self.C), (i_a, i_a, self.M)]
        F = [(0, 0, sp.eye(n_el)), (0, i_w, dt * P_eta), (0, i_a, dt ** 2 * (0.5 - b) * P_eta),
             (i_w, i_w, sp.eye(n_dof)), (i_w, i_a, dt * (1 - g) * sp.eye(n_dof))]
        if self.system.free_flight:  # theta^{n+1} = theta^n + dt/2 (omega^n + omega^{n+1})
            i_t, i_om = sl["theta_a"].start, sl["omega_a"].start
            E += [(i_t, i_t, sp.eye(3)), (i_t, i_om, -0.5 * dt * sp.eye(3)), (i_a, i_t, self.K_theta)]
            F += [(i_t, i_t, sp.eye(3)), (i_t, i_om, 0.5 * dt * sp.eye(3))]
        G = sp.csc_matrix(np.vstack([np.zeros((i_a, self.n_inputs)), self.B_u]))
        return _assemble((N, N), E), _assemble((N, N), F), G

    @cached_property
    def _E_lu(self):
        return spla.splu(self.E)

    @cached_property
    def A(self):
        """Explicit state matrix ``E^-1 F`` (dense)."""
        return self._E_lu.solve(self.F.toarray())

    @cached_property
    def B(self):
        """Explicit input matrix ``E^-1 G`` (dense)."""
        return self._E_lu.solve(self.G.toarray())

    def step(self, x, u):
        """``x^{n+1} = A x^n + B u^{n+1}``."""
        x = finite_array("x", x, (self.n_states,))
        u = finite_array("u", u, (self.n_inputs,))
        return self.A @ x + self.B @ u

    # ---- eigenvalues ------------------------------------------------------------------
    @cached_property
    def A_min(self):
        """Step on y = x[:n_minimal] with the accelerations consistent with y (u = 0): the
        equation-of-motion rows of E give ``a = -M^-1 E_ay y``."""
        n_y = self.n_minimal
        S = -spla.splu(sp.csc_matrix(self.M)).solve(self.E[n_y:, :n_y].toarray())
        return self.A[:n_y, :n_y] + self.A[:n_y, n_y:] @ S

    def eigenvalues(self):
        """Discrete eigenvalues lambda of A_min (the nonzero ones of A), by decreasing |lambda|."""
        lam = sla.eigvals(self.A_min)
        return lam[np.argsort(-np.abs(lam), kind="stable")]

    def continuous_eigenvalues(self):
        """``s = ln(lambda) / dt`` of ``eigenvalues()``."""
        return to_continuous(self.eigenvalues(), self.dt)

    # ---- states back to the beam's variables ------------------------------------------
    def increments(self, x):
        """Nodal increments ``(dq, dqd)`` (n_nodes, 6 each: [R_a, Psi] and rates, zero at fixed
        DOFs) and, in free flight, ``dv_a, domega_a, theta_a`` (3 each) of a state vector."""
        x = finite_array("x", x, (self.n_states,))
        s, sl = self.system, self.slices
        zero = np.zeros((s.model.n_nodes, 6))
        dq, _ = s.unpack(zero, np.r_[x[sl["eta"]], np.zeros(s.n_dof - sl["eta"].stop)])
        dqd, rigid = s.unpack(zero, x[sl["eta_dot"].start:sl["eta_dot"].start + s.n_dof])
        if not s.free_flight:
            return dq, dqd
        return dq, dqd, rigid[:3], rigid[3:], x[sl["theta_a"]].copy()
