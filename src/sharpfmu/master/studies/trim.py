"""Trim study: steady level flight of a free-flying case, linear and/or nonlinear, over a sigma sweep.

Each (sigma, variant) is one independent point of a sharpfmu.master.sweep grid, run by the run's
executor (local processes, a dask cluster or in this process); every trim starts from the
case's alpha, control trim and engine thrust.
"""
import os
import sys
import time
from functools import partial

import matplotlib.pyplot as plt
import numpy as np
from tqdm import tqdm

from sharpfmu.master.plots import _save
from sharpfmu.master.results import read_table
from sharpfmu.master.studies.common import RunError
from sharpfmu.master.sweep import Grid, make_executor, run_sweep
from sharpfmu.master.trim import TrimProblem, trim

COLUMNS = [("sigma", "1", 1), ("linear", "1", 1), ("alpha", "rad", 1), ("delta", "rad", 1), ("T", "N", 1),
           ("z_tip", "m", 1), ("z_tip_B", "1", 1), ("CL", "1", 1), ("lift_W", "1", 1), ("iterations", "1", 1),
           ("wall_time", "s", 1)]


def trim_point(case, settings, aero_settings, point):
    """The trim row (COLUMNS after sigma, linear) of ``point`` {sigma, linear (1.0 or 0.0)}."""
    t0 = time.perf_counter()
    res = trim(TrimProblem(case, point["sigma"], settings, aero_settings), bool(point["linear"]))
    return {"alpha": res.alpha, "delta": res.delta, "T": res.T, "z_tip": res.z_tip, "z_tip_B": res.z_tip / res.B,
            "CL": res.CL, "lift_W": res.lift / res.weight, "iterations": res.iterations,
            "wall_time": time.perf_counter() - t0}


def describe(row):
    """One log line for a sweep row."""
    head = f"trim: sigma = {row['sigma']:g} {'linear' if row['linear'] else 'nonlinear'}"
    if row["status"] != "ok":
        return f"{head}: {row['error']}"
    return (f"{head}: alpha = {np.degrees(row['alpha']):.3f} deg, delta = {np.degrees(row['delta']):.3f} deg, "
            f"T = {row['T']:.3f} N, z_tip/B = {row['z_tip_B']:.4f}, CL = {row['CL']:.4f}, "
            f"L/W = {row['lift_W']:.4f}, {row['iterations']:.0f} Newton iterations")


def sweep(case, sigmas, settings, aero_settings, executor="serial", out=None, progress=False, log=print):
    """Trim rows (COLUMNS, point, status, error) for each sigma and variant ("linear" first), in
    completion order; a failed trim is logged and recorded. ``executor``, ``out``, ``progress``:
    as sharpfmu.master.sweep.run_sweep."""
    grid = Grid(sigma=sigmas, linear=[float(v == "linear") for v in sorted(settings.variants)])
    return run_sweep(partial(trim_point, case, settings, aero_settings), grid, executor, out=out,
                     progress=progress, units={name: unit for name, unit, _ in COLUMNS},
                     on_row=lambda row: log(describe(row)))


def plot(csv_path, path, title=""):
    """alpha, delta [deg], T [N] and z_tip/B against sigma, one line per variant (Figure 9)."""
    data, _ = read_table(csv_path)
    ok = data["status"] == "ok"
    data = {name: values[ok][np.argsort(data["sigma"][ok], kind="stable")] for name, values in data.items()}
    fig, axs = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    panels = (("alpha", "AoA [deg]", np.degrees), ("delta", "elevator delta [deg]", np.degrees),
              ("T", "thrust per propeller T [N]", np.asarray), ("z_tip_B", "tip deflection z_tip / B", np.asarray))
    for ax, (name, label, scale) in zip(axs.ravel(), panels):
        for flag, style in ((1.0, dict(ls="--", marker="s", label="linear")),
                            (0.0, dict(ls="-", marker="o", label="nonlinear"))):
            rows = data["linear"] == flag
            if rows.any():
                ax.plot(data["sigma"][rows], scale(data[name][rows]), **style)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize="small")
    for ax in axs[1]:
        ax.set_xlabel("stiffness parameter sigma")
    fig.suptitle(title)
    fig.tight_layout()
    return _save(fig, path)


def run(r):
    """Trim the case for study.trim.sigma (default: the run's sigma) with the run's workers or
    scheduler; write trim.csv (row by row) and trim.png."""
    case, s = r.case, r.case.study.trim
    sigmas = s.sigma or (case.structure.stiffness_scale if r.sigma is None else r.sigma,)
    n_points = len(sigmas) * len(s.variants)
    path = r.out / "trim.csv"
    try:
        executor = make_executor(workers=min(r.workers or os.cpu_count() or 1, n_points), scheduler=r.scheduler)
        rows = sweep(case, sigmas, s, case.study.static_aeroelastic, executor, out=path,
                     progress=not r.quiet and sys.stderr.isatty(), log=tqdm.write)
    except (ImportError, OSError) as e:
        raise RunError(f"trim: {e}") from None
    r.files["trim"] = path
    failed = [row for row in rows if row["status"] != "ok"]
    if len(failed) == len(rows):
        raise RunError(f"trim: no trim found for any point (first: {failed[0]['error']}); see {path}")
    if r.plots:
        r.files["trim_plot"] = plot(path, r.out / "trim.png", title=f"{case.name}: trim vs sigma")
