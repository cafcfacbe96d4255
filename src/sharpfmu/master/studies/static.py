"""Static study: nonlinear equilibrium under the full case loads (clamped structures)."""
from dataclasses import dataclass

import numpy as np

from sharpfmu.beam.solver import BeamSolver, NewtonSettings
from sharpfmu.beam.state import BeamState
from sharpfmu.beam.static import ConvergenceError
from sharpfmu.master.output import plots
from sharpfmu.master.output.results import write_table
from sharpfmu.master.studies.context import RunError

COLUMNS = [("node", "1", 1), ("R_a", "m", 3), ("Psi", "rad", 3), ("u_a", "m", 3)]


@dataclass(frozen=True)
class StaticResult:
    """The static ``state`` (BeamState) and the ``files`` written {label: Path}."""
    state: BeamState
    files: dict


def run(context) -> StaticResult:
    """Solve the static equilibrium; write static.csv (nodal R_a, Psi, displacement u_a) and a plot."""
    case, s, out, tip = context.case, context.case.study.static, context.out, context.options.tip
    if case.boundary.free_flight:
        raise RunError("static: needs a clamped case (boundary.kind = 'clamped'); this one flies free")
    solver = BeamSolver(context.model())
    try:
        solver.static(case.beam_loads(), s.load_steps, NewtonSettings(s.tolerance, s.max_iterations))
    except ConvergenceError as e:
        raise RunError(f"static: {e}; try more study.static.load_steps or max_iterations") from None
    R0_a = solver.model.R0_a
    rows = [{"node": n + 1, "R_a": q[:3], "Psi": q[3:], "u_a": q[:3] - R0_a[n]}
            for n, q in enumerate(solver.state.q)]
    files = {"static": write_table(out / "static.csv", COLUMNS, rows)}
    u_tip = solver.state.q[tip, :3] - R0_a[tip]
    print(f"static: tip node {tip + 1} displacement u_a = {np.array2string(u_tip, precision=5)} m")
    if context.options.plots:
        files["static_plot"] = plots.static_shape(R0_a, solver.state.R_a, solver.model.connectivity,
                                                  out / "static.png", title=f"{case.name}: static deformation")
    return StaticResult(solver.state, files)
