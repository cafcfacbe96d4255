"""The beam FMU: FMI variables mapped onto a ``Beam`` unit (one doStep = one Newmark step).

Model data (resources/, written by ``sharpfmu build``): ``beam.json``, the unit's BeamParams
(sharpfmu.beam.io). Exchanged variables are declared from sharpfmu.common.ports. The case's
nodal loads are applied at ``t + dt`` of every step, in addition to the input loads
``F_a``/``M_a`` (dead in a, held over the step); ``case_loads = false`` switches them off for
coupling. Clamped structures may sit in a moving frame a whose orientation (``quat_in``, for
gravity) and motion (``v_a_in`` ...) are inputs; in free flight v_a, omega_a and quat are the
FMU's own states, starting at rest from the configuration of the parameters ``R_a_0``,
``Psi_0``, ``quat_0`` (start: the reference configuration, frame a aligned with G), e.g. a
trimmed deformed state.
"""
from dataclasses import replace

import numpy as np

from sharpfmu.beam import io as beam_io
from sharpfmu.beam.newton import ConvergenceError
from sharpfmu.beam.params import BeamInputs
from sharpfmu.beam.unit import Beam
from sharpfmu.common import ports
from sharpfmu.common.fmi import SharpSlave
from sharpfmu.common.validation import finite_number, index

PARAMS_FILE = "beam.json"

# prescribed motion of frame a (clamped structures): input name -> (BeamInputs field, shape, unit, start, description)
FRAME_INPUTS = {
    "quat_in": ("quat", (4,), "1", [1.0, 0.0, 0.0, 0.0],
                "orientation of frame a in G, scalar-first quaternion a -> G (normalised by the FMU); "
                "orients gravity and the dead loads fixed in G"),
    "v_a_in": ("v_a", (3,), "m/s", 0.0, "prescribed velocity of the origin of frame a, in a"),
    "omega_a_in": ("omega_a", (3,), "rad/s", 0.0, "prescribed angular velocity of frame a, in a"),
    "v_a_dot_in": ("v_a_dot", (3,), "m/s2", 0.0, "prescribed time derivative of v_a, in a"),
    "omega_a_dot_in": ("omega_a_dot", (3,), "rad/s2", 0.0, "prescribed time derivative of omega_a, in a"),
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
        self.params = p = beam_io.read(self.resource(PARAMS_FILE))
        n, free, engines = p.n_nodes, p.free_flight, p.engines
        type(self).step_size, type(self).stop_time = p.step_size, p.stop_time  # DefaultExperiment (this FMU's class)
        self.parameter("sigma", p.sigma, unit="1",
                       description="flexibility sigma (Table 4): divides the torsional and bending stiffness of the sigma-scaled sections")
        self.parameter("alpha", p.newmark.alpha, unit="1",
                       description="Newmark numerical damping, gamma = 1/2 + alpha, in [0, 0.5)")
        self.parameter("newton_tolerance", p.newmark.newton.tol, unit="1",
                       description="relative residual tolerance of the Newton iterations of a step")
        self.parameter("newton_max_iterations", p.newmark.newton.max_iter, type=int,
                       description="maximum Newton iterations per step")
        self.parameter("gravity", p.gravity.enabled, type=bool,
                       description=f"apply gravity g_G = {p.gravity.g_G.tolist()} m/s2 to the structure")
        self.parameter("case_loads", p.case_loads, type=bool,
                       description="apply the case's nodal loads (times their histories) besides the inputs")
        if not free:
            self.parameter("static_start", p.static_start.enabled, type=bool,
                           description="start from the static equilibrium under the loads at t = 0")
        else:
            self.parameter_port(ports.R_a_0, p.model.R0_a, n_nodes=n,
                                description="initial nodal position in a (start: the reference R0_a; the reference "
                                            "node must stay at R0_a)")
            self.parameter_port(ports.Psi_0, 0.0, n_nodes=n,
                                description="initial nodal CRV from the reference triad (start 0; 0 at the reference node)")
            self.parameter_port(ports.quat_0, list(ports.quat_0.start),
                                description="initial orientation of frame a in G, scalar-first quaternion a -> G "
                                            "(normalised by the FMU)")
        self.input_port(ports.F_a, n_nodes=n)
        self.input_port(ports.M_a, n_nodes=n)
        if engines:
            names = ", ".join(f"{k + 1}: {e.name}" for k, e in enumerate(engines))
            self.input_port(ports.thrust, n_engines=len(engines), start=[e.thrust for e in engines],
                            description=f"thrust per engine ({names}), a follower force along the engine axis")
        if not free:
            for name, (_, shape, unit, start, text) in FRAME_INPUTS.items():
                self.input(name, shape=shape, unit=unit, start=start, description=text)
        for port in ports.NODAL_STATE + ports.FRAME_MOTION:
            self.output_port(port, n_nodes=n)
        if not free:
            k = len(p.model.clamped)
            self.output("F_support_a", shape=(k, 3), unit="N",
                        description="force each clamped node receives from its support, in a")
            self.output("M_support_a", shape=(k, 3), unit="N.m",
                        description="moment each clamped node receives from its support, in a")
        tip = f"the tip node (R_a[{p.tip_node + 1},:])"
        self.output("R_tip_a", shape=(3,), unit="m", description=f"position of {tip} in a")
        self.output("R_tip_G", shape=(3,), unit="m", description=f"position of {tip} in G")
        self.output("newton_iterations", type=int, description="Newton iterations of the last step")
        self.output("newton_residual", unit="1", description="final relative Newton residual of the last step")

    def initialize(self):
        io, p = self.io, self.params
        newton = replace(p.newmark.newton, tol=finite_number("newton_tolerance", float(io.newton_tolerance), positive=True),
                         max_iter=index("newton_max_iterations", int(io.newton_max_iterations), minimum=1))
        params = replace(p, sigma=float(io.sigma), newmark=replace(p.newmark, alpha=float(io.alpha), newton=newton),
                         gravity=replace(p.gravity, enabled=bool(io.gravity)), case_loads=bool(io.case_loads))
        if p.free_flight:
            beam = Beam(params, self.inputs(), R_a_0=io.R_a_0.copy(), Psi_0=io.Psi_0.copy(), quat_0=io.quat_0.copy())
        else:
            params = replace(params, static_start=replace(p.static_start, enabled=bool(io.static_start)))
            beam = Beam(params, self.inputs())
        self.write(beam.outputs())
        return beam

    def step(self, t, dt):
        t, dt = on_grid(t), on_grid(dt)
        try:
            out = self.library.step(t, dt, self.inputs())
        except ConvergenceError as e:
            raise ConvergenceError(f"{e}; try a smaller communication step, a larger newton_max_iterations "
                                   "or smaller loads") from None
        self.write(out)

    def save_library(self):
        """The Beam itself (its model data never change after initialization) and a copy of what
        evolves (``Beam.save``): no deep copy of the model at every fmi2GetFMUstate."""
        return None if self.library is None else (self.library, self.library.save())

    def restore_library(self, saved):
        if saved is not None:
            beam, evolving = saved
            beam.restore(evolving)
            saved = beam
        self.library = saved

    def inputs(self):
        """BeamInputs from the input variables (frame inputs: clamped structures only)."""
        io = self.io
        frame = {} if self.params.free_flight else {
            field: getattr(io, name) for name, (field, *_) in FRAME_INPUTS.items()}
        thrust = io.thrust if self.params.engines else np.zeros(0)
        return BeamInputs.at_rest(self.params, F_a=io.F_a, M_a=io.M_a, thrust=thrust, **frame)

    def write(self, out):
        """Output variables from BeamOutputs ``out``."""
        io = self.io
        for port in ports.NODAL_STATE + ports.FRAME_MOTION:
            getattr(io, port.name)[...] = getattr(out, port.name)
        if not self.params.free_flight:
            io.F_support_a[...] = out.F_support_a
            io.M_support_a[...] = out.M_support_a
        io.R_tip_a[...] = out.R_tip_a
        io.R_tip_G[...] = out.R_tip_G
        io.newton_iterations[...] = out.newton_iterations
        io.newton_residual[...] = out.newton_residual
