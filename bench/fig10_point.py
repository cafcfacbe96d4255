"""CPU time of one (sigma, variant) point of the Figure 10 study (cases/hale_flutter.toml, the
study's aircraft_point without ParaView files) and where it goes, per speed: the trim
(reference), the linearisation (aircraft_model: LinearUVLM, LinearBeam, AeroelasticSystem) and
the eigenvalues (modes / ARPACK); cProfile's cumulative table of the whole point.

    python bench/fig10_point.py --sigma 0.3 --variant nonlinear [--profile out.prof]
    PYTHONPATH=../other/src SHARPFMU_ROOT=../other python bench/fig10_point.py   # another tree, its case

The numba compilation / cache load is left out (a warm-up trim at the first speed first). CPU
is process time (the machine is shared); compare trees in alternating runs.
"""
import argparse
import cProfile
import os
import pstats
import tempfile
import time
from pathlib import Path

import numpy as np

import sharpfmu.master.analyses.linear.aircraft as aircraft
import sharpfmu.master.analyses.linear.flutter as flutter
import sharpfmu.master.studies.flutter as study
from bench_flutter import timing
from sharpfmu.master.case import load_case

CASE = Path(os.environ.get("SHARPFMU_ROOT", Path(__file__).resolve().parents[1])) / "cases" / "hale_flutter.toml"


class Row:
    """The last row of ``log`` (a list of dicts) as bench_flutter.timing's ``times``."""

    def __init__(self, log):
        self.log = log

    def get(self, key, default):
        return self.log[-1].get(key, default)

    def __setitem__(self, key, value):
        self.log[-1][key] = value


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sigma", type=float, default=0.3)
    ap.add_argument("--variant", default="nonlinear")
    ap.add_argument("--profile", help="write the cProfile stats here")
    ap.add_argument("--top", type=int, default=40)
    args = ap.parse_args(argv)
    case = load_case(CASE)
    s = case.study.flutter
    aircraft.reference(case, args.variant, s.speeds[0], args.sigma)
    log = [{}]
    reference = aircraft.Aircraft.reference

    def ref(self, V):
        log.append({"V": float(V)})
        return reference(self, V)
    aircraft.Aircraft.reference = ref
    for module, name, key in ((aircraft, "reference", "trim"), (aircraft, "aircraft_model", "linearise"),
                              (flutter, "modes", "eigen")):
        timing(module, name, Row(log), key, time.process_time)
    prof = cProfile.Profile()
    c0, t0 = time.process_time(), time.perf_counter()
    prof.enable()
    with tempfile.TemporaryDirectory() as tmp:
        out = study.aircraft_point(case, s, Path(tmp), {"sigma": args.sigma, "variant": args.variant})
    prof.disable()
    cpu, wall = time.process_time() - c0, time.perf_counter() - t0
    print(f"sigma = {args.sigma:g} {args.variant}: V_f = {out['V_f']:.7f} m/s, omega_f = {out['omega_f']:.7f} rad/s,"
          f" {out['evaluations']} speeds; CPU {cpu:.1f} s, wall {wall:.1f} s")
    print(f"{'V [m/s]':>12s} {'trim':>7s} {'linearise':>9s} {'eigen':>7s}  [CPU s]")
    for row in log[1:]:
        print(f"{row['V']:12.6f} {row.get('trim', 0):7.2f} {row.get('linearise', 0):9.2f} {row.get('eigen', 0):7.2f}")
    total = {k: sum(r.get(k, 0.0) for r in log[1:]) for k in ("trim", "linearise", "eigen")}
    print("total        " + " ".join(f"{total[k]:7.2f}" for k in ("trim", "linearise", "eigen")))
    if args.profile:
        prof.dump_stats(args.profile)
    pstats.Stats(prof).sort_stats("cumulative").print_stats(args.top)


if __name__ == "__main__":
    main()
