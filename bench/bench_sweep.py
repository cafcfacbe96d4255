"""Wall time of the HALE trim sweep (cases/hale.toml, linear and nonlinear trims over sigma)
run point by point in this process and on a pool of local worker processes; the speed-up.

    python bench/bench_sweep.py [--sigma 1e-5 0.1 0.2 0.3] [--workers 2]

One trim runs first so numba's kernels are compiled (or loaded from the cache) before the
serial timing; the pool's time includes starting its workers (spawn, imports, kernel cache).
"""
import argparse
import os
import time
from functools import partial

from sharpfmu.master.case import load_case
from sharpfmu.master.studies.trim import trim_point
from sharpfmu.master.sweep import Grid, Processes, Serial, run_sweep


def timed(func, grid, executor):
    t0 = time.perf_counter()
    rows = run_sweep(func, grid, executor, progress=False)
    wall = time.perf_counter() - t0
    failed = [r["error"] for r in rows if r["status"] != "ok"]
    assert not failed, failed
    return wall, sum(r["wall_time"] for r in rows)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sigma", type=float, nargs="+", default=[1e-5, 0.1, 0.2, 0.3])
    p.add_argument("--workers", type=int, default=2)
    args = p.parse_args()
    case = load_case(os.path.join(os.path.dirname(__file__), "..", "cases", "hale.toml"))
    func = partial(trim_point, case, case.study.trim, case.study.static_aeroelastic)
    grid = Grid(sigma=args.sigma, linear=[1.0, 0.0])
    t0 = time.perf_counter()
    func({"sigma": args.sigma[0], "linear": 1.0})
    print(f"warm-up trim (numba compile or cache load): {time.perf_counter() - t0:.2f} s")
    serial, serial_points = timed(func, grid, Serial())
    pool, pool_points = timed(func, grid, Processes(args.workers))
    print(f"{len(grid)} trims ({len(args.sigma)} sigma x linear, nonlinear) on {os.cpu_count()} CPUs")
    print(f"serial:             {serial:7.2f} s wall (sum of point times {serial_points:.2f} s)")
    print(f"{args.workers} worker processes: {pool:7.2f} s wall (sum of point times {pool_points:.2f} s)")
    print(f"speed-up: {serial / pool:.2f}")


if __name__ == "__main__":
    main()
