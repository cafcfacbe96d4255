"""The beam unit: ``Beam(params)``, ``step(t, dt, inputs) -> BeamOutputs`` (the interface of sharpfmu.uvlm).

One step is one Newmark step of the BeamSolver it drives (Eqs. 28-32) under the loads at
t + dt, composed here: the NodalLoads times their histories (if ``params.case_loads``),
gravity (if ``params.gravity.enabled``), the input loads F_a, M_a (dead in a) and the
engines' follower thrust. A clamped structure sits in the frame a that the inputs
prescribe; a free-flying one starts at rest in the configuration R_a_0, Psi_0, quat_0.
``save()`` / ``restore()`` copy the evolving state (the model data never change).
"""
from dataclasses import replace

import numpy as np

from sharpfmu.beam.loads import assemble_loads, engine_loads
from sharpfmu.beam.params import BeamInputs, BeamOutputs
from sharpfmu.beam.solver import BeamSolver
from sharpfmu.beam.state import FrameState


class Beam:
    """Geometrically-exact beam of ``params`` (BeamParams), clamped or free flying.

    ``inputs0``: BeamInputs at t = 0 (default BeamInputs.at_rest): their loads and prescribed
    frame count for the static start and the initial accelerations. Free flight: the
    structure starts at rest in ``R_a_0``, ``Psi_0`` (n, 3; default the reference
    configuration) with frame a oriented by ``quat_0`` (normalised; default aligned with G);
    the reference node carries frame a and must stay at R0_a, Psi = 0.
    """

    def __init__(self, params, inputs0=None, R_a_0=None, Psi_0=None, quat_0=None):
        self.params = params
        inputs0 = (inputs0 or BeamInputs.at_rest(params)).validated(params)
        self.solver = BeamSolver(params.model.scaled(params.sigma), free_flight=params.free_flight,
                                 settings=params.newmark, frame=self._frame(inputs0))
        if params.free_flight:
            self._initial_state(R_a_0, Psi_0, quat_0)
        elif not (R_a_0 is None and Psi_0 is None and quat_0 is None):
            raise ValueError("R_a_0/Psi_0/quat_0: a clamped structure starts from the reference configuration "
                             "(or its static equilibrium, static_start)")
        loads = self.loads(0.0, inputs0)
        start = params.static_start
        if not params.free_flight and start.enabled:
            self.solver.static(loads, start.load_steps, start.newton)
        self.solver.start(loads)
        self._loads = loads

    def _initial_state(self, R_a_0, Psi_0, quat_0):
        """Free flight: the solver's state at rest in the configuration R_a_0, Psi_0, quat_0."""
        p, st = self.params, self.solver.state
        n, ref = p.n_nodes, p.reference_node
        R0 = p.model.R0_a
        R_a_0 = R0 if R_a_0 is None else np.asarray(R_a_0, float)
        Psi_0 = np.zeros((n, 3)) if Psi_0 is None else np.asarray(Psi_0, float)
        quat_0 = np.array([1.0, 0.0, 0.0, 0.0]) if quat_0 is None else np.asarray(quat_0, float)
        for name, value, shape in (("R_a_0", R_a_0, (n, 3)), ("Psi_0", Psi_0, (n, 3)), ("quat_0", quat_0, (4,))):
            if value.shape != shape or not np.all(np.isfinite(value)):
                raise ValueError(f"{name}: expected {shape} finite values, got shape {value.shape}")
        norm = np.linalg.norm(quat_0)
        if not norm > 0.0:
            raise ValueError("quat_0 is zero: not an orientation")
        moved = np.abs(R_a_0[ref] - R0[ref]).max() > 1e-9 * max(1.0, np.abs(R0[ref]).max())
        if moved or np.abs(Psi_0[ref]).max() > 1e-9:
            raise ValueError(f"R_a_0/Psi_0: the reference node {ref + 1} carries frame a and must stay at "
                             f"R_a = {R0[ref].tolist()}, Psi = 0 (got {R_a_0[ref].tolist()}, {Psi_0[ref].tolist()})")
        st.q[:, :3] = R_a_0
        st.q[:, 3:] = Psi_0
        st.frame.quat = quat_0 / norm

    def _frame(self, inputs):
        """FrameState of a prescribed by validated ``inputs`` (clamped), None in free flight."""
        if self.params.free_flight:
            return None
        return FrameState(inputs.v_a, inputs.omega_a, inputs.v_a_dot, inputs.omega_a_dot, inputs.quat)

    def loads(self, t, inputs):
        """BeamLoads at time ``t`` [s] for validated ``inputs``: the params' nodal loads times their
        histories (if case_loads), gravity (if enabled), F_a and M_a dead in a, and the engines'
        follower thrust."""
        p, n = self.params, self.params.n_nodes
        nodal = assemble_loads(p.loads if p.case_loads else (), p.gravity, p.histories, n, t)
        return replace(nodal, dead_a=nodal.dead_a + np.hstack([inputs.F_a, inputs.M_a]),
                       follower_B=nodal.follower_B + engine_loads(p.engines, inputs.thrust, n))

    def step(self, t, dt, inputs):
        """Advance from t to t + dt [s] under ``inputs`` (BeamInputs, held over the step); the outputs at t + dt."""
        inputs = inputs.validated(self.params)
        loads = self.loads(t + dt, inputs)
        self.solver.step(dt, loads, self._frame(inputs))
        self._loads = loads
        return self.outputs()

    def outputs(self):
        """BeamOutputs of the current state (support loads under the loads of that state)."""
        solver, st, tip = self.solver, self.solver.state, self.params.tip_node
        if self.params.free_flight:
            support = np.zeros((0, 6))
        else:
            support = solver.support_loads_a(self._loads)
        return BeamOutputs(R_a=st.R_a.copy(), Psi=st.Psi.copy(), R_a_dot=st.qd[:, :3].copy(),
                           Psi_dot=st.qd[:, 3:].copy(), v_a=st.frame.v_a.copy(), omega_a=st.frame.omega_a.copy(),
                           quat=st.frame.quat.copy(), p_G=st.p_G.copy(), F_support_a=support[:, :3].copy(),
                           M_support_a=support[:, 3:].copy(), R_tip_a=st.R_a[tip].copy(),
                           R_tip_G=solver.positions_G()[tip], newton_iterations=int(solver.last_iterations),
                           newton_residual=float(solver.last_residual))

    def save(self):
        """A copy of everything that evolves: the state, the last Newton figures, the last step's
        factorised tangent and the loads of the state (the last two never change in place: kept,
        not copied)."""
        s = self.solver
        return s.state.copy(), s.last_iterations, s.last_residual, s.tangent, self._loads

    def restore(self, saved):
        """Return to a ``save()``d point (``saved`` stays valid for another restore)."""
        s = self.solver
        state, s.last_iterations, s.last_residual, s.tangent, self._loads = saved
        s.state = state.copy()
