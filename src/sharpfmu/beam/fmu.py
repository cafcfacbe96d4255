"""The beam FMU: FMI variables of one case mapped onto a BeamSolver (one doStep = one Newmark step).

Model data (resources/, written by ``sharpfmu.master.build``): ``case.json``, the case file as one
document (bases merged; the validated, documented model description: structure, boundary, loads and their
histories, gravity, study settings), and ``beam.json`` (what the build resolved: the tip
node). The case's nodal loads are applied at ``t + dt`` of every step, in addition to the
input loads ``F_a``/``M_a`` (dead in a, held over the step); ``case_loads = false``
switches them off for coupling. Clamped structures may sit in a moving frame a whose
orientation (``quat_in``, for gravity) and motion (``v_a_in`` ...) are inputs; in free
flight v_a, omega_a and quat are the FMU's own states, starting at rest from the
configuration of the parameters ``R_a_0``, ``Psi_0``, ``quat_0`` (start: the reference
configuration, frame a aligned with G), e.g. a trimmed deformed state.
"""
from dataclasses import replace
import json

import numpy as np

from sharpfmu.beam.dynamic import NewmarkSettings
from sharpfmu.beam.loads import BeamLoads
from sharpfmu.beam.solver import BeamSolver
from sharpfmu.beam.state import FrameState
from sharpfmu.beam.static import ConvergenceError, NewtonSettings
from sharpfmu.common.fmi import SharpSlave
from sharpfmu.master.case import load_case
from sharpfmu.master.case.study import DynamicSettings

CASE_FILE = "case.json"
SETTINGS_FILE = "beam.json"

# prescribed motion of frame a (clamped structures): input name -> (shape, unit, start, description)
FRAME_INPUTS = {
    "quat_in": ((4,), "1", [1.0, 0.0, 0.0, 0.0],
                "orientation of frame a in G, scalar-first quaternion a -> G (normalised by the FMU); "
                "orients gravity and the dead loads fixed in G"),
    "v_a_in": ((3,), "m/s", 0.0, "prescribed velocity of the origin of frame a, in a"),
    "omega_a_in": ((3,), "rad/s", 0.0, "prescribed angular velocity of frame a, in a"),
    "v_a_dot_in": ((3,), "m/s2", 0.0, "prescribed time derivative of v_a, in a"),
    "omega_a_dot_in": ((3,), "rad/s2", 0.0, "prescribed time derivative of omega_a, in a"),
}


def on_grid(x: float) -> float:
    """``x`` rounded to 12 significant digits. Importers that form the step size as a difference
    of times (libcosim: integer ns, h = 0.0099999999999999811 instead of 0.01) then take the
    bit-identical Newmark step of those that pass it as given (fmpy): a 1-ulp change of dt moves
    stiff-section outputs by round-off times the stiffness (1e-7 relative in support loads at EA = 1e9)."""
    return float(f"{x:.12g}")


class BeamSlave(SharpSlave):
    """Geometrically-exact composite beam (SHARP Sec. III), clamped or free flying."""

    description = "sharpfmu beam: geometrically-exact composite beam, Newmark-beta dynamics (SHARP Sec. III)"

    def declare(self):
        self.case = load_case(self.resource(CASE_FILE))
        self.tip = json.loads(self.resource(SETTINGS_FILE).read_text())["tip_node"]
        case, n = self.case, self.case.structure.n_nodes
        self.free_flight = case.boundary.free_flight
        # DefaultExperiment step: the case's structural dt, else the UVLM's (one wake row), else 0.01 s
        dt = case.aero.step_size(case.surfaces) if case.surfaces else type(self).step_size
        dyn = case.study.dynamic or DynamicSettings(dt=dt, t_end=dt)
        type(self).step_size = dyn.dt  # DefaultExperiment stepSize: the case's dt (class of this FMU only)
        self.parameter("sigma", case.structure.stiffness_scale, unit="1",
                       description="flexibility sigma (Table 4): divides the torsional and bending stiffness of the sigma-scaled sections")
        self.parameter("alpha", dyn.alpha, unit="1",
                       description="Newmark numerical damping, gamma = 1/2 + alpha, in [0, 0.5)")
        self.parameter("newton_tolerance", dyn.tolerance, unit="1",
                       description="relative residual tolerance of the Newton iterations of a step")
        self.parameter("newton_max_iterations", dyn.max_iterations, type=int,
                       description="maximum Newton iterations per step")
        self.parameter("gravity", case.gravity.enabled, type=bool,
                       description=f"apply gravity g_G = {case.gravity.g_G.tolist()} m/s2 to the structure")
        self.parameter("case_loads", True, type=bool,
                       description="apply the case's nodal loads (times their histories) besides the inputs")
        if not self.free_flight:
            self.parameter("static_start", False, type=bool,
                           description="start from the static equilibrium under the loads at t = 0")
        else:
            self.parameter("R_a_0", case.structure.R0_a, shape=(n, 3), unit="m",
                           description="initial nodal position in a (start: the reference R0_a; the reference "
                                       "node must stay at R0_a)")
            self.parameter("Psi_0", 0.0, shape=(n, 3), unit="rad",
                           description="initial nodal CRV from the reference triad (start 0; 0 at the reference node)")
            self.parameter("quat_0", [1.0, 0.0, 0.0, 0.0], shape=(4,), unit="1",
                           description="initial orientation of frame a in G, scalar-first quaternion a -> G "
                                       "(normalised by the FMU)")
        self.input("F_a", shape=(n, 3), unit="N", description="nodal force in a (aerodynamics), dead over a step")
        self.input("M_a", shape=(n, 3), unit="N.m", description="nodal moment in a (aerodynamics), dead over a step")
        if case.engines:
            names = ", ".join(f"{k + 1}: {e.name}" for k, e in enumerate(case.engines))
            self.input("thrust", shape=(len(case.engines),), unit="N", start=[e.thrust for e in case.engines],
                       description=f"thrust per engine ({names}), a follower force along the engine axis")
        if not self.free_flight:
            for name, (shape, unit, start, text) in FRAME_INPUTS.items():
                self.input(name, shape=shape, unit=unit, start=start, description=text)
        self.output("R_a", shape=(n, 3), unit="m", description="nodal position in a")
        self.output("Psi", shape=(n, 3), unit="rad", description="nodal CRV, rotation of the node triad from its reference")
        self.output("R_a_dot", shape=(n, 3), unit="m/s", description="time derivative of R_a")
        self.output("Psi_dot", shape=(n, 3), unit="rad/s", description="time derivative of Psi")
        self.output("v_a", shape=(3,), unit="m/s", description="velocity of the origin of frame a, in a")
        self.output("omega_a", shape=(3,), unit="rad/s", description="angular velocity of frame a, in a")
        self.output("quat", shape=(4,), unit="1", description="orientation of frame a, scalar-first quaternion a -> G")
        self.output("p_G", shape=(3,), unit="m", description="position of the origin of frame a in G")
        if not self.free_flight:
            k = len(case.boundary.nodes)
            self.output("F_support_a", shape=(k, 3), unit="N",
                        description="force each clamped node receives from its support, in a")
            self.output("M_support_a", shape=(k, 3), unit="N.m",
                        description="moment each clamped node receives from its support, in a")
        tip = f"the tip node (R_a[{self.tip + 1},:])"
        self.output("R_tip_a", shape=(3,), unit="m", description=f"position of {tip} in a")
        self.output("R_tip_G", shape=(3,), unit="m", description=f"position of {tip} in G")
        self.output("newton_iterations", type=int, description="Newton iterations of the last step")
        self.output("newton_residual", unit="1", description="final relative Newton residual of the last step")

    # ---- library ----------------------------------------------------------------------------
    def initialize(self):
        io = self.io
        settings = NewmarkSettings(float(io.alpha), NewtonSettings(float(io.newton_tolerance),
                                                                   int(io.newton_max_iterations)))
        solver = BeamSolver(self.case.beam_model(float(io.sigma)), free_flight=self.free_flight,
                            settings=settings, frame=self.prescribed_frame())
        if self.free_flight:
            self.initial_state(solver)
        loads = self.loads(0.0)
        if not self.free_flight and bool(io.static_start):
            static = self.case.study.static
            solver.static(loads, static.load_steps, NewtonSettings(static.tolerance, static.max_iterations))
        solver.start(loads)
        self.write(solver, loads)
        return solver

    def initial_state(self, solver):
        """Free flight: the solver's state at rest in the configuration R_a_0, Psi_0, quat_0."""
        io, st = self.io, solver.state
        norm = np.linalg.norm(io.quat_0)
        if not norm > 0.0:
            raise ValueError("parameter quat_0 is zero: not an orientation")
        ref = self.case.boundary.nodes[0]
        R0 = self.case.structure.R0_a[ref]
        if np.abs(io.R_a_0[ref] - R0).max() > 1e-9 * max(1.0, np.abs(R0).max()) or np.abs(io.Psi_0[ref]).max() > 1e-9:
            raise ValueError(f"R_a_0/Psi_0: the reference node {ref + 1} carries frame a and must stay at "
                             f"R_a = {R0.tolist()}, Psi = 0 (got {io.R_a_0[ref].tolist()}, {io.Psi_0[ref].tolist()})")
        st.q[:, :3] = io.R_a_0
        st.q[:, 3:] = io.Psi_0
        st.frame.quat = io.quat_0 / norm

    def step(self, t, dt):
        t, dt = on_grid(t), on_grid(dt)
        loads = self.loads(t + dt)
        try:
            self.library.step(dt, loads, self.prescribed_frame())
        except ConvergenceError as e:
            raise ConvergenceError(f"{e}; try a smaller communication step, a larger newton_max_iterations "
                                   "or smaller loads") from None
        self.write(self.library, loads)

    def loads(self, t):
        """BeamLoads at time t: the case's loads (if on), gravity (if on), the input loads in a
        and the engines' follower thrust from the ``thrust`` inputs."""
        io, n, engines = self.io, self.case.structure.n_nodes, self.case.engines
        case = self.case.beam_loads(t, thrust=np.zeros(len(engines))) if bool(io.case_loads) else BeamLoads()
        dead_a = case.nodal("dead_a", n) + np.hstack([io.F_a, io.M_a])
        follower_B = case.nodal("follower_B", n) + (self.case.engine_loads(io.thrust) if engines else 0.0)
        g_G = self.case.gravity.g_G if bool(io.gravity) else np.zeros(3)
        return replace(case, dead_a=dead_a, follower_B=follower_B, gravity_G=g_G)

    def prescribed_frame(self):
        """FrameState of a from the frame inputs (clamped), None in free flight."""
        if self.free_flight:
            return None
        io = self.io
        norm = np.linalg.norm(io.quat_in)
        if norm == 0.0:
            raise ValueError("input quat_in is zero: not an orientation")
        return FrameState(io.v_a_in.copy(), io.omega_a_in.copy(), io.v_a_dot_in.copy(),
                          io.omega_a_dot_in.copy(), io.quat_in / norm)

    def write(self, solver, loads):
        """Outputs from the solver's state (``loads``: those of that state, for support loads)."""
        io, st = self.io, solver.state
        io.R_a[...] = st.R_a
        io.Psi[...] = st.Psi
        io.R_a_dot[...] = st.qd[:, :3]
        io.Psi_dot[...] = st.qd[:, 3:]
        io.v_a[...] = st.frame.v_a
        io.omega_a[...] = st.frame.omega_a
        io.quat[...] = st.frame.quat
        io.p_G[...] = st.p_G
        if not self.free_flight:
            support = solver.support_loads_a(loads)
            io.F_support_a[...] = support[:, :3]
            io.M_support_a[...] = support[:, 3:]
        io.R_tip_a[...] = st.R_a[self.tip]
        io.R_tip_G[...] = solver.positions_G()[self.tip]
        io.newton_iterations[...] = solver.last_iterations
        io.newton_residual[...] = solver.last_residual

