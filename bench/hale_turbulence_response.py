"""Response statistics of the HALE in turbulence (cases/hale_turbulence.toml) from simulation
results: the right wing tip's z_a and the load factor n = F_z^G / (m g) (aerodynamic force only),
their mean and RMS about the mean per window and over the run, against a calm-air run of the same
aircraft when given, and the step-to-step (Nyquist, 1 / (2 dt)) part of n, |n_k - (n_(k-1) +
n_(k+1)) / 2|, the symptom of an undamped numerical mode. Prints figures, asserts nothing.

Run: sharpfmu run cases/hale_turbulence.toml --out results/hale_turbulence
     python bench/hale_turbulence_response.py results/hale_turbulence [--calm results/hale_calm] [--window 2]
"""
import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "src"))
from sharpfmu.master.case import load_case  # noqa: E402
from sharpfmu.master.output.results import read_table  # noqa: E402

CASE = os.path.join(os.path.dirname(__file__), "..", "cases", "hale_turbulence.toml")
G = 9.80665  # m/s^2


def response(folder, tip, weight):
    """(t, tip z_a, n) of the simulation.csv in ``folder``."""
    h, _ = read_table(os.path.join(folder, "simulation.csv"))
    t = np.asarray(h["t"])
    R_a = np.asarray(h["R_a"]).reshape(t.size, -1, 3)
    return t, R_a[:, tip, 2], np.asarray(h["F_total_G"])[:, 2] / weight


def alternating(n):
    """Step-to-step part of a sampled history (n_steps - 2,): zero for any signal linear over two steps."""
    return np.abs(n[1:-1] - 0.5 * (n[:-2] + n[2:]))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("results", help="folder of the turbulence run (simulation.csv)")
    ap.add_argument("--calm", help="folder of the same aircraft's calm-air run")
    ap.add_argument("--window", type=float, default=2.0, help="window of the per-window figures [s]")
    args = ap.parse_args()
    case = load_case(CASE)
    tip, weight = case.node("right_wing.end"), case.total_mass() * G
    t, z, n = response(args.results, tip, weight)
    calm = response(args.calm, tip, weight) if args.calm else None
    print(f"{args.results}: {t.size - 1} steps to t = {t[-1]:.3f} s; tip node {tip}, m = {case.total_mass():.2f} kg")
    print(f"{'window [s]':>14} {'tip z mean':>11} {'tip z rms':>10} {'n mean':>8} {'n rms':>7} {'n alt max':>10}"
          + (f" {'dz rms':>7} {'dn rms':>7}" if calm else ""))
    alt = np.r_[0.0, alternating(n), 0.0]
    for a in np.arange(0.0, t[-1] - 1e-9, args.window):
        w = (t >= a) & (t < a + args.window)
        row = (f"{a:6.1f}-{a + args.window:<7.1f} {z[w].mean():11.4f} {z[w].std():10.4f} {n[w].mean():8.4f}"
               f" {n[w].std():7.4f} {alt[w].max():10.4f}")
        if calm:
            m = min(w.size, calm[0].size)
            dz, dn = z[:m][w[:m]] - calm[1][:m][w[:m]], n[:m][w[:m]] - calm[2][:m][w[:m]]
            row += f" {np.sqrt(np.mean(dz ** 2)):7.4f} {np.sqrt(np.mean(dn ** 2)):7.4f}"
        print(row)
    after = t >= 1.0  # past the start, where the field already acts on the steady start
    print(f"t >= 1 s: tip z mean {z[after].mean():.4f} m, rms {z[after].std():.4f} m, range "
          f"[{z[after].min():.4f}, {z[after].max():.4f}] m; n mean {n[after].mean():.4f}, rms {n[after].std():.4f}, "
          f"range [{n[after].min():.4f}, {n[after].max():.4f}]; step-to-step part of n at most "
          f"{alternating(n[after]).max():.4f}")
    if calm:
        m = min(t.size, calm[0].size)
        z_calm, n_calm = calm[1][:m], calm[2][:m]
        print(f"calm air: tip z {z_calm.mean():.4f} m (spread {np.ptp(z_calm):.2e}), n {n_calm.mean():.4f} "
              f"(spread {np.ptp(n_calm):.2e}), step-to-step part of n at most {alternating(n_calm).max():.2e}")


if __name__ == "__main__":
    main()
