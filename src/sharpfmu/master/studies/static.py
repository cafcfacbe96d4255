"""Static study: nonlinear equilibrium under the full case loads (clamped structures)."""
import numpy as np

from sharpfmu.beam.solver import BeamSolver, NewtonSettings
from sharpfmu.beam.static import ConvergenceError
from sharpfmu.master import plots
from sharpfmu.master.results import write_table
from sharpfmu.master.studies.common import RunError

COLUMNS = [("node", "1", 1), ("R_a", "m", 3), ("Psi", "rad", 3), ("u_a", "m", 3)]


def run(r):
    """Solve the static equilibrium; write static.csv (nodal R_a, Psi, displacement u_a) and a plot."""
    case, s = r.case, r.case.study.static
    if case.boundary.free_flight:
        raise RunError("static: needs a clamped case (boundary.kind = 'clamped'); this one flies free")
    solver = BeamSolver(r.model())
    try:
        solver.static(case.beam_loads(), s.load_steps, NewtonSettings(s.tolerance, s.max_iterations))
    except ConvergenceError as e:
        raise RunError(f"static: {e}; try more study.static.load_steps or max_iterations") from None
    r.static_state = solver.state
    R0_a = solver.model.R0_a
    rows = [{"node": n + 1, "R_a": q[:3], "Psi": q[3:], "u_a": q[:3] - R0_a[n]}
            for n, q in enumerate(solver.state.q)]
    r.files["static"] = write_table(r.out / "static.csv", COLUMNS, rows)
    u_tip = solver.state.q[r.tip, :3] - R0_a[r.tip]
    print(f"static: tip node {r.tip + 1} displacement u_a = {np.array2string(u_tip, precision=5)} m")
    if r.plots:
        r.files["static_plot"] = plots.static_shape(R0_a, solver.state.R_a, solver.model.connectivity,
                                                    r.out / "static.png", title=f"{case.name}: static deformation")
