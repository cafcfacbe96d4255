"""Static aeroelastic study: steady UVLM <-> nonlinear static beam of a clamped case (sharpfmu.master.aeroelastic)."""
import numpy as np

from sharpfmu.beam.assembly import BeamSystem
from sharpfmu.beam.state import BeamState
from sharpfmu.master import plots
from sharpfmu.master.aeroelastic import AeroelasticError, aero_loads_a, case_uvlm, solve_static_aeroelastic, uvlm_inputs
from sharpfmu.master.results import write_table
from sharpfmu.master.studies.common import RunError

COLUMNS = [("node", "1", 1), ("R_a", "m", 3), ("Psi", "rad", 3), ("u_a", "m", 3), ("F_a", "N", 3),
           ("M_a", "N m", 3), ("F_rigid_a", "N", 3)]


def run(r):
    """Solve the static aeroelastic equilibrium; write static_aeroelastic.csv (nodal R_a, Psi, u_a, the
    aerodynamic loads F_a, M_a and the rigid-lattice forces F_rigid_a) and a plot of the shape."""
    case = r.case
    if case.boundary.free_flight or not case.surfaces:
        raise RunError("static_aeroelastic: needs a clamped case with [[surfaces]] (free flight: use 'trim')")
    model = r.model()
    uvlm, dt = case_uvlm(case)
    delta = [c.trim for c in case.flight.controls]
    reference = BeamState.reference(model)
    rigid = uvlm.solve_steady(uvlm_inputs(uvlm.params, reference, delta), dt)
    try:
        sol = solve_static_aeroelastic(BeamSystem(model), uvlm, case.beam_loads(), reference, delta, dt,
                                       case.study.static_aeroelastic)
    except AeroelasticError as e:
        raise RunError(f"{e}") from None
    r.static_state = sol.state
    L = aero_loads_a(sol.aero)
    rows = [{"node": n + 1, "R_a": q[:3], "Psi": q[3:], "u_a": q[:3] - model.R0_a[n], "F_a": L[n, :3],
             "M_a": L[n, 3:], "F_rigid_a": rigid.F_a[n]} for n, q in enumerate(sol.state.q)]
    r.files["static_aeroelastic"] = write_table(r.out / "static_aeroelastic.csv", COLUMNS, rows)
    u_tip = sol.state.q[r.tip, :3] - model.R0_a[r.tip]
    print(f"static_aeroelastic: {sol.iterations} iterations (load residual {sol.residuals[-1]:.2e}); "
          f"CL {np.array2string(sol.aero.CL, precision=4)} (rigid {np.array2string(rigid.CL, precision=4)}); "
          f"tip node {r.tip + 1} u_a = {np.array2string(u_tip, precision=4)} m")
    if r.plots:
        r.files["static_aeroelastic_plot"] = plots.static_shape(
            model.R0_a, sol.state.R_a, model.connectivity, r.out / "static_aeroelastic.png",
            title=f"{case.name}: static aeroelastic deformation")
