"""Wall time per coupled step of the HALE aircraft (cases/hale_doublet.toml: free flight,
trimmed at 25 m/s, elevator doublet of 5 deg, T = 1 s, dt = 0.02 s, Gauss-Seidel with the
structural predictor), prescribed and free wake: split into beam, uvlm, flightdyn doSteps
and master overhead (links, predictor, FMI get/set); simulated seconds per wall second.
Trim, FMU instantiation and initialization (numba cache loads) are timed apart.

``--uvlm-parts``: the UVLM alone on the trimmed HALE lattice (prescribed wake, started from the
trim's steady state), the beam nodes moved every step (wing bending of 5 cm at the tips, 1 Hz), as
in the coupled run where the lattice moves with the beam: ms per step in total (wall and CPU time)
and per part (cProfile on CPU time, cumulative: lattice geometry, influence matrix + LU,
collocation and segment velocities, loads and mapping, and the Biot-Savart kernels among them). Run it with PYTHONPATH on another
checkout (e.g. main) for the baseline in the same session.

    python bench/bench_hale.py                     # the 10 s doublet, prescribed and free wake
    python bench/bench_hale.py --steps 100 --sigma 0.5
    python bench/bench_hale.py --uvlm-parts --steps 200
"""
import argparse
import cProfile
import pstats
import tempfile
import time
from dataclasses import replace

import numba
import numpy as np

from sharpfmu.master.build import build_case
from sharpfmu.master.case import load_case
from sharpfmu.master.cosim.start import start_values
from sharpfmu.master.cosim.system import CoupledSystem
from sharpfmu.master.analyses.aeroelastic import case_uvlm, uvlm_inputs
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


UVLM_PARTS = {"lattice geometry (Eqs. 33-34, checks)": "_geometry", "influence matrix + LU": "_lu_factors",
              "collocation velocities (wake)": "collocation_velocities",
              "segment velocities (bound + wake)": "segment_velocities", "outputs (loads, mapping)": "_outputs",
              "Biot-Savart kernels": ("_velocity_from_segments", "_normal_influence")}


def uvlm_parts(case, trimmed, steps):
    """(wall ms/step, CPU ms/step, {part: CPU ms/step}) of UVLM.step alone on the trimmed lattice, the beam
    bending every step. CPU time (all threads) moves less than wall time with the load of a shared machine."""
    model, _ = case_uvlm(case)
    base = uvlm_inputs(model.params, trimmed.state, [trimmed.delta])
    model.start_steady(base, trimmed.Gamma_b, trimmed.X_w_G)
    R0, y = base.R_a.copy(), (base.R_a[:, 1] / np.abs(base.R_a[:, 1]).max()) ** 2

    def inputs(k):
        phase = 2 * np.pi * k * DT
        R, R_dot = R0.copy(), np.zeros_like(R0)
        R[:, 2] += 0.05 * np.sin(phase) * y
        R_dot[:, 2] = 0.05 * 2 * np.pi * np.cos(phase) * y
        return replace(base, R_a=R, R_a_dot=R_dot)

    for k in range(5):  # warm-up
        model.step(k * DT, DT, inputs(k + 1))
    wall, cpu = time.perf_counter(), time.process_time()
    for k in range(5, 5 + steps):
        model.step(k * DT, DT, inputs(k + 1))
    wall, cpu = (1e3 * (time.perf_counter() - wall) / steps, 1e3 * (time.process_time() - cpu) / steps)
    profile = cProfile.Profile(time.process_time)
    profile.enable()
    for k in range(5 + steps, 5 + 2 * steps):
        model.step(k * DT, DT, inputs(k + 1))
    profile.disable()
    stats = pstats.Stats(profile).stats
    step = sum(v[3] for key, v in stats.items() if key[2] == "step")
    parts = {}
    for name, functions in UVLM_PARTS.items():
        functions = (functions,) if isinstance(functions, str) else functions
        parts[name] = cpu * sum(v[3] for key, v in stats.items() if key[2] in functions) / step
    parts["outputs (loads, mapping)"] -= parts["segment velocities (bound + wake)"]
    return wall, cpu, parts


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=500, help="coupled steps of 0.02 s (500: the 10 s doublet)")
    p.add_argument("--sigma", type=float, default=0.2, help="stiffness parameter of the wing")
    p.add_argument("--uvlm-threads", type=int, default=0, help="uvlm FMU parameter threads (0: all cores)")
    p.add_argument("--uvlm-parts", action="store_true", help="only the UVLM step on the trimmed lattice, per part")
    p.add_argument("--numba-threads", type=int, default=0,
                   help="numba threads of --uvlm-parts (0: all; 1: no OpenMP workers spinning in the CPU time)")
    args = p.parse_args()
    case = load_case(CASE)
    t0 = time.perf_counter()
    trimmed = trim(TrimProblem(case, args.sigma, case.study.trim, case.study.static_aeroelastic))
    print(f"nonlinear trim at sigma = {args.sigma:g}: {time.perf_counter() - t0:.2f} s, "
          f"z_tip / B = {trimmed.z_tip / trimmed.B:.4f}")
    if args.uvlm_parts:
        if args.numba_threads:
            numba.set_num_threads(args.numba_threads)
        wall, cpu, parts = uvlm_parts(case, trimmed, args.steps)
        print(f"uvlm step alone, prescribed wake, {args.steps} steps, {numba.get_num_threads()} numba threads: "
              f"{wall:.2f} ms/step wall, {cpu:.2f} ms/step CPU; "
              f"CPU per part (cProfile shares scaled to the CPU time):")
        for name, ms in parts.items():
            print(f"  {name:38s} {ms:7.2f} ms  {100 * ms / cpu:5.1f} %")
        return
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
