"""Steady aero-only study (``[study.aero_steady]``): the steady UVLM (prescribed wake, finite or
semi-infinite as ``[aero] steady_wake``) of the case's surfaces on the rigid, undeformed lattice,
no beam solve, for every alpha x beta; the vehicle's CL, CD, CY, Cl, Cm, Cn (sharpfmu.master.analyses.aero_coefficients).

The library is called directly (``UVLM.solve_steady``, what the uvlm FMU's steady start runs):
a steady point needs no time stepping and no FMU.
"""
from dataclasses import dataclass, replace

import numpy as np

from sharpfmu.uvlm import UVLM, UVLMInputs
from sharpfmu.master.analyses.aero_coefficients import COEFFICIENTS, CoefficientReference
from sharpfmu.master.output import plots
from sharpfmu.master.output.results import write_table
from sharpfmu.master.studies.context import RunError

COLUMNS = ([("alpha", "rad", 1), ("beta", "rad", 1)] + [(c, "1", 1) for c in COEFFICIENTS]
           + [("F_G", "N", 3), ("M_G", "N m", 3)])


@dataclass(frozen=True)
class AeroSteadyResult:
    """One row per (alpha, beta) point, {column: value} of ``COLUMNS`` (F_G, M_G: the resultants
    in G, the moment about the moment point), the ``reference`` (CoefficientReference of the
    last point) and the ``files`` written {label: Path}."""
    rows: tuple
    reference: CoefficientReference
    files: dict


def aero_case(context, kind):
    """The case of an aero-only study ``kind``; RunError if it has no [[surfaces]]."""
    if not context.case.surfaces:
        raise RunError(f"{kind}: needs a case with [[surfaces]] and [aero]")
    return context.case


def print_reference(kind, case, params, ref):
    print(f"{kind}: {case.name}, V_inf {params.V_inf:g} m/s, rho {params.rho:g} kg/m3; S_ref {ref.S_ref:.6g} m2, "
          f"c_ref {ref.c_ref:.6g} m, b_ref {ref.b_ref:.6g} m, moment point {ref.point_a.tolist()} m in a; wind axes")


def steady_point(params, delta, dt, ref):
    """Row of COLUMNS: the steady solution of ``params`` (its alpha, beta) at rest, control deflections
    ``delta`` [rad], wake panels |V| ``dt`` long, on the CoefficientReference ``ref``."""
    inputs = UVLMInputs.at_rest(params, delta=np.asarray(delta, float))
    out = UVLM(params, inputs).solve_steady(inputs, dt)
    M_G = ref.moment(out.F_total_G, out.M_total_G)
    return {"alpha": params.alpha, "beta": params.beta, **ref.coefficients(out.F_total_G, M_G),
            "F_G": out.F_total_G, "M_G": M_G}


def run(context) -> AeroSteadyResult:
    """Solve every point, write aero_steady.csv (and, over several alpha, aero_steady.png), print the
    coefficients."""
    case = aero_case(context, "aero_steady")
    s = case.study.aero_steady
    lengths = s.reference.resolved(case.surfaces, case.structure.R0_a, case.aero.symmetry)
    delta = [c.trim for c in case.flight.controls]
    dt = case.aero.step_size(case.surfaces)
    rows, ref = [], None
    for alpha in s.alpha or (case.aero.alpha,):
        for beta in s.beta or (case.aero.beta,):
            params = replace(case.uvlm_params(), alpha=alpha, beta=beta)
            ref = CoefficientReference.of(params, lengths, s.reference.moment_point)
            rows.append(steady_point(params, delta, dt, ref))
    files = {"aero_steady": write_table(context.out / "aero_steady.csv", COLUMNS, rows)}
    if context.options.plots and len(s.alpha or ()) > 1:
        files["aero_steady_plot"] = plots.aero_coefficients(files["aero_steady"], context.out / "aero_steady.png",
                                                            "alpha", case.name)
    print_reference("aero_steady", case, params, ref)
    print(f"{'alpha [deg]':>12} {'beta [deg]':>11}" + "".join(f"{name:>14}" for name in COEFFICIENTS))
    for row in rows:
        print(f"{np.degrees(row['alpha']):12.4f} {np.degrees(row['beta']):11.4f}"
              + "".join(f"{row[name]:14.6e}" for name in COEFFICIENTS))
    return AeroSteadyResult(tuple(rows), ref, files)
