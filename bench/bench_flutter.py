"""Wall time of one Goland flutter search (cases/goland_flutter.toml: 32 elements, M = 16,
N = 32, 160 wake rows, rho = 1.020 kg/m^3, alpha = 0.01 deg, about the undeformed wing) by both
methods of flutter_search, ARPACK at every speed and the modes tracked on the wake-eliminated
eigenproblem (sharpfmu.master.analyses.linear.tracking), and where the time goes: the models (the first builds the
LinearUVLM; LinearUVLM.at_flight moves it to the other speeds), ARPACK (largest Re lambda; for
"track" the seed at the first speed and the check at V_f) and the Newton tracking; the CPU time
of all threads beside the wall time (the machine is shared). The numba compile / cache load and
the first calls are timed apart (warm-up) and left out. For comparison (issue 5): SHARPy 2.4 on
this machine, the same lattice with a Krylov reduced model, 20.6 s to 165.8 m/s.

    python bench/bench_flutter.py                 # speeds 150, 190 m/s, then Brent to 0.1 %, 3 runs each
    python bench/bench_flutter.py --methods track --repeat 5
"""
import argparse
import os
import time

import numpy as np

import sharpfmu.master.analyses.linear.flutter as flutter
import sharpfmu.master.analyses.linear.tracking as tracking
from sharpfmu.master.case import load_case
from sharpfmu.master.analyses.linear.build import undeformed_model_at
from sharpfmu.master.analyses.linear.flutter import flutter_search
from sharpfmu.master.analyses.linear.modes import modes
from sharpfmu.master.settings import FLUTTER_METHODS

CASE = "cases/goland_flutter.toml"
COARSE = "cases/goland.toml"
SHARPY = 20.6  # s, issue 5


def timed_model(case, times):
    """V -> AeroelasticSystem (sharpfmu.master.analyses.linear.build.undeformed_model_at: one LinearUVLM, moved from
    speed to speed), adding the wall time of each model to ``times``."""
    s = case.study.flutter
    model = undeformed_model_at(case, s.rho, s.alpha)
    first = []

    def at(V):
        key = "other models" if first else "first model (LinearUVLM)"
        t0 = time.perf_counter()
        system = model(V)
        times[key] = times.get(key, 0.0) + time.perf_counter() - t0
        first.append(V)
        return system
    return at


def timing(module, name, times, key, clock=time.perf_counter):
    """Wrap ``module.name`` so that its time (``clock``: wall by default) adds to ``times[key]``."""
    f = getattr(module, name)

    def wrapped(*args, **kwargs):
        t0 = clock()
        try:
            return f(*args, **kwargs)
        finally:
            times[key] = times.get(key, 0.0) + clock() - t0
    setattr(module, name, wrapped)


def run(case, speeds, method):
    """(FlutterResult, wall [s], CPU [s, all threads], {part: s}) of one search."""
    times = {}
    originals = flutter.modes, tracking.modes
    for module in (flutter, tracking):
        timing(module, "modes", times, "ARPACK (largest Re lambda)")
    try:
        s = case.study.flutter
        t0, c0 = time.perf_counter(), time.process_time()
        r = flutter_search(timed_model(case, times), speeds, s.modes, s.omega_min, s.omega_max, 1e-3, method=method)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    finally:
        flutter.modes, tracking.modes = originals
    times["tracking (Newton on T(lambda))" if method == "track" else "rest"] = wall - sum(times.values())
    return r, wall, cpu, times


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--speeds", type=float, nargs="+", default=[150.0, 190.0], help="sweep speeds [m/s]")
    p.add_argument("--methods", nargs="+", choices=FLUTTER_METHODS, default=list(FLUTTER_METHODS))
    p.add_argument("--repeat", type=int, default=3, help="searches per method")
    args = p.parse_args()
    case = load_case(CASE)
    s = case.study.flutter
    coarse = load_case(COARSE)
    first = []
    for _ in range(2):  # the first includes the numba compile (or cache load) of every kernel
        t0 = time.perf_counter()
        undeformed_model_at(coarse, s.rho, s.alpha)(150.0)
        first.append(time.perf_counter() - t0)
    t0 = time.perf_counter()
    system = undeformed_model_at(case, s.rho, s.alpha)(150.0)
    modes(system)
    print(f"not timed below: numba compile / cache load and first calls {first[0] - first[1]:.2f} s (a model of "
          f"{COARSE} {first[0]:.2f} s, again {first[1]:.2f} s); warm-up on {CASE} {time.perf_counter() - t0:.2f} s")
    print(f"states: {system.n_states} ({system.n_S} beam, {system.aero.n_b} bound, {system.aero.n_w} wake, "
          f"{system.n_A - system.aero.n_b - system.aero.n_w} dGamma/dt + BDF2 history); reduced problem "
          f"T(lambda): {tracking.ReducedProblem(system).n}")
    best = {}
    for method in args.methods:
        walls = []
        for _ in range(args.repeat):
            load = os.getloadavg()[0]
            r, wall, cpu, times = run(case, args.speeds, method)
            walls.append(wall)
            n = len(r.speeds) + len(r.refinement)
            print(f"{method}: V_f = {r.V_f:.6f} m/s, omega_f = {r.omega_f:.6f} rad/s in {wall:.2f} s wall, "
                  f"{cpu:.2f} s CPU (load {load:.1f}; {n} speeds: {', '.join(f'{v:.2f}' for v in r.speeds + r.refinement)}; ARPACK at "
                  f"{', '.join(f'{v:.2f}' for v in r.arpack)})")
            print("    " + ", ".join(f"{k} {v:.2f} s ({100 * v / wall:.0f} %)" for k, v in times.items()))
        best[method] = r.V_f
        print(f"{method}: median {np.median(walls):.2f} s, min {min(walls):.2f} s; SHARPy 2.4 (same lattice) "
              f"{SHARPY} s to 165.8 m/s: ratio {SHARPY / np.median(walls):.2f}")
    if len(best) == 2:
        print(f"V_f track - arpack: {best['track'] - best['arpack']:+.2e} m/s "
              f"({(best['track'] - best['arpack']) / best['arpack']:+.1e} relative)")
    V_f = next(iter(best.values()))
    system = undeformed_model_at(case, s.rho, s.alpha)(V_f)
    m = modes(system, s.modes, vectors=True, tol=1e-10)
    problem = tracking.ReducedProblem(system)
    errors = []
    for i in m.band(s.omega_min, s.omega_max):  # Newton on T from ARPACK's mode perturbed by 1e-4
        lam = np.exp(m.s[i] * system.dt)
        found = problem.newton(lam * (1 + 1e-4), problem.reduce(m.vectors[:, i]))
        errors.append(np.inf if found is None else abs(found[0] - lam) / abs(lam))
    print(f"band eigenvalues at V_f = {V_f:.4f} m/s, T(lambda) v = 0 (Newton) against ARPACK (tol 1e-10): "
          f"|d lambda| / |lambda| = {', '.join(f'{e:.1e}' for e in errors)}")


if __name__ == "__main__":
    main()
