"""Half-model benchmark: the full HALE wing (cases/hale_wing.toml: 2 x 16 elements, 8 x 32 panels,
60 wake rows) against its half (``[aero] symmetry = true``: the right wing, 8 x 16 panels and their
images), same run, alternating full and half in one process so the ratios hold on a busy machine.
Prints figures and ratios, asserts nothing.

* steady UVLM solve (``UVLM.solve_steady``, finite prescribed wake of 60 rows: (A_b + A_w E) solve);
* one prescribed-wake step (``UVLM.step`` from the steady state; A_b factorised once, reused);
* one static aeroelastic solve (nonlinear beam, gravity, Aitken fixed point to 1e-6);
and, for the record, the agreement of the half with the full (CL relative difference). ``--trim``
adds the nonlinear trim at sigma = 0.5 of cases/hale.toml against cases/hale_half.toml (each once).

Run: python bench/bench_symmetry.py [--repeat 3] [--trim]; NUMBA_NUM_THREADS=1 for serial kernels (on a busy
shared machine numba's parallel launches stall and flatten the ratios).
"""
import argparse
import copy
import os
import sys
import time
from pathlib import Path

import numba
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "src"))
from sharpfmu.beam.assembly import BeamSystem  # noqa: E402
from sharpfmu.beam.state import BeamState  # noqa: E402
from sharpfmu.master.analyses.aeroelastic import (AeroelasticSettings, case_uvlm, solve_static_aeroelastic,  # noqa: E402
                                                  uvlm_inputs)
from sharpfmu.master.analyses.trim import TrimProblem, trim  # noqa: E402
from sharpfmu.master.case import Case, load_case  # noqa: E402
from sharpfmu.master.case.case import read_document  # noqa: E402

CASES = Path(__file__).resolve().parents[1] / "cases"


def cases():
    """(full, half) Cases of hale_wing.toml."""
    data = read_document(CASES / "hale_wing.toml")
    half = copy.deepcopy(data)
    del half["beams"]["left_wing"]
    half["surfaces"][0]["nodes"] = ["root", "right_wing.end"]
    half["aero"]["symmetry"] = True
    return Case.from_dict(data), Case.from_dict(half)


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def steady(case):
    uvlm, dt = case_uvlm(case)
    inputs = uvlm_inputs(uvlm.params, BeamState.reference(case.beam_model()), [])
    return timed(lambda: uvlm.solve_steady(inputs, dt)), (uvlm, inputs, dt)


def step(model):
    uvlm, inputs, dt = model
    return timed(lambda: uvlm.step(uvlm.state.t, dt, inputs))


def aeroelastic(case):
    model = case.beam_model()
    uvlm, dt = case_uvlm(case)
    return timed(lambda: solve_static_aeroelastic(BeamSystem(model), uvlm, case.beam_loads(),
                                                  BeamState.reference(model), [], dt,
                                                  AeroelasticSettings(load_steps=3)))


def trims():
    """Print the nonlinear trims of hale.toml and hale_half.toml at sigma = 0.5: times, ratio, agreement."""
    out = []
    for name in ("hale", "hale_half"):
        case = load_case(CASES / f"{name}.toml")
        problem = TrimProblem(case, 0.5, case.study.trim, case.study.static_aeroelastic)
        out.append(timed(lambda: trim(problem, linear=False)))
    (t_full, full), (t_half, half) = out
    print(f"{'trim (sigma 0.5)':22s} full {t_full:9.2f} s   half {t_half:9.2f} s   speed-up {t_full / t_half:5.2f}x "
          f"({full.evaluations} and {half.evaluations} static aeroelastic solves)")
    for name in ("alpha", "delta", "T", "CL"):
        f, h = getattr(full, name), getattr(half, name)
        print(f"  {name:5s} full {f:+.12f}  half {h:+.12f}  relative difference {abs(h - f) / abs(f):.1e}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--trim", action="store_true", help="also the HALE trims (about half a minute)")
    args = parser.parse_args()
    pair = cases()
    for case in pair:  # compile and warm up
        (_, out), model = steady(case)
        step(model)
    figures = {k: ([], []) for k in ("steady solve", "prescribed-wake step", "static aeroelastic")}
    CL = [None, None]
    for _ in range(args.repeat):
        for side, case in enumerate(pair):
            (t, out), model = steady(case)
            figures["steady solve"][side].append(t)
            figures["prescribed-wake step"][side].append(min(step(model)[0] for _ in range(5)))
            t, sol = aeroelastic(case)
            figures["static aeroelastic"][side].append(t)
            CL[side] = sol.aero.CL[0]
    n_full, n_half = (sum(s.M * s.N for s in c.uvlm_params().surfaces) for c in pair)
    print(f"hale_wing: {n_full} bound panels (full) vs {n_half} (half), 60 wake rows; median of {args.repeat}, "
          f"{numba.get_num_threads()} numba threads")
    for name, (full, half) in figures.items():
        f, h = np.median(full), np.median(half)
        print(f"{name:22s} full {1e3 * f:9.2f} ms  half {1e3 * h:9.2f} ms  speed-up {f / h:5.2f}x")
    print(f"static aeroelastic CL: full {CL[0]:.12f}, half {CL[1]:.12f}, relative difference "
          f"{abs(CL[1] - CL[0]) / abs(CL[0]):.1e}")
    if args.trim:
        trims()


if __name__ == "__main__":
    main()
