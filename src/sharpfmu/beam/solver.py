"""The beam as one steppable object: model + state + integrator (what the Beam unit drives).

``BeamSolver(model, free_flight, settings)`` holds a BeamState; ``step(dt, loads,
frame)`` advances it by one Newmark step; ``static(loads)`` replaces it with the static
equilibrium. The whole object is deep-copyable and picklable (FMU state save/restore).
"""
import numpy as np

from sharpfmu.common.rotations import crv_tangent, crv_to_rotation, quat_to_rotation
from sharpfmu.beam.assembly import BeamSystem
from sharpfmu.beam.dynamic import NewmarkIntegrator, NewmarkSettings
from sharpfmu.beam.state import BeamState, FrameState
from sharpfmu.beam.static import NewtonSettings, solve_static


class BeamSolver:
    """Nonlinear dynamics of one BeamModel (clamped in frame a, or free flying)."""

    def __init__(self, model, free_flight=False, settings=NewmarkSettings(), frame=None):
        self.system = BeamSystem(model, free_flight=free_flight)
        self.integrator = NewmarkIntegrator(self.system, settings)
        self.state = BeamState.reference(model, frame)
        self.last_iterations = 0
        self.last_residual = 0.0
        self.tangent = None  # the last step's Tangent, where the next step's modified Newton starts

    @property
    def model(self):
        return self.system.model

    def static(self, loads, load_steps=1, settings=NewtonSettings()):
        """Set the state to the static equilibrium under ``loads`` (clamped structures)."""
        self.state, its = solve_static(self.system, loads, self.state, load_steps, settings)
        self.tangent = None
        self.last_iterations, self.last_residual = sum(its), 0.0
        return its

    def start(self, loads):
        """Make the accelerations of the current state consistent with ``loads``."""
        self.state = self.integrator.initial_accelerations(self.state, loads)
        self.tangent = None

    def step(self, dt, loads, frame=None):
        """One Newmark step to t + dt; ``frame`` prescribes the motion of a (clamped case)."""
        self.state, info = self.integrator.step(self.state, dt, loads, frame, self.tangent)
        self.last_iterations, self.last_residual, self.tangent = info.iterations, info.residual, info.tangent
        return info

    def support_loads_a(self, loads):
        """Force and moment (6, in a) that each clamped node receives from its support.

        The residual of Eq. (31) at a fixed DOF is what the support must supply; the
        rotational row is conjugate to the CRV and is turned into a moment in a with
        ``C^{aB} T^{-T}``. Shape (n_clamped, 6).
        """
        st = self.state
        r = self.system.residual(st.q, st.qd, st.qdd, st.frame, loads)
        out = []
        for node in self.model.clamped:
            rn = r[6 * node:6 * node + 6]
            Psi = st.q[node, 3:]
            m_B = np.linalg.solve(crv_tangent(Psi).T, rn[3:])
            out.append(np.concatenate([rn[:3], crv_to_rotation(Psi) @ m_B]))
        return np.array(out).reshape(-1, 6)

    def positions_G(self):
        """Node positions in G: ``p_G + C^{Ga} R_a`` (Eq. 22 with xi = 0), (n, 3)."""
        st = self.state
        return st.p_G + st.q[:, :3] @ quat_to_rotation(st.frame.quat).T


__all__ = ["BeamSolver", "FrameState", "NewmarkSettings", "NewtonSettings"]
