"""Rigid 6-DOF vehicle: Newton-Euler in the body frame a (Eq. 27 for a rigid body), Eqs. 28-29.

The origin of a need not be the centre of gravity: with the cg at ``cg_a`` (c) and the
inertia ``J_cg_a`` about the cg, the momenta about the origin of a are (Eq. 26)
``P_a = m (v_a + omega_a x c)``, ``H_a = J_o omega_a + m c x v_a``, ``J_o = J_cg + m (c.c I - c c^T)``,
and the equations of motion in a are
``dP_a/dt + omega_a x P_a = F_a + m g_a`` and
``dH_a/dt + omega_a x H_a + v_a x P_a = M_a + c x m g_a``, with ``g_a = C^{aG} g_G``;
``quat`` follows Eq. 28 and ``dp_G/dt = C^{Ga} v_a`` (Eq. 29).

One step (inputs F_a, M_a held): the implicit midpoint rule on (v_a, omega_a), with the
orientation at mid-step ``quat_step(quat_n, omega_mid, dt/2)``; then
``quat_{n+1} = quat_step(quat_n, omega_mid, dt)`` and ``p_G += dt C^{Ga}_mid v_mid``.
Second order; without gravity and external loads it keeps the kinetic energy and |H_a|
exactly (to the iteration tolerance), since the gyroscopic terms do no work at the midpoint.
"""
from dataclasses import dataclass, field, replace

import numpy as np

from sharpfmu.common.rotations import quat_step, quat_to_rotation, skew

TOLERANCE = 1e-14  # relative change of (v_a, omega_a) ending the midpoint iterations
MAX_ITERATIONS = 100


@dataclass(frozen=True)
class RigidBodyParams:
    """Mass [kg], cg position in a [m], inertia tensor about the cg in a axes [kg.m2] (3, 3)."""
    mass: float
    cg_a: np.ndarray
    J_cg_a: np.ndarray

    def __post_init__(self):
        cg, J = np.asarray(self.cg_a, dtype=float), np.asarray(self.J_cg_a, dtype=float)
        if not (np.isfinite(self.mass) and self.mass > 0):
            raise ValueError(f"RigidBodyParams.mass must be > 0, got {self.mass}")
        if cg.shape != (3,) or not np.all(np.isfinite(cg)):
            raise ValueError(f"RigidBodyParams.cg_a: expected 3 finite numbers, got {self.cg_a!r}")
        if J.shape != (3, 3) or not np.all(np.isfinite(J)) or not np.allclose(J, J.T, rtol=1e-12, atol=0):
            raise ValueError("RigidBodyParams.J_cg_a: expected a finite symmetric 3x3 tensor")
        if np.linalg.eigvalsh(J).min() <= 0:
            raise ValueError("RigidBodyParams.J_cg_a: must be positive definite")
        object.__setattr__(self, "cg_a", cg)
        object.__setattr__(self, "J_cg_a", J)

    def mass_matrix(self) -> np.ndarray:
        """Generalised mass (6, 6) with [P_a; H_a] = M [v_a; omega_a]."""
        m, c = self.mass, self.cg_a
        J_o = self.J_cg_a + m * (c @ c * np.eye(3) - np.outer(c, c))
        return np.block([[m * np.eye(3), -m * skew(c)], [m * skew(c), J_o]])


@dataclass
class RigidState:
    """v_a [m/s], omega_a [rad/s] (in a), quat (a -> G, scalar first), p_G [m], time t [s]."""
    v_a: np.ndarray = field(default_factory=lambda: np.zeros(3))
    omega_a: np.ndarray = field(default_factory=lambda: np.zeros(3))
    quat: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0, 0.0]))
    p_G: np.ndarray = field(default_factory=lambda: np.zeros(3))
    t: float = 0.0


class RigidBody:
    """A rigid vehicle and its state; ``step(dt, F_a, M_a)`` advances it (copy it whole to save)."""

    def __init__(self, params: RigidBodyParams, state: RigidState | None = None, g_G=(0.0, 0.0, 0.0)):
        self.params = params
        self.state = state or RigidState()
        self.g_G = np.asarray(g_G, dtype=float)
        self.M = params.mass_matrix()
        self.M_inv = np.linalg.inv(self.M)
        self.skew_cg = skew(params.cg_a)
        self.last_iterations = 0

    def momenta(self, v_a, omega_a) -> np.ndarray:
        """[P_a; H_a] (6,) about the origin of a (Eq. 26 for a rigid body)."""
        return self.M @ np.concatenate([v_a, omega_a])

    def kinetic_energy(self, state: RigidState | None = None) -> float:
        """1/2 [v; omega]^T M [v; omega] [J]."""
        s = state or self.state
        x = np.concatenate([s.v_a, s.omega_a])
        return 0.5 * float(x @ self.M @ x)

    def accelerations(self, v_a, omega_a, quat, F_a, M_a) -> np.ndarray:
        """d[v_a; omega_a]/dt (6,) from the Newton-Euler equations in a (module docstring)."""
        P_H = self.momenta(v_a, omega_a)
        W = skew(omega_a)  # skew products: np.cross costs 40 us on 3-vectors
        W_a = self.params.mass * (quat_to_rotation(quat).T @ self.g_G)
        rhs = np.concatenate([F_a + W_a - W @ P_H[:3],
                              M_a + self.skew_cg @ W_a - W @ P_H[3:] - skew(v_a) @ P_H[:3]])
        return self.M_inv @ rhs

    def step(self, dt: float, F_a, M_a) -> RigidState:
        """Advance by dt under external force F_a and moment M_a (about the origin of a), in a, held."""
        s = self.state
        x0 = np.concatenate([s.v_a, s.omega_a])
        x1 = x0 + dt * self.accelerations(s.v_a, s.omega_a, s.quat, F_a, M_a)
        for it in range(1, MAX_ITERATIONS + 1):
            x_m = 0.5 * (x0 + x1)
            q_m = quat_step(s.quat, x_m[3:], 0.5 * dt)
            x_new = x0 + dt * self.accelerations(x_m[:3], x_m[3:], q_m, F_a, M_a)
            change = np.max(np.abs(x_new - x1))
            x1 = x_new
            if change <= TOLERANCE * (1.0 + np.max(np.abs(x1))):
                break
        else:
            raise RuntimeError(f"rigid-body midpoint iterations did not converge in {MAX_ITERATIONS} "
                               f"(dt = {dt} s, |omega| dt = {np.linalg.norm(x1[3:]) * dt:.3g}): reduce dt")
        x_m = 0.5 * (x0 + x1)
        q_m = quat_step(s.quat, x_m[3:], 0.5 * dt)
        self.state = replace(s, v_a=x1[:3], omega_a=x1[3:], quat=quat_step(s.quat, x_m[3:], dt),
                             p_G=s.p_G + dt * quat_to_rotation(q_m) @ x_m[:3], t=s.t + dt)
        self.last_iterations = it
        return self.state
