"""Figure 10: flutter speed and frequency of the free-flying HALE vs sigma, about the
undeformed aircraft, the linear trim and the nonlinear trim: the flutter study of
cases/hale_flutter.toml (sharpfmu.master.studies.flutter), and the timing of one stability point
(trim + linearise + eigenvalues).

    python bench/hale_flutter.py --timing                 # one point: sizes and where the time goes
    python bench/hale_flutter.py --workers 2              # the study: tables, ParaView, figure
    python bench/hale_flutter.py --plot results/hale_flutter/flutter.csv   # only the figure

The study writes to --out (flutter.csv, flutter_modes.csv, flight_modes.csv, flutter.png,
paraview/); its figure is copied to --figure.
"""
import argparse
import cProfile
import pstats
import shutil
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sharpfmu.master.case import load_case  # noqa: E402
from sharpfmu.master.analyses.linear.aircraft import VARIANTS, aircraft_model, flight_modes, reference  # noqa: E402
from sharpfmu.master.analyses.linear.modes import modes  # noqa: E402
from sharpfmu.master.run import run_case  # noqa: E402
from sharpfmu.master.output.plots import flutter_sigma  # noqa: E402

CASE = ROOT / "cases" / "hale_flutter.toml"


def timing(sigma, variant, V, k):
    """Wall time of one stability point and its parts (cProfile cumulative), state sizes, modes."""
    case = load_case(CASE)
    reference(case, variant, V, sigma)  # warm-up: numba compilation
    prof = cProfile.Profile()
    t0 = time.perf_counter()
    prof.enable()
    ref = reference(case, variant, V, sigma)
    t1 = time.perf_counter()
    system = aircraft_model(case, ref)
    t2 = time.perf_counter()
    m = modes(system, k)
    t3 = time.perf_counter()
    prof.disable()
    print(f"HALE sigma = {sigma}, {variant}, V = {V} m/s, dt = {ref.dt:.4g} s")
    print(f"states: {system.n_states} = beam {system.n_S} (of which {system.beam.n_minimal} without the Newmark "
          f"accelerations) + aero {system.n_A} (Gamma_b {system.aero.n_b}, Gamma_w {system.aero.n_w})")
    print(f"wall: reference (trim) {t1 - t0:.2f} s, linearise {t2 - t1:.2f} s, eigenvalues (k = {k}) {t3 - t2:.2f} s,"
          f" total {t3 - t0:.2f} s")
    stats = pstats.Stats(prof)
    parts = {"trim": "trim", "LinearUVLM": "__init__", "LinearBeam": "__init__", "AeroelasticSystem": "__init__",
             "eigs": "eigs", "_step": "_step"}
    for (file, _, func), (_, calls, _, cum, _) in stats.stats.items():
        for owner, name in parts.items():
            tag = {"LinearUVLM": "uvlm/linear.py", "LinearBeam": "beam/linear.py",
                   "AeroelasticSystem": "linear/system.py", "trim": "master/analyses/trim.py",
                   "eigs": "arpack.py", "_step": "linear/system.py"}[owner]
            if func == name and file.endswith(tag):
                print(f"  {owner + '.' + name:28s} {cum:7.2f} s  ({calls} calls)")
    if ref.trim is not None:
        t = ref.trim
        print(f"trim: alpha {np.degrees(t.alpha):.3f} deg, delta {np.degrees(t.delta):.3f} deg, T {t.T:.3f} N, "
              f"z_tip/B {t.z_tip / t.B:.4f}, {t.iterations} Newton iterations")
    m, rigid = flight_modes(system, 30)
    print("least-damped modes: Re s [1/s], Im s [rad/s], rigid-body share of the kinetic energy")
    for s, f in zip(m.s, rigid):
        print(f"  {s.real:+9.4f} {s.imag:9.4f}   {f:.3f}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--timing", action="store_true", help="time one stability point")
    ap.add_argument("--sigma", type=float, default=0.1, help="stiffness scale of the timed point")
    ap.add_argument("--variant", default="nonlinear", choices=VARIANTS, help="reference of the timed point")
    ap.add_argument("--V", type=float, default=25.0, help="speed of the timed point [m/s]")
    ap.add_argument("--workers", type=int, default=2, help="local processes of the study's points")
    ap.add_argument("--out", default=str(ROOT / "results" / "hale_flutter"), help="results folder of the study")
    ap.add_argument("--figure", default=str(ROOT / "docs" / "figures" / "hale_flutter.png"))
    ap.add_argument("--plot", help="only plot this flutter.csv to --figure")
    args = ap.parse_args(argv)
    if args.timing:
        timing(args.sigma, args.variant, args.V, 12)
    elif args.plot:
        flutter_sigma(args.plot, args.figure, "HALE (cases/hale_flutter.toml): flutter vs sigma")
    else:
        result = run_case(CASE, args.out, workers=args.workers, quiet=False, kinds=("flutter",))
        for label, path in result.files.items():
            print(f"{label}: {path}")
        shutil.copyfile(result.files["flutter_plot"], args.figure)
        print(f"figure: {args.figure}")


if __name__ == "__main__":
    main()
