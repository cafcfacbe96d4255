"""Nonlinear structural dynamics: Newmark-beta with Newton iterations (Eqs. 28, 29, 31).

Unknowns of a step are the accelerations at t + dt, ``[q_ddot (free nodal DOFs),
v_a_dot, omega_a_dot (free flight)]``; displacements and velocities follow from the
Newmark relations

    q^{n+1}  = q^n + dt qd^n + dt^2 ((1/2 - beta) qdd^n + beta qdd^{n+1})
    qd^{n+1} = qd^n + dt ((1 - gamma) qdd^n + gamma qdd^{n+1})

(the same velocity relation for v_a, omega_a), so that the iteration matrix is
``M + gamma dt C + beta dt^2 K`` of Eq. (32). ``gamma = 1/2 + alpha`` and
``beta = (gamma + 1/2)^2 / 4``: alpha = 0 is the trapezoidal rule (no numerical damping).
The quaternion of frame a is advanced by the exact solution of Eq. (28) with the mean
angular velocity of the step, and the position of its origin by the trapezoidal rule
on Eq. (29).
"""
from dataclasses import dataclass, replace

import numpy as np
import scipy.sparse.linalg as spla

from sharpfmu.common.rotations import quat_step, quat_to_rotation
from sharpfmu.beam.state import FrameState
from sharpfmu.beam.newton import ConvergenceError, NewtonSettings, newton


@dataclass(frozen=True)
class NewmarkSettings:
    """Newmark damping ``alpha`` (>= 0), the Newton settings of each step, how many
    times a step whose Newton iteration fails may be cut in half (``max_halvings``), and
    ``reuse_tangent``: modified Newton (the factorised iteration matrix of the previous step,
    if it had the same dt, else of the step's first iterate, is kept while the iterations
    contract; a step it fails is retried with full Newton before it is cut in half). The
    results then agree with full Newton's to the Newton tolerance, not to round-off."""
    alpha: float = 0.0
    newton: NewtonSettings = NewtonSettings(tol=1e-6, max_iter=25)
    max_halvings: int = 4
    reuse_tangent: bool = True

    def __post_init__(self):
        if not (0 <= self.alpha < 0.5):
            raise ValueError(f"alpha: Newmark damping must be in [0, 0.5), got {self.alpha}")
        if self.max_halvings < 0:
            raise ValueError(f"max_halvings: must be >= 0, got {self.max_halvings}")

    @property
    def gamma(self):
        return 0.5 + self.alpha

    @property
    def beta(self):
        return (self.gamma + 0.5) ** 2 / 4


@dataclass(frozen=True)
class Tangent:
    """The factorised iteration matrix ``lu`` (``solve(b)``) of a Newmark step of size ``dt``:
    never changed once made, so states may share it."""
    dt: float
    lu: object


@dataclass(frozen=True)
class StepInfo:
    """Newton iterations (summed over sub-steps), final relative residual, the number of
    sub-steps the step was done in (1 unless Newton failed on the full step) and the Tangent
    of its last iteration (for the next step's modified Newton)."""
    iterations: int
    residual: float
    substeps: int = 1
    tangent: Tangent | None = None


class NewmarkIntegrator:
    """Advances a BeamState of ``system`` (a BeamSystem) by one Newmark step."""

    def __init__(self, system, settings=NewmarkSettings()):
        self.system = system
        self.settings = settings

    def _frame(self, state, prescribed, a_rb, dt):
        """Frame-a state at t + dt: prescribed, or from the Newmark update of the rigid DOFs."""
        if not self.system.free_flight:
            return prescribed if prescribed is not None else state.frame
        g, f = self.settings.gamma, state.frame
        v = f.v_a + dt * ((1 - g) * f.v_a_dot + g * a_rb[:3])
        w = f.omega_a + dt * ((1 - g) * f.omega_a_dot + g * a_rb[3:])
        quat = quat_step(f.quat, 0.5 * (f.omega_a + w), dt)
        return FrameState(v, w, a_rb[:3].copy(), a_rb[3:].copy(), quat)

    def initial_accelerations(self, state, loads):
        """State with accelerations consistent with the equations of motion at its t (``M a = -r``;
        with a singular M, from members without mass, the least-squares solution: no acceleration
        in the massless directions, which are quasi-static and follow from the first step)."""
        s = self.system
        zero = np.zeros_like(state.q)
        out = state.copy()
        x0 = s.pack(zero, np.zeros(6))
        frame0 = FrameState(state.frame.v_a, state.frame.omega_a, np.zeros(3), np.zeros(3), state.frame.quat)
        r = s.reduced_residual(state.q, state.qd, zero, frame0, loads)
        M = s.jacobian(state.q, state.qd, zero, frame0, loads, 0.0, 0.0, 1.0)
        try:
            a = x0 + spla.splu(M).solve(-r)
        except RuntimeError:  # massless DOFs (members without mass): their accelerations start at 0
            a = x0 + np.linalg.lstsq(M.toarray(), -r, rcond=None)[0]
        out.qdd, a_rb = s.unpack(zero, a)
        if s.free_flight:
            out.frame.v_a_dot, out.frame.omega_a_dot = a_rb[:3].copy(), a_rb[3:].copy()
        return out

    def step(self, state, dt, loads, frame=None, tangent=None, _level=0):
        """State at ``state.t + dt`` under ``loads`` (held over the step) and StepInfo.

        ``frame``: prescribed FrameState of a at t + dt for a clamped structure in a
        moving frame (ignored in free flight). ``tangent``: the previous step's (its
        StepInfo's), where modified Newton starts if it has this dt. If Newton fails
        (modified, then full), the step is redone as two half steps, up to
        ``settings.max_halvings`` levels; then ConvergenceError.
        """
        if not (dt > 0 and np.isfinite(dt)):
            raise ValueError(f"dt: must be > 0, got {dt}")
        for modified in ((True, False) if self.settings.reuse_tangent else (False,)):
            try:
                return self._newmark_step(state, dt, loads, frame, modified, tangent)
            except ConvergenceError:
                if _level >= self.settings.max_halvings and not modified:
                    raise
        mid_frame = None if frame is None else _mean_frame(state.frame, frame)
        half, info1 = self.step(state, 0.5 * dt, loads, mid_frame, None, _level + 1)
        out, info2 = self.step(half, 0.5 * dt, loads, frame, info1.tangent, _level + 1)
        return out, StepInfo(info1.iterations + info2.iterations, info2.residual, info1.substeps + info2.substeps,
                             info2.tangent)

    def _newmark_step(self, state, dt, loads, frame, modified, tangent):
        """One Newmark step with Newton iterations (see the module docstring): full or
        ``modified`` Newton, the latter from ``tangent`` if it has this dt."""
        s, b, g = self.system, self.settings.beta, self.settings.gamma
        q_pred = state.q + dt * state.qd + dt ** 2 * (0.5 - b) * state.qdd
        qd_pred = state.qd + dt * (1 - g) * state.qdd
        fixed = ~s.free[:state.q.size].reshape(state.q.shape)
        q_pred[fixed], qd_pred[fixed] = state.q[fixed], 0.0

        last = {}

        def unpack(x):
            """q, qd, qdd and the frame of iterate x; the last one is kept (the tangent and the
            step's result are taken at the iterate whose residual was just evaluated)."""
            key = x.tobytes()
            if key not in last:
                qdd, a_rb = s.unpack(np.zeros_like(state.q), x)
                last.clear()
                last[key] = (q_pred + dt ** 2 * b * qdd, qd_pred + dt * g * qdd, qdd,
                             self._frame(state, frame, a_rb, dt))
            return last[key]

        def residual(x):
            return s.reduced_residual(*unpack(x), loads)

        def linearise(x):
            return s.linearise(*unpack(x), loads, b * dt ** 2, g * dt, 1.0)

        x0 = s.pack(state.qdd, np.r_[state.frame.v_a_dot, state.frame.omega_a_dot])
        scale = self._force_scale(state, loads)
        lu = tangent.lu if modified and tangent is not None and tangent.dt == dt else None
        x, it, rel, lu = newton(residual, linearise, x0, self.settings.newton, scale,
                                f"Newmark step at t = {state.t + dt:.6g} s", modified, lu)
        q, qd, qdd, fr = unpack(x)
        if np.any(np.linalg.norm(q[:, 3:], axis=1) > 2 * np.pi - 0.5):
            raise ConvergenceError("Newmark step: a nodal rotation relative to frame a approaches 2 pi "
                                   "(CRV singularity); attach frame a closer to the structure")
        C0, C1 = quat_to_rotation(state.frame.quat), quat_to_rotation(fr.quat)
        p_G = state.p_G + 0.5 * dt * (C0 @ state.frame.v_a + C1 @ fr.v_a)
        out = replace(state, q=q, qd=qd, qdd=qdd, frame=fr, p_G=p_G, t=state.t + dt)
        return out, StepInfo(it, rel, 1, Tangent(dt, lu))

    def _force_scale(self, state, loads):
        """Force level for the relative residual: applied loads, inertia, or 1 N."""
        return max(np.linalg.norm(self.system.load_residuals(state.q, state.frame.quat, [loads])), 1.0)


def _mean_frame(f0, f1):
    """Frame state half way between two prescribed ones (for a sub-step)."""
    quat = f0.quat + f1.quat
    return FrameState(0.5 * (f0.v_a + f1.v_a), 0.5 * (f0.omega_a + f1.omega_a), 0.5 * (f0.v_a_dot + f1.v_a_dot),
                      0.5 * (f0.omega_a_dot + f1.omega_a_dot), quat / np.linalg.norm(quat))
