"""Free-wake summation, direct vs treecode (uvlm.treecode): cost per call of the wake-corner
velocities for 1e2 .. 1e5 wake panels with the tree's error, the fitted exponents and the
crossover (figure docs/figures/wake_summation.png); then case B's free wake (bench_uvlm.py:
8 x 32 wing, 200 steps) and the free-wake HALE step (cases/hale_doublet.toml, from the trim),
each direct vs tree vs the prescribed wake in the same run. Prints figures, asserts nothing.

Sweep wake: case B's (32 strips over 8 m, rows c/M = 0.125 m, core radius 0.02 m) rolled up with
a smooth spiral, elliptic circulation; targets its corners, sources its segments. Direct summation
is linear in the number of targets, so above ``--direct-pairs`` target-segment pairs it is timed on
a random subset of targets and scaled (said in the output); the error is measured on that subset.

Run: python bench/bench_wake_summation.py [--max 100000] [--direct-pairs 4e8] [--no-case-b] [--no-hale]
"""
import argparse
import os
import sys
import time
from dataclasses import replace

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "src"))
sys.path.insert(0, os.path.dirname(__file__))
from sharpfmu.uvlm import UVLM, UVLMInputs, kernels, treecode  # noqa: E402
from sharpfmu.uvlm.params import TREE_SUMMATION_PAIRS  # noqa: E402
from bench_uvlm import CHORD, V, wing_params  # noqa: E402

N, SPAN, DX, CORE = 32, 8.0, 0.125, 0.02


def rolled_up_wake(rows):
    """Corners (rows+1, N+1, 3) and segments (A, B, Gamma) of a rolled-up case-B-sized wake."""
    x = DX * np.arange(rows + 1)[:, None]
    eta = np.linspace(-1.0, 1.0, N + 1)[None, :]
    turn = 2.0 * np.pi * np.abs(eta) ** 3 * np.minimum(x / 5.0, 1.0)
    radius = 0.1 * SPAN * (1.0 - np.abs(eta))
    X = np.stack(np.broadcast_arrays(x, np.sign(eta) * (SPAN / 2 - radius * np.cos(turn)),
                                     radius * np.sin(turn)), axis=-1)
    Gamma = np.broadcast_to(np.sqrt(1.0 - (0.5 * (eta[0, 1:] + eta[0, :-1])) ** 2), (rows, N))
    return X, kernels.concat_segments(list(kernels.grid_segments(X, Gamma)))


def best_time(f, repeats):
    best, out = np.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = f()
        best = min(best, time.perf_counter() - t0)
    return best, out


def errors(u, u_ref):
    """max |u - u_ref| / max |u_ref| and RMS |u - u_ref| / RMS |u_ref|."""
    e = np.linalg.norm(u - u_ref, axis=1)
    return e.max() / np.linalg.norm(u_ref, axis=1).max(), np.sqrt(np.mean(e ** 2) / np.mean(np.sum(u_ref ** 2, 1)))


def sweep(max_panels, direct_pairs):
    """Table of direct and tree cost per call vs wake panels; fits, crossover, figure."""
    rng = np.random.default_rng(0)
    t0 = time.perf_counter()
    X, (A, B, G) = rolled_up_wake(4)
    treecode.tree_velocity(X.reshape(-1, 3), A, B, G, CORE)
    print(f"treecode first call (numba compile or cache load): {time.perf_counter() - t0:.1f} s")
    kernels.induced_velocity(X.reshape(-1, 3), A, B, G, CORE)
    print(" panels  targets segments   direct s     tree s  direct/tree  max err   rms err  note")
    rows = []
    for n in (n for n in (100, 300, 1000, 3000, 10000, 30000, 100000, 300000) if n <= max_panels):
        X, (A, B, G) = rolled_up_wake(max(n // N, 1))
        P = X.reshape(-1, 3)
        repeats = 3 if n <= 3000 else 1
        t_tree, u_tree = best_time(lambda: treecode.tree_velocity(P, A, B, G, CORE), repeats)
        sample, note = np.arange(P.shape[0]), ""
        if P.shape[0] * G.size > direct_pairs:
            sample = np.sort(rng.choice(P.shape[0], int(direct_pairs // G.size), replace=False))
            note = f"direct timed on {sample.size} targets, scaled"
        t_direct, u_direct = best_time(lambda: kernels.induced_velocity(P[sample], A, B, G, CORE), repeats)
        t_direct *= P.shape[0] / sample.size
        e_max, e_rms = errors(u_tree[sample], u_direct)
        rows.append((n, P.shape[0] * G.size, t_direct, t_tree, bool(note)))
        print(f" {n:6d}  {P.shape[0]:7d} {G.size:8d}  {t_direct:9.4f} {t_tree:10.4f}  {t_direct / t_tree:9.2f}"
              f"   {e_max:.1e}   {e_rms:.1e}  {note}", flush=True)
    n, pairs, t_d, t_t, sampled = map(np.array, zip(*rows))
    big = n >= 1000
    k_d = np.polyfit(np.log(n[big]), np.log(t_d[big]), 1)[0]
    k_t = np.polyfit(np.log(n[big]), np.log(t_t[big]), 1)[0]
    print(f"fitted exponents (>= 1000 panels): direct t ~ n^{k_d:.2f}, tree t ~ n^{k_t:.2f}")
    ratio = np.log(t_d / t_t)
    cross = np.flatnonzero((ratio[:-1] < 0) & (ratio[1:] >= 0))
    if cross.size:
        i = cross[0]
        w = -ratio[i] / (ratio[i + 1] - ratio[i])
        n_x = np.exp(np.log(n[i]) + w * (np.log(n[i + 1]) - np.log(n[i])))
        p_x = np.exp(np.log(pairs[i]) + w * (np.log(pairs[i + 1]) - np.log(pairs[i])))
        print(f"crossover: the tree wins above about {n_x:.0f} wake panels ({p_x:.2e} target-segment pairs; "
              f"UVLMParams.tree_summation_pairs = {TREE_SUMMATION_PAIRS:.2e})")
    else:
        print("no crossover in the measured range")
    plot(n, t_d, t_t, k_d, k_t, sampled)


def plot(n, t_d, t_t, k_d, k_t, sampled):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4.2))
    ax.loglog(n, t_d, "o-", label=f"direct Biot-Savart (fit n^{k_d:.2f})")
    if sampled.any():
        ax.loglog(n[sampled], t_d[sampled], "o", color="w", markeredgecolor="C0",
                  label="direct, sampled targets, scaled")
    ax.loglog(n, t_t, "s-", label=f"treecode, order 5, theta 0.3 (fit n^{k_t:.2f})")
    ax.set_xlabel("wake panels")
    ax.set_ylabel("s per wake-corner velocity evaluation")
    ax.set_title("free-wake summation, case B wake (2 shared cores)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    path = os.path.join(os.path.dirname(__file__), "..", "docs", "figures", "wake_summation.png")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    print(f"plot: {os.path.normpath(path)}")


def timed_run(model, inputs_at, steps, dt, t0=0.0):
    """(s per step over the run, s of the last step, outputs of the last step)."""
    start = time.perf_counter()
    for k in range(steps):
        t_k = time.perf_counter()
        out = model.step(t0 + k * dt, dt, inputs_at(k))
    return (time.perf_counter() - start) / steps, time.perf_counter() - t_k, out


def case_b(steps=200, M=8):
    """Case B: 200 steps from rest, prescribed wake, free wake direct and tree."""
    dt = CHORD / (M * V)
    runs = {}
    for name, overrides in (("prescribed", dict()), ("free, direct", dict(free_wake=True, wake_summation="direct")),
                            ("free, tree", dict(free_wake=True, wake_summation="tree"))):
        params = replace(wing_params(M, N, steps, free_wake=overrides.pop("free_wake", False)), **overrides)
        model = UVLM(params, UVLMInputs.at_rest(params))
        inputs = UVLMInputs.at_rest(params)
        per_step, last, out = timed_run(model, lambda k: inputs, steps, dt)
        runs[name] = (per_step, last, out, model.state.wakes[0].active_corners)
        print(f"case B, {name:13s}: {per_step * 1e3:8.1f} ms/step over {steps} steps, last step "
              f"{last * 1e3:8.1f} ms, CL {out.CL[0]:.8f}, CDi {out.CDi[0]:.8f}", flush=True)
    base = runs["prescribed"][0]
    (d, d_last, o_d, X_d), (t, t_last, o_t, X_t) = runs["free, direct"], runs["free, tree"]
    print(f"case B: free/prescribed per step: direct {d / base:.2f}, tree {t / base:.2f}; direct/tree "
          f"{d / t:.2f} (last step {d_last / t_last:.2f}); tree vs direct: CL {abs(o_t.CL[0] / o_d.CL[0] - 1):.1e}, "
          f"CDi {abs(o_t.CDi[0] / o_d.CDi[0] - 1):.1e} relative, wake corners "
          f"{np.abs(X_t - X_d).max() / np.abs(X_d - X_d[0]).max():.1e} of the wake's extent")


def hale(steps=20):
    """The free-wake HALE step from the trimmed steady state (full wake), direct vs tree vs prescribed."""
    from sharpfmu.master.analyses.aeroelastic import case_uvlm, uvlm_inputs
    from sharpfmu.master.analyses.trim import TrimProblem, trim
    from sharpfmu.master.case import load_case
    case = load_case(os.path.join(os.path.dirname(__file__), "..", "cases", "hale_doublet.toml"))
    trimmed = trim(TrimProblem(case, 0.2, case.study.trim, case.study.static_aeroelastic))
    dt = 0.02
    runs = {}
    for name, overrides in (("prescribed", {}), ("free, direct", dict(free_wake=True, wake_summation="direct")),
                            ("free, tree", dict(free_wake=True, wake_summation="tree"))):
        model, _ = case_uvlm(case, **overrides)
        inputs = uvlm_inputs(model.params, trimmed.state, [trimmed.delta])
        model.start_steady(inputs, trimmed.Gamma_b, trimmed.X_w_G)
        model.step(0.0, dt, inputs)  # warm-up (compile or cache load)
        per_step, _, out = timed_run(model, lambda k: inputs, steps, dt, dt)
        P = sum(w.active_corners.shape[0] * w.active_corners.shape[1] for w in model.state.wakes)
        runs[name] = (per_step, out)
        print(f"HALE uvlm step, {name:13s}: {per_step * 1e3:8.1f} ms/step ({P} wake corners), CL {out.CL[0]:.8f}",
              flush=True)
    base, (d, o_d), (t, o_t) = runs["prescribed"][0], runs["free, direct"], runs["free, tree"]
    print(f"HALE: free/prescribed per step: direct {d / base:.2f}, tree {t / base:.2f}; direct/tree {d / t:.2f}; "
          f"CL tree vs direct {abs(o_t.CL[0] / o_d.CL[0] - 1):.1e} relative")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--max", type=float, default=1e5, help="largest number of wake panels of the sweep")
    parser.add_argument("--direct-pairs", type=float, default=4e8, help="pairs above which direct is sampled")
    parser.add_argument("--no-sweep", action="store_true")
    parser.add_argument("--no-case-b", action="store_true")
    parser.add_argument("--no-hale", action="store_true")
    args = parser.parse_args()
    if not args.no_sweep:
        sweep(args.max, args.direct_pairs)
    if not args.no_case_b:
        case_b()
    if not args.no_hale:
        hale()


if __name__ == "__main__":
    main()
