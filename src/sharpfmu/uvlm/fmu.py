"""The UVLM FMU: FMI variables of one model mapped onto a ``UVLM`` (one doStep = one wake row shed).

Model data (resources/, written by ``sharpfmu.master.build``): ``uvlm.json``, the unit's
UVLMDocument (``sharpfmu.uvlm.io``). The exchanged variables are declared from
``sharpfmu.common.ports``: the beam's outputs R_a, Psi, R_a_dot, Psi_dot, v_a, omega_a, quat,
p_G as inputs, the nodal loads F_a, M_a (the beam's inputs) as outputs; the density ``rho`` is
an input too (flightdyn's output at the altitude of a; start: the document's density), so the
loads follow the altitude step by step; ``v_gust_G`` (start 0) is a gust velocity uniform in
space that a gust model may drive, added to the free stream (UVLMInputs.v_gust_G). Start
values of the inputs are the reference configuration at rest with the controls at their trim,
so the FMU alone is a rigid wing in the free stream; ``delta_dot_NAME`` (start 0) is the rate of each
control (UVLMInputs.delta_dot: the turning surface's own velocity). The inputs of a doStep describe the
structure at its end, t + dt. If the inputs at the end of initialization do not make a valid
lattice (an importer such as libcosim may have copied not yet computed outputs of the beam FMU
into them), the lattice is built from the inputs of the first doStep instead (logged as a
warning).
"""
from dataclasses import replace

import numba
import numpy as np
from pythonfmu.enums import Fmi2Status

from sharpfmu.common import ports
from sharpfmu.common.fmi import Enumeration, SharpSlave
from sharpfmu.common.validation import finite_number, index
from sharpfmu.uvlm import UVLM, Gust, UVLMInputs
from sharpfmu.uvlm import io as uvlm_io
from sharpfmu.uvlm.paraview import UVLMSeries

DOCUMENT_FILE = "uvlm.json"
GUST_KINDS = {0: None, 1: "1-cos", 2: "sharp"}  # Integer parameter gust_kind -> Gust.kind
GUST_KIND = Enumeration("GustKind", "gust profile (sharpfmu.uvlm.gust)", ("none", "1-cos", "sharp"),
                        ("no gust", "one-minus-cosine over gust_length", "sharp-edged"))
STEADY_WAKES = {0: "finite", 1: "semi_infinite"}  # Integer parameter steady_wake -> UVLMParams.steady_wake
STEADY_WAKE = Enumeration("SteadyWake", "wake of the steady start (UVLMParams.steady_wake)", tuple(STEADY_WAKES.values()),
                          ("the wake_rows rows of V dt that doStep keeps", "the last wake line far downstream"))

INPUTS = ports.NODAL_STATE + ports.FRAME_MOTION + (ports.v_gust_G,)  # the array UVLMInputs fields of the same names
# inputs whose text here says more than the port's
DESCRIPTIONS = {"R_a": "beam nodal position in a (beam FMU output R_a)",
                "Psi": "beam nodal CRV, rotation of the node triad from its reference (beam FMU output Psi)"}
OUTPUTS = ports.NODAL_LOADS + ports.RESULTANT_LOADS


class UVLMSlave(SharpSlave):
    """Unsteady vortex-lattice aerodynamics of a model's lifting surfaces (SHARP Sec. II, IV.A-B)."""

    description = "sharpfmu uvlm: unsteady vortex-lattice aerodynamics with free or prescribed wake (SHARP Sec. II)"

    def declare(self):
        self.document = doc = uvlm_io.read(self.resource(DOCUMENT_FILE))
        self._vtk = None  # (folder, UVLMSeries): file output, not FMU state
        p, n = doc.params, doc.params.n_nodes
        type(self).step_size, type(self).stop_time = doc.step_size, doc.stop_time  # DefaultExperiment
        gust = p.gust or Gust(amplitude=0.0)
        self.gust_direction_G = gust.direction_G
        self.parameter("V_inf", p.V_inf, unit="m/s", description="free-stream speed")
        self.parameter_port(ports.alpha, p.alpha)
        for name, value, unit, text in (
                ("beta", p.beta, "rad", "sideslip angle of the free stream in G"),
                ("core_radius", p.core_radius, "m", "vortex core radius (Vatistas n = 2) of every segment"),
                ("epsilon", p.epsilon, "1", "time-integration point of the non-penetration condition, in [0, 1]"),
                ("gust_length", gust.length, "m", "gust length (1-cos)"),
                ("gust_amplitude", gust.amplitude, "m/s", f"gust velocity amplitude along {list(gust.direction_G)} in G"),
                ("gust_x0", gust.x0, "m", "x_G of the gust front at t = 0")):
            self.parameter(name, value, unit=unit, description=text)
        kind = {v: k for k, v in GUST_KINDS.items()}[p.gust.kind if p.gust else None]
        self.parameter("gust_kind", kind, type=int, description="gust: 0 none, 1 one-minus-cosine, 2 sharp-edged",
                       enumeration=GUST_KIND)
        if p.turbulence is not None:  # the field's spectrum, scales and grid are the document's
            self.parameter("turbulence_seed", p.turbulence.seed, type=int,
                           description="seed of the turbulence field (numpy Generator), 0 <= seed < 2**31")
            for c, sigma in zip("uvw", p.turbulence.sigma):
                self.parameter(f"turbulence_sigma_{c}", sigma, unit="m/s",
                               description=f"turbulence intensity of {c} ({p.turbulence.spectrum} spectrum)")
        self.parameter("wake_rows", p.wake_rows, type=int, description="wake rows kept per surface (truncation)")
        self.parameter("free_wake", p.free_wake, type=bool,
                       description="convect the wake with the induced velocities (free) or the free stream")
        self.parameter("steady_wake", {v: k for k, v in STEADY_WAKES.items()}[p.steady_wake], type=int,
                       description="wake of the steady start: 0 finite (the wake_rows rows doStep keeps), "
                                   "1 semi-infinite", enumeration=STEADY_WAKE)
        self.parameter_port(ports.steady_start, doc.steady_start)
        n_panels = sum(s.M * s.N for s in p.surfaces)
        self.parameter_port(ports.steady_given, False)
        self.parameter_port(ports.Gamma_b_0, 0.0, n_panels=n_panels)
        self.parameter_port(ports.X_w_0, 0.0, n_wake_corners=sum((p.wake_rows + 1) * (s.N + 1) for s in p.surfaces))
        self.parameter("vtk_dir", "", type=str,
                       description="folder for ParaView files of the lattice and wake (lattice.pvd, wake.pvd); "
                                   "empty: none")
        self.parameter("vtk_every", 1, type=int, description="ParaView files every that many communication steps")
        self.parameter("threads", 0, type=int,
                       description="threads of the Biot-Savart kernels (0: all cores; 1 is faster when the cores "
                                   "are busy with other work)")
        for port in INPUTS:
            self.input_port(port, start=p.R0_a if port is ports.R_a else None,
                            description=DESCRIPTIONS.get(port.name), n_nodes=n)
        self.input_port(ports.rho, start=p.rho,
                        description=f"{ports.rho.description} (flightdyn FMU output rho; start: the model's {p.rho})")
        self.controls = [ports.control(name) for name in doc.controls]
        for port, trim in zip(self.controls, doc.delta_trim):
            self.input_port(port, start=trim)  # the flightdyn's initial command
        self.control_rates = [ports.control_rate(name) for name in doc.controls]
        for port in self.control_rates:
            self.input_port(port, start=0.0)
        for port in OUTPUTS:
            self.output_port(port, n_nodes=n)
        for name, unit, text in (("F_total_G", "N", "resultant aerodynamic force in G"),
                                 ("M_total_G", "N.m", "resultant aerodynamic moment about the origin of a, in G")):
            self.output(name, shape=(3,), unit=unit, description=text)
        names = ", ".join(f"{i + 1}: {s.name}" for i, s in enumerate(p.surfaces))
        for name, text in (("CL", "lift coefficient"), ("CDi", "induced drag coefficient"),
                           ("CM", "pitching moment coefficient about the origin of a")):
            self.output(name, shape=(len(p.surfaces),), unit="1",
                        description=f"{text} per surface ({names}), wind axes")
        self.output("Gamma_w_total", unit="m2/s", description="sum of the wake ring circulations, all surfaces")
        self.output("Gamma_b_max", unit="m2/s", description="largest |bound ring circulation|")

    # ---- library ----------------------------------------------------------------------------
    def initialize(self):
        params = self.params()
        finite_number("V_inf", params.V_inf, positive=True)  # the wake rows are dt V_inf long
        index("threads", int(self.io.threads))
        params.validate()
        if bool(self.io.steady_given) and params.wake_rows != self.document.params.wake_rows:
            raise ValueError(f"steady_given: X_w_0 holds wakes of the built wake_rows = "
                             f"{self.document.params.wake_rows}, the parameter wake_rows is {params.wake_rows}")
        try:
            return self.start(params, self.inputs())
        except ValueError as e:  # e.g. libcosim wired in the beam FMU's outputs before they were computed
            self.log(f"initial inputs refused ({e}); the lattice is built from the inputs of the first doStep",
                     Fmi2Status.warning)
            return None

    def step(self, t, dt):
        threads = int(self.io.threads)  # >= 0 (initialize)
        numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS) or numba.config.NUMBA_NUM_THREADS)
        inputs = self.inputs()
        if self.library is None:
            self.library = self.start(self.params(), inputs)
        if round(t / dt) == 0:
            self.paraview(0)
        self.write(self.library.step(t, dt, inputs))
        self.paraview(int(round((t + dt) / dt)))

    def paraview(self, k):
        """ParaView files of the current state (communication step ``k``) when k is a multiple of
        vtk_every; a repeated (rolled-back) step rewrites its file and drops later ones."""
        folder, every = str(self.io.vtk_dir.item()), int(self.io.vtk_every)
        if folder and every > 0 and k % every == 0:
            if self._vtk is None or self._vtk[0] != folder:
                self._vtk = (folder, UVLMSeries(folder))
            surfaces = self.document.params.surfaces
            surface = np.repeat(np.arange(len(surfaces)), [s.M * s.N for s in surfaces])
            self._vtk[1].add(k, self.library.state, surface)

    def start(self, params, inputs):
        """UVLM at rest (no wake) on the lattice of ``inputs``, or in its steady solution (steady_start):
        the state Gamma_b_0, X_w_0 given (steady_given: a trim's, with the wake_rows it was built for),
        else solved."""
        model = UVLM(params, inputs)
        if bool(self.io.steady_start) and bool(self.io.steady_given):
            self.write(model.start_steady(inputs, self.io.Gamma_b_0, self.io.X_w_0))
        elif bool(self.io.steady_start):
            self.write(model.solve_steady(inputs, self.document.step_size))
        return model

    def params(self):
        """The document's UVLMParams with the FMU's parameters."""
        io = self.io
        kind = GUST_KINDS.get(int(io.gust_kind), "unknown")
        if kind == "unknown":
            raise ValueError(f"parameter gust_kind must be 0, 1 or 2, got {int(io.gust_kind)}")
        if int(io.steady_wake) not in STEADY_WAKES:
            raise ValueError(f"parameter steady_wake must be 0 or 1, got {int(io.steady_wake)}")
        gust = None if kind is None else Gust(kind=kind, length=float(io.gust_length),
                                              amplitude=float(io.gust_amplitude), x0=float(io.gust_x0),
                                              direction_G=self.gust_direction_G)
        turbulence = self.document.params.turbulence
        if turbulence is not None:
            turbulence = replace(turbulence, seed=int(io.turbulence_seed),
                                 sigma=tuple(float(getattr(io, f"turbulence_sigma_{c}")) for c in "uvw"))
        return replace(self.document.params, V_inf=float(io.V_inf), alpha=float(io.alpha),
                       beta=float(io.beta), wake_rows=int(io.wake_rows), free_wake=bool(io.free_wake),
                       steady_wake=STEADY_WAKES[int(io.steady_wake)],
                       core_radius=float(io.core_radius), epsilon=float(io.epsilon), gust=gust,
                       turbulence=turbulence)

    def inputs(self):
        """UVLMInputs (copies) from the input variables."""
        values = {port.name: getattr(self.io, port.name).copy() for port in INPUTS}
        delta, delta_dot = (np.array([float(getattr(self.io, port.name)) for port in group])
                            for group in (self.controls, self.control_rates))
        return UVLMInputs(**values, delta=delta, delta_dot=delta_dot, rho=float(self.io.rho))

    def write(self, out):
        """Outputs from UVLMOutputs."""
        io = self.io
        for name in ("F_a", "M_a", "F_total_a", "M_total_a", "F_total_G", "M_total_G", "CL", "CDi", "CM"):
            getattr(io, name)[...] = getattr(out, name)
        io.Gamma_w_total[...] = out.Gamma_w_total
        io.Gamma_b_max[...] = np.max(np.abs(out.Gamma_b))
