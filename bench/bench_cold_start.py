"""Cold start (issue 15 item 5): what a first run costs before numba's cache is warm, and after.

    python bench/bench_cold_start.py [--t-end 10] [--skip-frame] [--baseline OTHER/src]

Copies src/ to a temporary folder (numba caches beside the sources, so the copy starts with an
empty cache, as a fresh clone does) and runs, each in a fresh process:

* ``sharpfmu run cases/frame_table1.toml`` twice, cold then warm: wall and CPU time of each and
  the difference (numba's compilation), with the compilation time of every kernel of the cold
  run (numba's compile events, CPU seconds, callees included in their caller's figure);
* the first step of the 8 x 32 flat plate (bench_uvlm.py's case) in a fresh process with the
  cache warm: imports, numba's own per-process setup (its target context: registries and runtime,
  which the first cached kernel of any process pays), construction, first step, second step;
* import times of the packages a run loads (``python -X importtime``);
* the prange kernels of ``sharpfmu.uvlm.kernels`` threaded and in one thread, same run.

``--baseline`` repeats the frame runs and the first step on another source tree (e.g. a
worktree of an older commit) in the same run, for the ratio. Figures, not assertions; the machine's load moves the wall times, the CPU times less.
"""
import argparse
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# a fresh process that runs the CLI with numba's compile events recorded (top level: kernels
# called from Python; CPU s per kernel and signature, callees' compilation included)
COMPILE_EVENTS = """
import sys, time
from numba.core import event
done, stack = [], []
class L(event.Listener):
    def on_start(self, ev): stack.append(time.process_time())
    def on_end(self, ev):
        t0 = stack.pop()
        if not stack:
            d = ev.data["dispatcher"]
            done.append((d.py_func.__module__ + "." + d.py_func.__name__, time.process_time() - t0))
event.register("numba:compile", L())
from sharpfmu.master.cli import main
code = main(sys.argv[1:])
for name, cpu in done:
    print(f"COMPILE {name} {cpu:.3f}")
sys.exit(code)
"""

FIRST_STEP = """
import sys, time
marks = [(time.perf_counter(), time.process_time())]
def mark(): marks.append((time.perf_counter(), time.process_time()))
sys.path.insert(0, {bench!r})
from bench_uvlm import CHORD, V, wing_params
from sharpfmu.uvlm import UVLM, UVLMInputs
mark()
from numba.core.registry import cpu_target
cpu_target.target_context.refresh()  # numba's per-process setup, else paid by the first cached kernel's load
mark()
params = wing_params(8, 32, 50)
inputs = UVLMInputs.at_rest(params)
model = UVLM(params, inputs)
mark()
model.step(0.0, CHORD / (8 * V), inputs)
mark()
model.step(CHORD / (8 * V), CHORD / (8 * V), inputs)
mark()
print("STEPS", *(f"{{w1 - w0:.4f}},{{c1 - c0:.4f}}" for (w0, c0), (w1, c1) in zip(marks, marks[1:])))
"""


def run(cmd, env, cwd=ROOT):
    """(wall s, CPU s of the child, stdout) of one subprocess."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    out = subprocess.run(cmd, env=env, cwd=cwd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if out.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, cmd))} failed:\n{out.stderr[-3000:]}")
    cpu = after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime
    return wall, cpu, out.stdout


def fresh_copy(src, tmp):
    """``src`` copied to tmp/src without its caches; the environment that makes the copy win."""
    shutil.copytree(src, tmp / "src", ignore=shutil.ignore_patterns("__pycache__"))
    env = dict(os.environ, PYTHONPATH=str(tmp / "src"))
    env.pop("NUMBA_CACHE_DIR", None)
    return env


def frame(env, tmp, t_end, label):
    """Cold and warm ``sharpfmu run cases/frame_table1.toml``; returns the CPU s they differ by."""
    args = ["run", str(ROOT / "cases" / "frame_table1.toml"), "--quiet"]
    if t_end is not None:
        args += ["--t-end", str(t_end)]
    cold = run([sys.executable, "-c", COMPILE_EVENTS, *args, "--out", str(tmp / "cold")], env)
    warm = run([sys.executable, "-c", COMPILE_EVENTS, *args, "--out", str(tmp / "warm")], env)
    print(f"sharpfmu run cases/frame_table1.toml{'' if t_end is None else f' --t-end {t_end}'}, fresh copy of {label}:")
    print(f"  cold (empty numba cache): {cold[0]:7.1f} s wall {cold[1]:7.1f} s CPU")
    print(f"  warm (cache beside the sources): {warm[0]:7.1f} s wall {warm[1]:7.1f} s CPU")
    print(f"  first-run cost: +{cold[0] - warm[0]:.1f} s wall, +{cold[1] - warm[1]:.1f} s CPU")
    kernels = [line.split()[1:] for line in cold[2].splitlines() if line.startswith("COMPILE ")]
    print(f"  kernels compiled in the cold run ({sum(float(c) for _, c in kernels):.1f} s CPU):")
    for name, cpu in kernels:
        print(f"    {name:45s} {float(cpu):6.2f} s CPU")
    again = [line for line in warm[2].splitlines() if line.startswith("COMPILE ")]
    print(f"  kernels compiled in the warm run: {len(again)}")
    return cold[1] - warm[1]


def first_step(env, label):
    """The 8 x 32 plate's first step in fresh processes (cache warm after the first)."""
    code = FIRST_STEP.format(bench=str(ROOT / "bench"))
    run([sys.executable, "-c", code], env)  # fills the cache
    rows = [[tuple(map(float, part.split(","))) for part in run([sys.executable, "-c", code], env)[2].split()[1:]]
            for _ in range(3)]
    best = [min(r[i] for r in rows) for i in range(5)]
    print(f"8 x 32 plate, fresh process, warm cache (best of 3), wall / CPU s, {label}:")
    for label, (w, c) in zip(("import sharpfmu.uvlm", "numba's setup", "UVLM(params)", "first step", "second step"),
                             best):
        print(f"  {label:22s} {w:7.3f} {c:7.3f}")
    print(f"  {'UVLM(params) + first step past numba setup':44s} {best[2][0] + best[3][0]:7.3f} {best[2][1] + best[3][1]:7.3f}")


def import_times(env):
    """Cumulative import time [s] of the packages a run loads (python -X importtime)."""
    print("import times (python -X importtime, cumulative, fresh process):")
    for module in ("numpy", "scipy.sparse.linalg", "numba", "sharpfmu.beam.solver", "sharpfmu.uvlm.solver",
                   "sharpfmu.master.case", "sharpfmu.master.run", "fmpy", "matplotlib.pyplot"):
        out = subprocess.run([sys.executable, "-X", "importtime", "-c", f"import {module}"], env=env,
                             capture_output=True, text=True)
        rows = [line.split("|") for line in out.stderr.splitlines() if line.startswith("import time:")]
        total = next((int(r[1]) for r in reversed(rows) if r[2].strip() == module), None)
        print(f"  {module:24s} {'n/a' if total is None else f'{total / 1e6:6.2f} s'}")


def prange_kernels(env):
    """The prange kernels threaded vs one thread on the plate's and a free wake's sums."""
    code = """
import time, numpy as np
from sharpfmu.uvlm import kernels as K
x, y = np.linspace(0, 1, 9)[:, None], np.linspace(-4, 4, 33)[None, :]
X = np.stack(np.broadcast_arrays(x, y, 0 * x), -1)
xw = 1 + np.arange(201)[:, None] * 0.125
Xw = np.stack(np.broadcast_arrays(xw, y, 0 * xw), -1)
P = (0.5 * (X[:-1, :-1] + X[1:, 1:])).reshape(-1, 3)
bound = K.ring_segments(X)[:2] + (np.ones(1024),)
wake = K.concat_segments(list(K.grid_segments(Xw, np.ones((200, 32)))))
def best(f, n):
    t = []
    for _ in range(n):
        t0 = time.perf_counter(); f(); t.append(time.perf_counter() - t0)
    return min(t)
for label, Q, (A, B, G), n in (("64 plate points x 1024 ring segments", P[:64], bound, 50),
                               ("256 plate points x 13032 wake segments", P, wake, 10),
                               ("6633 wake corners x 13032 wake segments", Xw.reshape(-1, 3), wake, 2)):
    args = (np.ascontiguousarray(Q), *K._prepare(A, B), G, 1e-16, np.empty_like(Q))
    tp = best(lambda: K._velocity_from_segments(*args), n)
    ts = best(lambda: K._velocity_from_segments_serial(*args), n)
    print(f"  {label:42s} threaded {1e3 * tp:9.2f} ms  one thread {1e3 * ts:9.2f} ms  one/threaded {ts / tp:5.2f}")
"""
    print(f"induced_velocity kernel, {os.cpu_count()} cores (threaded above uvlm.kernels.PARALLEL_PAIRS pairs):")
    print(run([sys.executable, "-c", code], env)[2].rstrip())


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-end", type=float, default=None, help="end time of the frame run [s] (default: the case's 10 s)")
    ap.add_argument("--skip-frame", action="store_true", help="no frame runs (they take minutes)")
    ap.add_argument("--baseline", type=Path, default=None, help="another tree's src/ to measure too")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        env = fresh_copy(ROOT / "src", tmp)
        if a.baseline is not None:
            (tmp / "baseline").mkdir()
            env_base = fresh_copy(a.baseline, tmp / "baseline")
        if not a.skip_frame:
            ours = frame(env, tmp, a.t_end, ROOT / "src")
            if a.baseline is not None:
                theirs = frame(env_base, tmp / "baseline", a.t_end, a.baseline)
                print(f"first-run CPU cost, this tree / baseline: {ours / theirs:.2f}")
        first_step(env, ROOT / "src")
        if a.baseline is not None:
            first_step(env_base, a.baseline)
        import_times(env)
        prange_kernels(env)


if __name__ == "__main__":
    main()
