"""Inline settings of the beam/CRV kernels (issue 15 item 5): compilation time against Jacobian time.

    python bench/bench_inline.py [--rounds 3] [--variants main,all]

Each variant is a copy of src/ in which some ``@njit(**_J)`` functions of
``common/crv_kernels.py`` and ``beam/kernels.py`` get ``inline="always"`` (numba then types their
bodies at every call site). For each, in fresh processes with the variant's own empty
NUMBA_CACHE_DIR: the CPU seconds of the first clamped and free-flight Newmark steps of the HALE
wing (bench_beam.time_library: imports excluded, the beam kernels compiled); then, warm, the
Jacobian and the residual of the HALE wing of 32 elements in free flight (thread CPU, best of 7
blocks of 40 calls, variants alternated over ``rounds``). Figures, not assertions.
"""
import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ARITH = ["add", "sub", "scale", "axpy", "dot", "cross"]
OPS = ARITH + ["_combine", "rot", "rot_t", "tan", "tan_t"]
VARIANTS = {
    "main": [],
    "arith": ARITH,
    "ops": OPS,
    "ops+strains": OPS + ["strains_B", "_mv6"],
    "ops+dtan": OPS + ["dtan", "dtan_t", "section_velocities"],
    "all": OPS + ["dtan", "dtan_t", "section_velocities", "strains_B", "_mv6"],  # as before commit 23ec271
}
FILES = ("sharpfmu/common/crv_kernels.py", "sharpfmu/beam/kernels.py")

COMPILE = """
import sys, time
sys.path.insert(0, {root!r})
from bench.bench_beam import time_library
c0 = time.process_time()
time_library(16, False, 1)
time_library(16, True, 1)
print(time.process_time() - c0)
"""

TIMES = """
import sys, time
sys.path.insert(0, {root!r})
import numpy as np
from bench.bench_beam import hale_wing, loads_for
from sharpfmu.beam.assembly import BeamSystem
from sharpfmu.beam.dynamic import NewmarkIntegrator
from sharpfmu.beam.loads import BeamLoads
from sharpfmu.beam.state import BeamState
model = hale_wing(32)
system = BeamSystem(model, free_flight=True)
integ = NewmarkIntegrator(system)
loads = BeamLoads(dead_a=loads_for(model), gravity_G=np.array([0.0, 0.0, -9.80665]))
st = BeamState.reference(model)
for _ in range(5):
    st, _ = integ.step(st, 0.02, loads)
args = (st.q, st.qd, st.qdd, st.frame, loads)
for f in (lambda: system.jacobian(*args, 1e-4, 1e-2, 1.0), lambda: system.reduced_residual(*args)):
    f()
    blocks = []
    for _ in range(7):
        c0 = time.thread_time()
        for _ in range(40):
            f()
        blocks.append((time.thread_time() - c0) / 40)
    print(min(blocks))
"""


def make_variant(name, functions, base):
    """A copy of src/ with ``functions`` inlined; returns its folder."""
    folder = base / name
    shutil.copytree(ROOT / "src", folder / "src", ignore=shutil.ignore_patterns("__pycache__"))
    for f in FILES:
        path = folder / "src" / f
        text = path.read_text()
        for fn in functions:
            text = re.sub(r"@njit\(\*\*_J\)\ndef %s\(" % fn, '@njit(**_J, inline="always")\ndef %s(' % fn, text)
        path.write_text(text)
    return folder


def run(folder, code):
    env = dict(os.environ, PYTHONPATH=str(folder / "src"), NUMBA_CACHE_DIR=str(folder / "cache"),
               OPENBLAS_NUM_THREADS="1")
    out = subprocess.run([sys.executable, "-c", code.format(root=str(ROOT))], env=env, capture_output=True,
                         text=True, cwd=ROOT)
    if out.returncode:
        raise RuntimeError(out.stderr)
    return [float(x) for x in out.stdout.split()]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3, help="alternating warm timing rounds")
    ap.add_argument("--variants", default=",".join(VARIANTS), help=f"comma-separated, of {', '.join(VARIANTS)}")
    a = ap.parse_args()
    names = a.variants.split(",")
    with tempfile.TemporaryDirectory() as tmp:
        folders = {n: make_variant(n, VARIANTS[n], Path(tmp)) for n in names}
        compile_cpu = {n: run(f, COMPILE)[0] for n, f in folders.items()}
        times = {n: [] for n in names}
        for _ in range(a.rounds):
            for n, f in folders.items():
                times[n].append(run(f, TIMES))
    best = {n: [min(t[i] for t in times[n]) for i in (0, 1)] for n in names}
    ref = best[names[0]][0]
    print(f"{'variant':>12} {'compile CPU s':>13} {'Jacobian ms':>11} {'ratio':>6} {'residual ms':>11}  inlined")
    for n in names:
        print(f"{n:>12} {compile_cpu[n]:13.1f} {1e3 * best[n][0]:11.3f} {best[n][0] / ref:6.2f} "
              f"{1e3 * best[n][1]:11.3f}  {', '.join(VARIANTS[n]) or '-'}")


if __name__ == "__main__":
    main()
