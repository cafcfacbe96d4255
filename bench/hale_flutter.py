"""Figure 10: flutter speed and frequency of the free-flying HALE vs sigma, about the
undeformed aircraft, the linear trim and the nonlinear trim (master.linear.aircraft), and the
timing of one stability point (trim + linearise + eigenvalues).

    python bench/hale_flutter.py --timing                 # one point: sizes and where the time goes
    python bench/hale_flutter.py --sigma 0.1 0.3 0.5      # the sweep (2 workers), CSV + figure

Each (sigma, variant) is a master.sweep point: flutter_search over speeds re-trimming at
each one; growth over the modes above OMEGA_MIN (the rigid-body modes, the spiral and the
phugoid, unstable at every speed, stay below it). A failed trim ends the point, recorded as
the speed it failed at.
"""
import argparse
import cProfile
import pstats
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from master.case import load_case  # noqa: E402
from master.linear.aircraft import VARIANTS, Aircraft, aircraft_model, flight_modes, reference  # noqa: E402
from master.linear.flutter import flutter_search, modes  # noqa: E402
from master.sweep import Grid, make_executor, run_sweep  # noqa: E402
from master.trim import TrimError  # noqa: E402

CASE = ROOT / "cases" / "hale.toml"
OMEGA_MIN = 1.0                                           # rad/s: above the phugoid, spiral, heading
SPEEDS = tuple(float(v) for v in np.round(25.0 * 1.2 ** np.arange(13), 1))   # 25 ... 223 m/s
XTOL = 0.01                                               # relative tolerance of V_f
ALPHA = 0.02      # Newmark damping: the stiff modes leave |lambda| = 1, so ARPACK can rank by |lambda|
WHICH = "LM"      # (growth rate); LR missed unstable modes of higher frequency (Re lambda ~ cos(omega dt))


def flutter_point(point):
    """Flutter of one (sigma, variant): V_f [m/s], omega_f [rad/s] (nan if none; flutter_search's,
    at the refined speed), frequency and Re s of the unstable mode at the grid speed above, the tip
    deflection of the reference at V_f, the speed a trim failed at (nan if none)."""
    case = load_case(CASE)
    model_at = Aircraft(case, point["variant"], point["sigma"], ALPHA)
    t0 = time.perf_counter()
    out = {"V_f": np.nan, "omega_f": np.nan, "omega_unstable": np.nan, "growth_unstable": np.nan, "z_tip_B": np.nan, "alpha_deg": np.nan, "V_trim_fail": np.nan,
           "trim_error": ""}
    try:
        r = flutter_search(model_at, SPEEDS, omega_min=OMEGA_MIN, xtol=XTOL, which=WHICH)
        if r.V_f is not None:
            g, i = r.modes[-1].growth(OMEGA_MIN)  # the grid speed above V_f: the mode that went unstable
            out.update(V_f=r.V_f, omega_f=r.omega_f, omega_unstable=r.modes[-1].omega[i], growth_unstable=g)
            t = model_at.references[r.V_f].trim
            if t is not None:
                out.update(z_tip_B=t.z_tip / t.B, alpha_deg=np.degrees(t.alpha))
        out["V_max"] = r.speeds[-1]
    except TrimError as e:
        done = sorted(model_at.references)
        out.update(V_trim_fail=model_at.attempted, V_max=done[-1] if done else np.nan, trim_error=str(e)[:200])
    out.update(evaluations=len(model_at.references), wall_s=time.perf_counter() - t0)
    return out


def sweep(sigmas, variants, out, workers):
    grid = Grid(sigma=list(sigmas), variant=list(variants))
    rows = run_sweep(flutter_point, grid, executor=make_executor(workers=workers), out=out,
                     units={"V_f": "m/s", "omega_f": "rad/s", "V_trim_fail": "m/s", "wall_s": "s"})
    return sorted(rows, key=lambda r: (r["sigma"], VARIANTS.index(r["variant"])))


def plot(rows, path):
    """V_f and omega_f vs sigma per variant; where a trim failed first, the speed it failed at (open
    markers: the bound of the trimmed references, stable up to the grid speed below it)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (ax_v, ax_w) = plt.subplots(1, 2, figsize=(10, 4))
    for variant, style, color in zip(VARIANTS, ("o--", "s-", "^-"), ("C0", "C1", "C2")):
        r = [x for x in rows if x["variant"] == variant and x["status"] == "ok"]
        f = [x for x in r if np.isfinite(x["V_f"])]
        if f:
            ax_v.plot([x["sigma"] for x in f], [x["V_f"] for x in f], style, color=color, label=f"{variant}: V_f")
            ax_w.plot([x["sigma"] for x in f], [x["omega_f"] for x in f], style, color=color, label=variant)
        t = [x for x in r if np.isfinite(x["V_trim_fail"])]
        if t:
            ax_v.plot([x["sigma"] for x in t], [x["V_trim_fail"] for x in t], style[0], mfc="none", color=color,
                      label=f"{variant}: no trim (no flutter below)")
    ax_v.set(xlabel="sigma", ylabel="speed [m/s]")
    ax_w.set(xlabel="sigma", ylabel="flutter frequency omega_f [rad/s]")
    for ax in (ax_v, ax_w):
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("HALE (cases/hale.toml): flutter vs sigma, rho = 0.0899 kg/m^3")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def read_rows(path):
    """Rows of a sweep CSV (header 'name [unit]'), numbers as floats."""
    import csv
    with open(path) as f:
        rows = list(csv.DictReader(f))
    out = []
    for r in rows:
        row = {k.split(" [")[0]: v for k, v in r.items()}
        for k, v in row.items():
            try:
                row[k] = float(v)
            except ValueError:
                pass
        out.append(row)
    return out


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
                   "AeroelasticSystem": "linear/system.py", "trim": "master/trim.py",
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
    ap.add_argument("--sigma", type=float, nargs="+", default=[0.1, 0.2, 0.3, 0.4, 0.5])
    ap.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=VARIANTS)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default=str(ROOT / "results" / "hale_flutter.csv"))
    ap.add_argument("--figure", default=str(ROOT / "docs" / "figures" / "hale_flutter.png"))
    ap.add_argument("--plot", help="only plot this sweep CSV")
    ap.add_argument("--V", type=float, default=25.0, help="speed of the timed point [m/s]")
    args = ap.parse_args(argv)
    if args.timing:
        timing(args.sigma[0], args.variants[-1], args.V, 12)
        return
    if args.plot:
        plot(read_rows(args.plot), args.figure)
        return
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    rows = sweep(args.sigma, args.variants, args.out, args.workers)
    print("sigma variant V_f[m/s] omega_f[rad/s] z_tip/B V_trim_fail evaluations wall[s] status")
    for r in rows:
        print(r["sigma"], r["variant"], *(f"{r.get(c, np.nan):.4g}" for c in
              ("V_f", "omega_f", "omega_unstable", "z_tip_B", "V_trim_fail", "evaluations", "wall_s")), r["status"], r.get("error") or "")
    plot(rows, args.figure)


if __name__ == "__main__":
    main()
