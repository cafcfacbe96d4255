"""Static aeroelastic study: steady UVLM <-> nonlinear static beam of a clamped case
(sharpfmu.master.analyses.aeroelastic)."""
from dataclasses import dataclass

import numpy as np

from sharpfmu.beam.assembly import BeamSystem
from sharpfmu.beam.state import BeamState
from sharpfmu.master.analyses.aeroelastic import (AeroelasticError, AeroelasticSolution, aero_loads_a, case_uvlm,
                                                  solve_static_aeroelastic, uvlm_inputs)
from sharpfmu.master.output import plots
from sharpfmu.master.output.results import write_table
from sharpfmu.master.studies.context import RunError

COLUMNS = [("node", "1", 1), ("R_a", "m", 3), ("Psi", "rad", 3), ("u_a", "m", 3), ("F_a", "N", 3),
           ("M_a", "N m", 3), ("F_rigid_a", "N", 3)]


@dataclass(frozen=True)
class StaticAeroelasticResult:
    """The static aeroelastic ``solution`` (AeroelasticSolution), its ``state`` (BeamState) and the
    ``files`` written {label: Path}."""
    solution: AeroelasticSolution
    files: dict

    @property
    def state(self) -> BeamState:
        return self.solution.state


def run(context) -> StaticAeroelasticResult:
    """Solve the static aeroelastic equilibrium; write static_aeroelastic.csv (nodal R_a, Psi, u_a, the
    aerodynamic loads F_a, M_a and the rigid-lattice forces F_rigid_a) and a plot of the shape."""
    case, out, tip = context.case, context.out, context.options.tip
    if case.boundary.free_flight or not case.surfaces:
        raise RunError("static_aeroelastic: needs a clamped case with [[surfaces]] (free flight: use 'trim')")
    model = context.model()
    uvlm, dt = case_uvlm(case)
    delta = [c.trim for c in case.flight.controls]
    reference = BeamState.reference(model)
    rigid = uvlm.solve_steady(uvlm_inputs(uvlm.params, reference, delta), dt)
    try:
        sol = solve_static_aeroelastic(BeamSystem(model), uvlm, case.beam_loads(), reference, delta, dt,
                                       case.study.static_aeroelastic)
    except AeroelasticError as e:
        raise RunError(f"{e}") from None
    L = aero_loads_a(sol.aero)
    rows = [{"node": n + 1, "R_a": q[:3], "Psi": q[3:], "u_a": q[:3] - model.R0_a[n], "F_a": L[n, :3],
             "M_a": L[n, 3:], "F_rigid_a": rigid.F_a[n]} for n, q in enumerate(sol.state.q)]
    files = {"static_aeroelastic": write_table(out / "static_aeroelastic.csv", COLUMNS, rows)}
    u_tip = sol.state.q[tip, :3] - model.R0_a[tip]
    print(f"static_aeroelastic: {sol.iterations} iterations (load residual {sol.residuals[-1]:.2e}); "
          f"CL {np.array2string(sol.aero.CL, precision=4)} (rigid {np.array2string(rigid.CL, precision=4)}); "
          f"tip node {tip + 1} u_a = {np.array2string(u_tip, precision=4)} m")
    if context.options.plots:
        files["static_aeroelastic_plot"] = plots.static_shape(
            model.R0_a, sol.state.R_a, model.connectivity, out / "static_aeroelastic.png",
            title=f"{case.name}: static aeroelastic deformation")
    return StaticAeroelasticResult(sol, files)
