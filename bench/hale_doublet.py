"""Figure 11 of the SHARP paper: the HALE (cases/hale.toml) trimmed at 25 m/s (nonlinear trim,
sharpfmu.master.analyses.trim), then an elevator (1-cos) doublet of 5 deg, T = 1 s, from t0 = 0.5 s, dt = 0.02 s,
Gauss-Seidel + predictor, for sigma = 1e-5, 0.2, 0.5; v_G,x, v_G,z, omega_G,y of frame a in G on
one figure (docs/figures/hale_doublet.png), the oscillation amplitudes per sigma, and (``--rigid``)
the rigid 6-DOF model of the same mass, cg, inertia and aerodynamics (uvlm + flightdyn rigid,
sharpfmu.master.analyses.mass_properties) trimmed by the linear trim at sigma = 1e-5.

    python bench/hale_doublet.py --t-end 10 --rigid          # about 2-4 min on this 2-core machine
    python bench/hale_doublet.py --sigma 1e-5 --t-end 2 --no-doublet   # drift from trim
"""
import argparse
from pathlib import Path
import time

import numpy as np

from sharpfmu.common.rotations import quat_to_rotation
from sharpfmu.master.case import load_case
from sharpfmu.master.analyses.mass_properties import write_rigid_case
from sharpfmu.master.output.plots import _save
from sharpfmu.master.output.results import read_table
from sharpfmu.master.studies.simulate import simulate
from sharpfmu.master.analyses.trim import TrimProblem, TrimSettings, trim

ROOT = Path(__file__).resolve().parents[1]
HALE = ROOT / "cases" / "hale.toml"
SIGMAS = (1e-5, 0.2, 0.5)
DT, T0 = 0.02, 0.5


def doublet(amplitude_deg=5.0, t0=T0, T=1.0):
    """flightdyn start values of the elevator doublet (channel 1)."""
    return {"delta_schedule[1]": 3, "delta_amplitude[1]": np.radians(amplitude_deg), "delta_t0[1]": t0,
            "delta_T[1]": T}


def trimmed(sigma, linear=False, tolerance=1e-7):
    return trim(TrimProblem(load_case(HALE), sigma, TrimSettings(tolerance=tolerance)), linear=linear)


def run_flexible(sigma, out, t_end, disturb=True, fmu_dir=None):
    """Trim (nonlinear) at ``sigma``, simulate the doublet from it; (history, trim, SimulationResult)."""
    result = trimmed(sigma)
    start = {"beam": {"sigma": sigma}, "flightdyn": doublet() if disturb else {}}
    r = simulate(HALE, out, fmu_dir=fmu_dir, dt=DT, t_end=t_end, trim=result, start=start, plots_on=False)
    return read_table(r.files["csv"])[0], result, r


def run_rigid(out, t_end, disturb=True, fmu_dir=None):
    """The rigid 6-DOF HALE (generated case file), linear trim at sigma = 1e-5, the same doublet."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    case_path = write_rigid_case(HALE, out / "hale_rigid.toml")
    result = trimmed(1e-5, linear=True)
    r = simulate(case_path, out, fmu_dir=fmu_dir, dt=DT, t_end=t_end, trim=result,
                 start={"flightdyn": doublet() if disturb else {}}, plots_on=False)
    return read_table(r.files["csv"])[0], result, r


def inertial(h):
    """v_G = C^{Ga} v_a, omega_G = C^{Ga} omega_a (n, 3) from the frame columns (the beam's or the rigid
    flightdyn's, at each row's t; flightdyn's own v_G of a flexible run lags one step: it steps first)."""
    C = np.array([quat_to_rotation(q) for q in h["quat"]])
    return np.einsum("nij,nj->ni", C, h["v_a"]), np.einsum("nij,nj->ni", C, h["omega_a"])


def signals(h):
    """t, v_G,x, v_G,z, omega_G,y, elevator of a history."""
    v_G, omega_G = inertial(h)
    return h["t"], v_G[:, 0], v_G[:, 2], omega_G[:, 1], h["delta_elevator"]


def amplitudes(h, t0=T0):
    """Peak-to-peak of v_G,x, v_G,z, omega_G,y for t >= t0."""
    t, *x, _ = signals(h)
    keep = t >= t0 - 1e-9
    return [float(np.ptp(s[keep])) for s in x]


def compare(flexible, rigid):
    """{name: (index, max |flexible - rigid|, rigid peak-to-peak)} of v_G,x, v_G,z, omega_G,y."""
    n = min(len(flexible["t"]), len(rigid["t"]))
    f, r = signals(flexible), signals(rigid)
    return {name: (k, float(np.abs(f[k][:n] - r[k][:n]).max()), float(np.ptp(r[k][:n])))
            for k, name in ((1, "v_G,x"), (2, "v_G,z"), (3, "omega_G,y"))}


def figure(runs, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axs = plt.subplots(4, 1, figsize=(8, 10), sharex=True)
    labels = ("elevator $\\delta - \\delta_{trim}$ [deg]", "$v_{G,x}$ [m/s]", "$v_{G,z}$ [m/s]",
              "$\\omega_{G,y}$ [rad/s]")
    for name, (h, result) in runs.items():
        t, vx, vz, wy, d = signals(h)
        style = {"ls": "--", "color": "k"} if name == "rigid" else {}
        axs[0].plot(t, np.degrees(d - result.delta), label=name, **style)
        for ax, s in zip(axs[1:], (vx, vz, wy)):
            ax.plot(t, s, label=name, **style)
    for ax, label in zip(axs, labels):
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axs[0].legend(fontsize="small", ncol=4)
    axs[0].set_title("HALE, trimmed at 25 m/s, (1-cos) elevator doublet 5 deg, T = 1 s (cf. Figure 11)")
    axs[-1].set_xlabel("t [s]")
    fig.tight_layout()
    return _save(fig, path)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--t-end", type=float, default=10.0)
    p.add_argument("--sigma", type=float, nargs="+", default=list(SIGMAS))
    p.add_argument("--rigid", action="store_true", help="add the rigid 6-DOF model")
    p.add_argument("--no-doublet", action="store_true", help="no disturbance: drift from trim")
    p.add_argument("--out", default="results/hale_doublet")
    p.add_argument("--figure", default=str(ROOT / "docs" / "figures" / "hale_doublet.png"))
    args = p.parse_args()
    out, runs = Path(args.out), {}
    for sigma in args.sigma:
        t0 = time.perf_counter()
        h, result, r = run_flexible(sigma, out / f"sigma_{sigma:g}", args.t_end, not args.no_doublet,
                                    fmu_dir=out / "fmus")
        runs[f"sigma = {sigma:g}"] = (h, result)
        print(f"sigma = {sigma:g}: trim alpha {np.degrees(result.alpha):.3f} deg, delta {np.degrees(result.delta):.3f} "
              f"deg, T {result.T:.3f} N, z_tip/B {result.z_tip / result.B:.4f}; {r.n_steps} steps in "
              f"{r.wall_time:.1f} s ({1e3 * r.wall_time / r.n_steps:.1f} ms/step; "
              + ", ".join(f"{u} {1e3 * s / r.n_steps:.1f}" for u, s in r.unit_time.items())
              + f"); total {time.perf_counter() - t0:.1f} s")
    if args.rigid:
        h, result, r = run_rigid(out / "rigid", args.t_end, not args.no_doublet, fmu_dir=out / "fmus_rigid")
        runs["rigid"] = (h, result)
        print(f"rigid: trim alpha {np.degrees(result.alpha):.3f} deg, delta {np.degrees(result.delta):.3f} deg, "
              f"T {result.T:.3f} N; {r.n_steps} steps in {r.wall_time:.1f} s")
    print("peak-to-peak for t >= t0 (v_G,x [m/s], v_G,z [m/s], omega_G,y [rad/s]); max |.| over the run:")
    for name, (h, _) in runs.items():
        _, vx, vz, wy, _ = signals(h)
        a = amplitudes(h, 0.0 if args.no_doublet else T0)
        print(f"  {name:>14}: ptp {a[0]:.4f} {a[1]:.4f} {a[2]:.5f}; max {np.abs(vx).max():.3e} {np.abs(vz).max():.3e} "
              f"{np.abs(wy).max():.3e}")
    if "rigid" in runs and "sigma = 1e-05" in runs:
        for name, (k, d, scale) in compare(runs["sigma = 1e-05"][0], runs["rigid"][0]).items():
            print(f"  rigid vs sigma = 1e-5 {name}: max |diff| {d:.3e} = {d / scale:.2%} of the rigid peak-to-peak")
    if not args.no_doublet:
        print(f"figure: {figure(runs, Path(args.figure))}")


if __name__ == "__main__":
    main()
