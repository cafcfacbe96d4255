"""State of the beam: nodal DOFs and rates, and the motion of frame a (Eqs. 14, 28-29)."""
from dataclasses import dataclass, field

import numpy as np


@dataclass
class FrameState:
    """Motion of frame a: ``v_a``, ``omega_a`` [m/s, rad/s] and their rates, in a; ``quat``
    the scalar-first quaternion of a in G (Eq. 29)."""
    v_a: np.ndarray = field(default_factory=lambda: np.zeros(3))
    omega_a: np.ndarray = field(default_factory=lambda: np.zeros(3))
    v_a_dot: np.ndarray = field(default_factory=lambda: np.zeros(3))
    omega_a_dot: np.ndarray = field(default_factory=lambda: np.zeros(3))
    quat: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0, 0.0]))

    def copy(self):
        return FrameState(self.v_a.copy(), self.omega_a.copy(), self.v_a_dot.copy(), self.omega_a_dot.copy(),
                          self.quat.copy())


@dataclass
class BeamState:
    """Whole numerical state of a beam at time ``t``; copy it to save/restore.

    ``q``, ``qd``, ``qdd`` (n_nodes, 6): ``[R_a, Psi]`` and their first and second time
    derivatives; ``frame``: FrameState; ``p_G`` (3,) position of the origin of a in G.
    """
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    frame: FrameState = field(default_factory=FrameState)
    p_G: np.ndarray = field(default_factory=lambda: np.zeros(3))
    t: float = 0.0

    @classmethod
    def reference(cls, model, frame=None):
        """Undeformed state at rest: ``R_a = R0_a``, ``Psi = 0``."""
        q = np.zeros((model.n_nodes, 6))
        q[:, :3] = model.R0_a
        return cls(q=q, qd=np.zeros_like(q), qdd=np.zeros_like(q), frame=frame or FrameState())

    def copy(self):
        """An independent copy (every array copied)."""
        return BeamState(self.q.copy(), self.qd.copy(), self.qdd.copy(), self.frame.copy(), self.p_G.copy(), self.t)

    @property
    def R_a(self):
        return self.q[:, :3]

    @property
    def Psi(self):
        return self.q[:, 3:]
