"""Wall time per coupled step of the HALE aircraft (cases/hale_doublet.toml: free flight,
trimmed at 25 m/s, elevator doublet of 5 deg, T = 1 s, dt = 0.02 s, Gauss-Seidel with the
structural predictor), prescribed and free wake: split into beam, uvlm, flightdyn doSteps
and master overhead (links, predictor, FMI get/set); simulated seconds per wall second.
Trim, FMU instantiation and initialization (numba cache loads) are timed apart.

    python bench/bench_hale.py                     # the 10 s doublet, prescribed and free wake
    python bench/bench_hale.py --steps 100 --sigma 0.5
"""
import argparse
import tempfile
import time

import numpy as np

from sharpfmu.master.build import build_case
from sharpfmu.master.case import load_case
from sharpfmu.master.cosim.start import start_values
from sharpfmu.master.cosim.system import CoupledSystem
from sharpfmu.master.analyses.trim import TrimProblem, trim

CASE = "cases/hale_doublet.toml"
DT = 0.02


def bench(fmus, values, steps, free_wake):
    """(setup s, stepping s, {unit: doStep s}, final v_G) of one coupled run."""
    values = {u: dict(v) for u, v in values.items()}
    values["uvlm"]["free_wake"] = free_wake
    t0 = time.perf_counter()
    with CoupledSystem(fmus, "gauss-seidel", start=values) as system:
        t1 = time.perf_counter()
        for k in range(steps):
            system.step(k * DT, DT)
        wall = time.perf_counter() - t1
        units = {u: unit.step_time for u, unit in system.units.items()}
        v_G = system.outputs()["flightdyn"]["v_G"]
    assert np.all(np.isfinite(v_G)), v_G
    return t1 - t0, wall, units, v_G


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=500, help="coupled steps of 0.02 s (500: the 10 s doublet)")
    p.add_argument("--sigma", type=float, default=0.2, help="stiffness parameter of the wing")
    p.add_argument("--uvlm-threads", type=int, default=0, help="uvlm FMU parameter threads (0: all cores)")
    args = p.parse_args()
    case = load_case(CASE)
    t0 = time.perf_counter()
    trimmed = trim(TrimProblem(case, args.sigma, case.study.trim, case.study.static_aeroelastic))
    print(f"nonlinear trim at sigma = {args.sigma:g}: {time.perf_counter() - t0:.2f} s, "
          f"z_tip / B = {trimmed.z_tip / trimmed.B:.4f}")
    with tempfile.TemporaryDirectory() as tmp:
        built = build_case(CASE, tmp)
        fmus = {u: built[u] for u in ("uvlm", "beam", "flightdyn")}
        values = start_values(case, fmus, trimmed, {"beam": {"sigma": args.sigma},
                                                    "uvlm": {"threads": args.uvlm_threads}})
        for free_wake in (False, True):
            setup, wall, units, v_G = bench(fmus, values, args.steps, free_wake)
            overhead = wall - sum(units.values())
            split = ", ".join(f"{u} {1e3 * s / args.steps:.2f}" for u, s in units.items())
            print(f"{'free' if free_wake else 'prescribed'} wake, {args.steps} steps ({args.steps * DT:g} s): "
                  f"{wall:.2f} s wall, {1e3 * wall / args.steps:.2f} ms/step ({split}, master/FMI exchange "
                  f"{1e3 * overhead / args.steps:.2f} = {100 * overhead / wall:.1f} %); "
                  f"{args.steps * DT / wall:.2f} simulated s per wall s; instantiate + initialize {setup:.2f} s; "
                  f"final v_G = {np.array2string(v_G, precision=3)} m/s")


if __name__ == "__main__":
    main()
