"""Steady UVLM solve (influence matrix, LU, loads) on the 8 x 32 flat plate of bench_uvlm.py, beside
SHARPy's static solve on the same lattice. Prints figures, asserts nothing.

Lattice: AR 8, chord 1 m, 8 x 32 uniform panels, alpha 5 deg, V 10 m/s, a straight wake of
``--rows`` rows of c/M (default 100, cases/plate_steady.toml), finite (the fixed point of the time
stepping) and semi-infinite. SHARPy 2.4 (``ic-sharpy`` on PyPI, not a dependency of sharpfmu:
install it in a separate venv, e.g. ``python -m venv /work/venv-sharpy &&
/work/venv-sharpy/bin/pip install ic-sharpy``; its structural library wants the system's
liblapack3 and libgfortran5) is run in that interpreter (``--sharpy-python``) on the same vortex
rings (SHARPy's grid zeta is its vortex grid with the collocation points at the ring centres:
sharpfmu's ring corners, with its collocation points at the panels' three-quarter chord, are the
same points) and the same finite wake: the call its StaticUvlm solver makes,
``uvlmlib.vlm_solver`` (the C++ UVLM: influence matrix, solve, forces) with StaticUvlm's
default settings (no horseshoe; and with its horseshoe wake, one row to the semi-infinite wake's
last line, beside sharpfmu's semi-infinite wake), as many cores as numba has threads.

    python bench/bench_steady.py [--rows 100] [--sharpy-python /work/venv-sharpy/bin/python]
"""
import argparse
import json
import os
import subprocess
import sys
import time
from dataclasses import replace

import numba
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
from bench_uvlm import CHORD, SPAN, V, ALPHA, wing_params  # noqa: E402

from sharpfmu.uvlm import UVLM, UVLMInputs  # noqa: E402

M, N = 8, 32
DT = CHORD / (M * V)

SHARPY = r'''
import json, sys, time
import numpy as np
import sharpy.aero.utils.uvlmlib as uvlmlib
from sharpy.utils.datastructures import AeroTimeStepInfo

a = json.loads(sys.stdin.read())
zeta, zeta_star, u = (np.asarray(a[k]).transpose(2, 0, 1).copy() for k in ("zeta", "zeta_star", "u"))
ts = AeroTimeStepInfo(np.array([[zeta.shape[1] - 1, zeta.shape[2] - 1]]),
                      np.array([[zeta_star.shape[1] - 1, zeta_star.shape[2] - 1]]))
ts.zeta[0][:], ts.zeta_star[0][:], ts.u_ext[0][:] = zeta, zeta_star, u
# StaticUvlm's defaults (solvers/staticuvlm.py; importing it loads the structural library too)
settings = dict(horseshoe=a["horseshoe"], nonlifting_body_interactions=False, only_nonlifting=False,
                phantom_wing_test=False, num_cores=a["cores"], n_rollup=0, rollup_dt=0.1, rollup_aic_refresh=1,
                rollup_tolerance=1e-4,
                iterative_solver=False, iterative_tol=1e-4, iterative_precond=False, rho=a["rho"],
                vortex_radius=1e-6, vortex_radius_wake_ind=1e-6, rbm_vel_g=np.zeros(6), centre_rot_g=np.zeros(3),
                ignore_first_x_nodes_in_force_calculation=0)
best = np.inf
for _ in range(a["repeats"]):
    ts.gamma_star[0][:] = 0.0
    t0 = time.perf_counter()
    uvlmlib.vlm_solver(ts, settings)
    best = min(best, time.perf_counter() - t0)
F = sum(f[:3].sum(axis=(1, 2)) for f in ts.forces)
print(json.dumps({"seconds": best, "F": F.tolist()}))
'''


def sharpfmu_steady(params, repeats):
    """(best s, outputs, model) of UVLM.solve_steady on the plate."""
    inputs = UVLMInputs.at_rest(params)
    model = UVLM(params, inputs)
    out = model.solve_steady(inputs, DT)
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = model.solve_steady(inputs, DT)
        best = min(best, time.perf_counter() - t0)
    return best, out, model


def sharpy_steady(python, model, repeats, horseshoe=False):
    """(best s, total force (3,) N) of SHARPy's static solve on the lattice and wake of ``model``
    (``horseshoe``: one wake row, from the trailing edge to the last line of the model's wake)."""
    g, X_w = model.state.geometry[0], model.state.wakes[0].X_G
    u = np.broadcast_to(model.params.u_inf_G, g.ring_G.shape)
    args = dict(zeta=g.ring_G.tolist(), zeta_star=(X_w[[0, -1]] if horseshoe else X_w).tolist(), u=u.tolist(),
                rho=model.params.rho, cores=numba.get_num_threads(), repeats=repeats, horseshoe=horseshoe)
    run = subprocess.run([python, "-c", SHARPY], input=json.dumps(args), capture_output=True, text=True,
                         env={k: v for k, v in os.environ.items() if k != "PYTHONPATH"})
    if run.returncode:
        raise RuntimeError(run.stderr.strip().splitlines()[-1])
    result = json.loads(run.stdout.strip().splitlines()[-1])
    return result["seconds"], np.array(result["F"])


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rows", type=int, default=100, help="wake rows of c/M")
    p.add_argument("--repeats", type=int, default=20, help="solves timed (the best is printed)")
    p.add_argument("--sharpy-python", default="/work/venv-sharpy/bin/python",
                   help="an interpreter with ic-sharpy installed")
    args = p.parse_args()
    print(f"numba {numba.__version__}, {numba.get_num_threads()} threads; plate {M} x {N}, AR {SPAN / CHORD:g}, "
          f"alpha {np.degrees(ALPHA):g} deg, {args.rows} wake rows of c/M (best of {args.repeats})")
    qS = 0.5 * 1.225 * V ** 2 * SPAN * CHORD
    e_L = np.array([-np.sin(ALPHA), 0.0, np.cos(ALPHA)])
    ours = {}
    for wake in ("finite", "semi_infinite"):
        params = replace(wing_params(M, N, args.rows), steady_wake=wake)
        seconds, out, model = sharpfmu_steady(params, args.repeats)
        print(f"  sharpfmu, {wake:13s} wake: {1e3 * seconds:7.2f} ms, CL {out.CL[0]:.6f}, CDi {out.CDi[0]:.7f}")
        ours[wake] = (seconds, model)
    if not os.path.exists(args.sharpy_python):
        print(f"  SHARPy: no interpreter {args.sharpy_python} (install ic-sharpy there; see the docstring)")
        return
    for wake, horseshoe in (("finite", False), ("semi_infinite", True)):
        try:
            seconds, F = sharpy_steady(args.sharpy_python, ours[wake][1], args.repeats, horseshoe)
        except RuntimeError as error:
            print(f"  SHARPy failed: {error}")
            return
        name = "horseshoe" if horseshoe else "finite wake"
        print(f"  SHARPy 2.4 uvlmlib.vlm_solver, {name}: {1e3 * seconds:7.2f} ms, "
              f"CL {F @ e_L / qS:.6f}; SHARPy / sharpfmu ({wake}) {seconds / ours[wake][0]:.2f}")


if __name__ == "__main__":
    main()
