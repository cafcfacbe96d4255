"""Trim of the free-flying vehicle in steady level flight (Sec. V.C, Figure 9).

Unknowns x = (alpha, delta, T): angle of attack (pitch of frame a against the horizontal
free stream, rotation about y_a), deflection of one control surface, thrust per engine
(all engines equal). Residual: the force (x, z) and pitching moment (y) on frame a of
aerodynamics (Eq. 37) + gravity + thrust, scaled by the weight W (and W c), driven to
zero by a quasi-Newton method: a forward-difference Jacobian (or one handed over by the trim
of a nearby flight condition) updated by Broyden's rank-one formula after every step, and
evaluated again by differences only when a step fails to reduce the residual. Every
evaluation of the residual is a static aeroelastic solve, so this takes about half of the
solves of Newton's method with a fresh Jacobian per iteration.

Both variants are static aeroelastic trims (sharpfmu.master.analyses.aeroelastic): the structure is clamped at
the reference node of frame a and deforms under the trim loads, and the steady UVLM sees the
deformed lattice (Eq. 33), iterated to the aeroelastic fixed point. They differ in the
structure (Sec. V.C: "linearizing with respect to the undeformed configuration"):

* nonlinear: the nonlinear static beam (Eq. 31 without inertia); the residual is the net load
  of the rigid-body rows of Eq. (31) of the free aircraft at rest (``TrimProblem.free_load``),
  which vanishes in free equilibrium: the equations a simulation from the trim integrates;
* linear: the linear response K_0 u = f about the undeformed state (``LinearStructure``),
  R_a = R0_a + u_R, Psi = u_Psi; equilibrium is written on the undeformed configuration, so
  the residual is the resultant of the loads there (``resultant_a``).
"""
from dataclasses import dataclass, replace

import numpy as np

from sharpfmu.beam.solver import BeamSolver
from sharpfmu.beam.state import BeamState, FrameState
from sharpfmu.common.rotations import crv_to_rotation, rotation_to_quat
from sharpfmu.master import interrupt
from sharpfmu.master.analyses.aeroelastic import (AeroelasticError, LinearStructure, NonlinearStructure, case_uvlm,
                                                   feedback_eigenvalue, solve_static_aeroelastic, uvlm_inputs)
from sharpfmu.master.settings import AeroelasticSettings, TrimSettings

class TrimError(RuntimeError):
    """No trim found: the message says why (unknown out of range, Newton diverged, inner solve failed)."""


@dataclass
class TrimResult:
    """Trimmed ``alpha``, ``delta`` [rad], thrust ``T`` [N] per engine; ``iterations`` (quasi-Newton steps);
    ``residual`` (3,) scaled; wing tip deflection ``z_tip`` [m] (z in a) and semi-span ``B`` [m];
    ``CL`` of the first surface, total ``lift`` and ``weight`` [N]; the BeamState and UVLMOutputs;
    ``aero_iterations``: iterations of the last static aeroelastic solve; ``feedback``: the largest
    real part of the eigenvalues of its aerodynamic load feedback (< 1: below static divergence,
    q / q_D for a linear system; sharpfmu.master.analyses.aeroelastic.feedback_eigenvalue);
    ``jacobian``: the last (3, 3) Jacobian of the residual in x (Broyden-updated), to start a
    nearby trim from; ``evaluations``: static aeroelastic solves the trim took;
    ``Gamma_b`` (n_panels,) m^2/s, ``X_w_G`` (n_wake_corners, 3) m: the steady UVLM state of ``aero``
    (UVLM.start_steady takes it back), its wake of panels V ``dt`` [s] long."""
    alpha: float
    delta: float
    T: float
    iterations: int
    residual: np.ndarray
    z_tip: float
    B: float
    CL: float
    lift: float
    weight: float
    linear: bool
    state: BeamState
    aero: object
    aero_iterations: int = 0
    feedback: float = np.nan
    control: str = "elevator"
    engines: int = 2
    jacobian: np.ndarray | None = None
    evaluations: int = 0
    Gamma_b: np.ndarray = None
    X_w_G: np.ndarray = None
    dt: float = np.nan

    def start_values(self):
        """The trim as the ``trim`` dict of sharpfmu.master.cosim.start.start_values: alpha, delta_<control> [rad], thrust [N] per engine
        (alpha is the pitch of a against the horizontal flight path)."""
        return {"alpha": self.alpha, f"delta_{self.control}": self.delta, "thrust": [self.T] * self.engines,
                "Gamma_b": self.Gamma_b, "X_w_G": self.X_w_G, "dt": self.dt}


def pitch_quat(alpha):
    """Quaternion of frame a pitched nose-up by ``alpha`` about y (x_a aft, z_a up)."""
    return rotation_to_quat(crv_to_rotation(np.array([0.0, alpha, 0.0])))


class TrimProblem:
    """The vehicle of a free-flight case ready to trim: the beam clamped at the reference node
    of frame a (stiffness scale ``sigma``), the UVLM in a horizontal free stream, the weight;
    the steady wake's panel step ``dt`` [s] (None: the case's aero step; a time simulation from
    the trim needs its communication step). A half model trims the whole vehicle: weight and net
    load twice the half's (its lift, F_total_G, is the whole vehicle's already)."""

    def __init__(self, case, sigma=None, settings=TrimSettings(), aero_settings=AeroelasticSettings(), control=None,
                 dt=None):
        if not case.boundary.free_flight:
            raise TrimError("trim: needs a free-flight case (boundary.kind = 'free')")
        if not case.surfaces or not case.engines or not case.controls:
            raise TrimError("trim: needs lifting surfaces, engines and a control surface")
        self.case, self.settings, self.aero_settings = case, settings, aero_settings
        self.solver = BeamSolver(case.beam_model(sigma))
        self.free_system = BeamSolver(self.solver.model, free_flight=True).system  # Eq. 31 with v_a, omega_a
        self.uvlm, self.dt = case_uvlm(case, alpha=0.0, beta=0.0)
        self.dt = self.dt if dt is None else float(dt)
        self.params = self.uvlm.params
        self.control = case.controls.index(control or case.controls[0])
        if not case.gravity.enabled:
            raise TrimError("trim: needs gravity ([gravity] enabled = true): level flight balances the weight")
        # a half model (case.symmetry): the whole vehicle's weight and net load, twice the half's
        self.sides = 2 if case.symmetry else 1
        self.weight = self.sides * case.total_mass() * float(np.linalg.norm(case.gravity.g_G))
        s0 = case.surfaces[0]
        self.chord = float(np.linalg.norm(s0.xi_a[:, -1] - s0.xi_a[:, 0], axis=-1).mean())
        R0, ref = case.structure.R0_a, case.boundary.nodes[0]
        self.tip = (case.node(settings.tip) if settings.tip else
                    int(s0.node_indices[np.argmax(np.linalg.norm(R0[s0.node_indices] - R0[ref], axis=1))]))
        self.B = float(abs(R0[self.tip, 1] - R0[ref, 1]))
        system = self.solver.system
        self.structure = {True: LinearStructure(system), False: NonlinearStructure(system, aero_settings)}
        self._guess = {linear: BeamState.reference(self.solver.model) for linear in (True, False)}

    def start_from(self, state, linear):
        """Start the next solve of the ``linear`` variant from ``state`` (a BeamState of a nearby trim)."""
        self._guess[linear] = state.copy()

    def _delta(self, delta):
        d = np.zeros(self.params.n_controls)
        d[self.control] = delta
        return d

    def _loads(self, T):
        """Gravity, case loads and the engines at thrust ``T`` each."""
        return self.case.beam_loads(thrust=[T] * len(self.case.engines))

    def evaluate(self, x, linear, keep=True):
        """Scaled residual (F_x / W, F_z / W, M_y / (W c)) at x = (alpha, delta, T) and the
        AeroelasticSolution; ``keep``: its state becomes the variant's next initial guess."""
        alpha, delta, T = x
        guess = replace(self._guess[linear].copy(), frame=FrameState(quat=pitch_quat(alpha)))
        sol = solve_static_aeroelastic(self.solver.system, self.uvlm, self._loads(T), guess, self._delta(delta),
                                       self.dt, self.aero_settings, self.structure[linear])
        if keep:
            self._guess[linear] = sol.state
        F = self.sides * self.free_load(sol, linear)
        return np.array([F[0] / self.weight, F[2] / self.weight, F[4] / (self.weight * self.chord)]), sol

    def free_load(self, sol, linear):
        """Net load (6,) on the vehicle in a, zero in free equilibrium. Nonlinear structure: minus the
        rigid-body rows of Eq. (31) of the free aircraft at rest in the solved state (force, moment
        about the origin of a), the equations a time simulation integrates; the support reaction at
        the reference node differs from them by the moment that the CRV-interpolated internal
        forces leave unbalanced (0.76 N m, 1e-3 W c, on the coarse HALE at sigma = 1), which a
        trimmed start would feel as a pitch acceleration. Linear structure: the load resultant on
        the undeformed state."""
        if linear:
            undeformed = BeamState.reference(self.solver.model, sol.state.frame)
            return resultant_a(self.solver.system, undeformed, sol.loads)
        n, zero = self.solver.model.n_nodes, np.zeros_like(sol.state.q)
        at_rest = FrameState(quat=sol.state.frame.quat)
        return -self.free_system.residual(sol.state.q, zero, zero, at_rest, sol.loads)[6 * n:6 * n + 6]

    def result(self, x, R, iterations, linear, sol, jacobian=None, evaluations=0):
        """TrimResult at the solution x with its AeroelasticSolution ``sol``; TrimError if the trimmed
        vehicle is past static divergence (a statically unstable equilibrium: Newton converges there)."""
        state, aero = sol.state, sol.aero
        mu = feedback_eigenvalue(self.solver.system, self.uvlm, sol, self._delta(x[1]), self.dt, self.structure[linear])
        if mu >= 1.0:
            raise TrimError(f"no trim below static divergence: the trim at alpha = {np.degrees(x[0]):.2f} deg, "
                            f"z_tip / B = {(state.q[self.tip, 2] - self.solver.model.R0_a[self.tip, 2]) / self.B:.3f} "
                            f"is statically divergent (eigenvalue of the aerodynamic load feedback "
                            f"{mu:.3f} >= 1)")
        aero = self.uvlm.solve_steady(uvlm_inputs(self.params, state, self._delta(x[1])), self.dt)  # sol.aero's state
        return TrimResult(alpha=x[0], delta=x[1], T=x[2], iterations=iterations, residual=R,
                          z_tip=float(state.q[self.tip, 2] - self.solver.model.R0_a[self.tip, 2]),
                          B=self.B, CL=float(aero.CL[0]), lift=float(aero.F_total_G[2]), weight=self.weight,
                          linear=linear, state=state, aero=aero, aero_iterations=sol.iterations, feedback=mu,
                          control=self.case.controls[self.control], engines=len(self.case.engines),
                          Gamma_b=self.uvlm.state.Gamma_b.copy(), X_w_G=self.uvlm.wake_corners(), dt=self.dt,
                          jacobian=jacobian, evaluations=evaluations)

    def in_range(self, x):
        """x = (alpha, delta, T) finite and within the settings' |alpha|, |delta| limits."""
        s = self.settings
        return bool(np.all(np.isfinite(x)) and abs(x[0]) <= s.alpha_max and abs(x[1]) <= s.delta_max)

    def check_range(self, x, iteration, R):
        if not self.in_range(x):
            alpha, delta, _ = x
            s = self.settings
            raise TrimError(f"no trim: iteration {iteration} reached alpha = {np.degrees(alpha):.2f} deg, "
                            f"delta = {np.degrees(delta):.2f} deg, T = {x[2]:.3g} N (limits |alpha| <= "
                            f"{np.degrees(s.alpha_max):.1f} deg, |delta| <= {np.degrees(s.delta_max):.1f} deg), "
                            f"|residual| = {np.linalg.norm(R):.3e}")


def resultant_a(system, state, loads):
    """Resultant (6,) force and moment about the origin of a of ``loads`` on the undeformed
    ``state`` (Psi = 0, at rest): minus the residual of Eq. (31), whose internal forces vanish there."""
    n = system.model.n_nodes
    r = -system.residual(state.q, state.qd, state.qdd, state.frame, loads)[:6 * n].reshape(n, 6)
    return np.concatenate([r[:, :3].sum(axis=0), (r[:, 3:] + np.cross(state.R_a, r[:, :3])).sum(axis=0)])


def _fd_jacobian(problem, x, R, linear, steps):
    """Forward-difference Jacobian (3, 3) of the scaled residual R at x (three static aeroelastic solves)."""
    return np.column_stack([(problem.evaluate(x + h, linear, keep=False)[0] - R) / h[i]
                            for i, h in enumerate(np.diag(steps))])


def trim(problem, linear=False, x0=None, jacobian=None):
    """Trim ``problem`` (TrimProblem) from x0 = (alpha [rad], delta [rad], T [N]) (default: the
    case's alpha, control trim and engine thrust), quasi-Newton (module docstring) from
    ``jacobian`` (3, 3) if given (e.g. TrimResult.jacobian of a nearby speed), else from a
    forward-difference one. Returns a TrimResult or raises TrimError (Interrupted between
    iterations when a stop was asked for: sharpfmu.master.interrupt)."""
    case, s = problem.case, problem.settings
    x = np.array(x0 if x0 is not None else
                 (case.aero.alpha, case.flight.controls[problem.control].trim, case.engines[0].thrust), float)
    steps = np.array([s.fd_step, s.fd_step, s.fd_step * problem.weight])
    evaluations = 1
    try:
        R, sol = problem.evaluate(x, linear)
        if np.linalg.norm(R) <= s.tolerance:
            return problem.result(x, R, 0, linear, sol, jacobian, evaluations)
        J = None if jacobian is None else np.array(jacobian, float)
        fresh = J is None
        for it in range(1, s.max_iterations + 1):
            interrupt.check(f"in the trim at iteration {it}")
            if J is None:
                J, fresh, evaluations = _fd_jacobian(problem, x, R, linear, steps), True, evaluations + 3
            dx = np.linalg.solve(J, -R)
            if not fresh and not problem.in_range(x + dx):
                J = None  # an inherited or updated Jacobian gone wrong: differences again, same iterate
                continue
            problem.check_range(x + dx, it, R)
            for _ in range(6 if fresh else 1):  # halve a step of a fresh Jacobian that does not reduce R
                R_new, sol_new = problem.evaluate(x + dx, linear)
                evaluations += 1
                if np.linalg.norm(R_new) < np.linalg.norm(R):
                    break
                dx /= 2
            else:
                if fresh:
                    raise TrimError(f"no trim: the residual cannot be reduced at iteration {it} "
                                    f"(|residual| = {np.linalg.norm(R):.3e} at alpha = {np.degrees(x[0]):.2f} deg)")
                J = None
                continue
            J = J + np.outer(R_new - R - J @ dx, dx) / (dx @ dx)  # Broyden's update on the step taken
            fresh = False
            x, R, sol = x + dx, R_new, sol_new
            if np.linalg.norm(R) <= s.tolerance:
                return problem.result(x, R, it, linear, sol, J, evaluations)
    except (AeroelasticError, ValueError, np.linalg.LinAlgError) as e:
        raise TrimError(f"no trim at alpha = {np.degrees(x[0]):.2f} deg, delta = {np.degrees(x[1]):.2f} deg, "
                        f"T = {x[2]:.3g} N: {e}") from None
    raise TrimError(f"no trim: no convergence in {s.max_iterations} iterations "
                    f"(|residual| = {np.linalg.norm(R):.3e})")
