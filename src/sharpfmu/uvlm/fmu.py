"""The UVLM FMU: FMI variables of one case mapped onto a ``UVLM`` (one doStep = one wake row shed).

Model data (resources/, written by ``sharpfmu.master.build``): ``case.json``, the case file as one document (its bases merged)
(its ``[[surfaces]]`` on the beam nodes and ``[aero]``). The beam inputs carry the beam
FMU's output names (R_a, Psi, R_a_dot, Psi_dot, v_a, omega_a, quat, p_G) and the nodal
loads its input names (F_a, M_a), so the two wire one to one. Start values of the inputs
are the reference configuration at rest, so the FMU alone is a rigid wing in the free
stream. The inputs of a doStep describe the structure at its end, t + dt. If the inputs at
the end of initialization do not make a valid lattice (an importer such as libcosim may
have copied not yet computed outputs of the beam FMU into them), the lattice is built from
the inputs of the first doStep instead (logged as a warning).
"""
from dataclasses import replace

import numba
import numpy as np
from pythonfmu.enums import Fmi2Status

from sharpfmu.common.fmi import SharpSlave
from sharpfmu.uvlm import UVLM, Gust, UVLMInputs
from sharpfmu.uvlm.paraview import UVLMSeries
from sharpfmu.master.case import load_case

CASE_FILE = "case.json"
GUST_KINDS = {0: None, 1: "1-cos", 2: "sharp"}  # Integer parameter gust_kind -> Gust.kind

# beam-state inputs: FMU name -> (UVLMInputs field, unit, description)
NODAL_INPUTS = {
    "R_a": ("R_a", "m", "beam nodal position in a (beam FMU output R_a)"),
    "Psi": ("Psi", "rad", "beam nodal CRV, rotation of the node triad from its reference (beam FMU output Psi)"),
    "R_a_dot": ("R_a_dot", "m/s", "time derivative of R_a"),
    "Psi_dot": ("Psi_dot", "rad/s", "time derivative of Psi"),
}
FRAME_INPUTS = {
    "v_a": ((3,), "m/s", 0.0, "velocity of the origin of frame a, in a"),
    "omega_a": ((3,), "rad/s", 0.0, "angular velocity of frame a, in a"),
    "quat": ((4,), "1", [1.0, 0.0, 0.0, 0.0], "orientation of frame a, unit scalar-first quaternion a -> G"),
    "p_G": ((3,), "m", 0.0, "position of the origin of frame a in G"),
}


class UVLMSlave(SharpSlave):
    """Unsteady vortex-lattice aerodynamics of a case's lifting surfaces (SHARP Sec. II, IV.A-B)."""

    description = "sharpfmu uvlm: unsteady vortex-lattice aerodynamics with free or prescribed wake (SHARP Sec. II)"

    def declare(self):
        self.case = load_case(self.resource(CASE_FILE))
        self._vtk = None  # (folder, UVLMSeries): file output, not FMU state
        case, aero, n = self.case, self.case.aero, self.case.structure.n_nodes
        type(self).step_size = aero.step_size(case.surfaces)  # DefaultExperiment: wake panel = chordwise panel
        gust = aero.gust or Gust(amplitude=0.0)
        self.gust_direction_G = gust.direction_G
        for name, value, unit, text in (
                ("V_inf", aero.V_inf, "m/s", "free-stream speed"),
                ("rho", aero.rho, "kg/m3", "air density"),
                ("alpha", aero.alpha, "rad", "angle of attack of the free stream in G"),
                ("beta", aero.beta, "rad", "sideslip angle of the free stream in G"),
                ("core_radius", aero.core_radius, "m", "vortex core radius (Vatistas n = 2) of every segment"),
                ("epsilon", aero.epsilon, "1", "time-integration point of the non-penetration condition, in [0, 1]"),
                ("gust_length", gust.length, "m", "gust length (1-cos)"),
                ("gust_amplitude", gust.amplitude, "m/s", f"gust velocity amplitude along {list(gust.direction_G)} in G"),
                ("gust_x0", gust.x0, "m", "x_G of the gust front at t = 0")):
            self.parameter(name, value, unit=unit, description=text)
        kind = {v: k for k, v in GUST_KINDS.items()}[aero.gust.kind if aero.gust else None]
        self.parameter("gust_kind", kind, type=int, description="gust: 0 none, 1 one-minus-cosine, 2 sharp-edged")
        self.parameter("wake_rows", aero.wake_rows, type=int, description="wake rows kept per surface (truncation)")
        self.parameter("free_wake", aero.free_wake, type=bool,
                       description="convect the wake with the induced velocities (free) or the free stream")
        self.parameter("steady_start", aero.steady_start, type=bool,
                       description="start from the steady solution for the initial inputs (else from rest, no wake)")
        self.parameter("vtk_dir", "", type=str,
                       description="folder for ParaView files of the lattice and wake (lattice.pvd, wake.pvd); "
                                   "empty: none")
        self.parameter("vtk_every", 1, type=int, description="ParaView files every that many communication steps")
        self.parameter("threads", 0, type=int,
                       description="threads of the Biot-Savart kernels (0: all cores; 1 is faster when the cores "
                                   "are busy with other work)")
        for name, (_, unit, text) in NODAL_INPUTS.items():
            start = case.structure.R0_a if name == "R_a" else 0.0
            self.input(name, shape=(n, 3), unit=unit, start=start, description=text)
        for name, (shape, unit, start, text) in FRAME_INPUTS.items():
            self.input(name, shape=shape, unit=unit, start=start, description=text)
        for name in case.controls:
            self.input(f"delta_{name}", unit="rad", description=f"deflection of control surface {name!r}, "
                                                                 "positive trailing edge down")
        self.output("F_a", shape=(n, 3), unit="N", description="aerodynamic nodal force in a (beam FMU input F_a)")
        self.output("M_a", shape=(n, 3), unit="N.m",
                    description="aerodynamic nodal moment about the node in a (beam FMU input M_a)")
        for name, unit, text in (("F_total_a", "N", "resultant aerodynamic force in a"),
                                 ("M_total_a", "N.m", "resultant aerodynamic moment about the origin of a, in a"),
                                 ("F_total_G", "N", "resultant aerodynamic force in G"),
                                 ("M_total_G", "N.m", "resultant aerodynamic moment about the origin of a, in G")):
            self.output(name, shape=(3,), unit=unit, description=text)
        k = len(case.surfaces)
        names = ", ".join(f"{i + 1}: {s.name}" for i, s in enumerate(case.surfaces))
        for name, text in (("CL", "lift coefficient"), ("CDi", "induced drag coefficient"),
                           ("CM", "pitching moment coefficient about the origin of a")):
            self.output(name, shape=(k,), unit="1", description=f"{text} per surface ({names}), wind axes")
        self.output("Gamma_w_total", unit="m2/s", description="sum of the wake ring circulations, all surfaces")
        self.output("Gamma_b_max", unit="m2/s", description="largest |bound ring circulation|")

    # ---- library ----------------------------------------------------------------------------
    def initialize(self):
        params = self.params()
        params.validate()
        try:
            return self.start(params, self.inputs())
        except ValueError as e:  # e.g. libcosim wired in the beam FMU's outputs before they were computed
            self.log(f"initial inputs refused ({e}); the lattice is built from the inputs of the first doStep",
                     Fmi2Status.warning)
            return None

    def step(self, t, dt):
        threads = int(self.io.threads)
        if threads < 0:
            raise ValueError(f"parameter threads must be >= 0, got {threads}")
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
            surface = np.repeat(np.arange(len(self.case.surfaces)), [s.M * s.N for s in self.case.surfaces])
            self._vtk[1].add(k, self.library.state, surface)

    def start(self, params, inputs):
        """UVLM at rest (no wake) on the lattice of ``inputs``, or in its steady solution (steady_start)."""
        model = UVLM(params, inputs)
        if bool(self.io.steady_start):
            self.write(model.solve_steady(inputs, type(self).step_size))
        return model

    def params(self):
        """UVLMParams of the case with the FMU's parameters."""
        io = self.io
        kind = GUST_KINDS.get(int(io.gust_kind), "unknown")
        if kind == "unknown":
            raise ValueError(f"parameter gust_kind must be 0, 1 or 2, got {int(io.gust_kind)}")
        gust = None if kind is None else Gust(kind=kind, length=float(io.gust_length),
                                              amplitude=float(io.gust_amplitude), x0=float(io.gust_x0),
                                              direction_G=self.gust_direction_G)
        return replace(self.case.uvlm_params(), V_inf=float(io.V_inf), rho=float(io.rho), alpha=float(io.alpha),
                       beta=float(io.beta), wake_rows=int(io.wake_rows), free_wake=bool(io.free_wake),
                       core_radius=float(io.core_radius), epsilon=float(io.epsilon), gust=gust)

    def inputs(self):
        """UVLMInputs (copies) from the input variables."""
        io = self.io
        nodal = {field: getattr(io, name).copy() for name, (field, _, _) in NODAL_INPUTS.items()}
        frame = {name: getattr(io, name).copy() for name in FRAME_INPUTS}
        delta = np.array([float(getattr(io, f"delta_{c}")) for c in self.case.controls])
        return UVLMInputs(**nodal, **frame, delta=delta)

    def write(self, out):
        """Outputs from UVLMOutputs."""
        io = self.io
        for name in ("F_a", "M_a", "F_total_a", "M_total_a", "F_total_G", "M_total_G", "CL", "CDi", "CM"):
            getattr(io, name)[...] = getattr(out, name)
        io.Gamma_w_total[...] = out.Gamma_w_total
        io.Gamma_b_max[...] = np.max(np.abs(out.Gamma_b))
