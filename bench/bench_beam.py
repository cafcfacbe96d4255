"""Benchmark of the beam (issues 2, 15): time per Newmark step of the HALE wing of Table 4,
and the beam's share of the coupled HALE step.

    python bench/bench_beam.py [--steps 200] [--fmu]
    python bench/bench_beam.py --hale [--hale-steps 100] [--baseline /path/to/other/tree/src] [--recording FILE]

Prints, for 16/32/64 elements over the 32 m span, clamped at mid-span and free flying:
wall time per Newmark step (after a warm-up step, so numba compilation is excluded),
Newton iterations per step, the Jacobian (sparse, as the linear analyses take it), a
residual, and a Newton tangent (``BeamSystem.linearise``: residual, Jacobian and its band +
border LU) with one solve. Numba's compile/cache-load time is measured in a fresh
process and printed apart. With --fmu, the beam FMU of cases/hale_wing.toml is built and
stepped in fmpy with aerodynamic-like input loads, and its per-step overhead over the
library is printed. With --hale, the beam unit of cases/hale_doublet.toml (free flight,
sigma = 0.2, trimmed start) is stepped through the inputs it received in the coupled
prescribed-wake run (recorded here first: trim, then the coupled FMUs in fmpy), wall and CPU
time per step; with --baseline, the same replay also runs on the sharpfmu of another tree
(e.g. main's src) in alternating subprocesses, and the bench prints the ratio and the largest
difference of the replayed states between the trees; --recording keeps the recorded inputs in
a file (replayed from there the next time). Figures, not assertions.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sharpfmu.beam.assembly import BeamSystem  # noqa: E402
from sharpfmu.beam.dynamic import NewmarkIntegrator  # noqa: E402
from sharpfmu.beam.loads import BeamLoads  # noqa: E402
from sharpfmu.beam.model import BeamModel, section_mass_matrix, section_stiffness_matrix, straight_beam  # noqa: E402
from sharpfmu.beam.state import BeamState  # noqa: E402

DT = 0.02
SIGMA = 1.0


def hale_wing(n_elem):
    """Table 4 main wing, sigma = 1: GJ = 1e4, EI = 2e4 (in-plane 4e6), m = 0.75 kg/m,
    I = 0.1 kg m; frame a at mid-span (clamped there, or the free-flight reference node)."""
    S = section_stiffness_matrix(1e9, 1e9, 1e9, 1e4 / SIGMA, 2e4 / SIGMA, 4e6 / SIGMA)
    M = section_mass_matrix(0.75, [0, 0, 0], np.diag([0.1, 0.05, 0.05]))
    half = n_elem // 2
    Rr, cr, yr, Sr, Mr = straight_beam([0, 0, 0], [0, 16, 0], half, 2, S, M, y_ref_a=(-1, 0, 0))
    Rl, cl, yl, Sl, Ml = straight_beam([0, 0, 0], [0, -16, 0], half, 2, S, M, y_ref_a=(1, 0, 0), first_node=half)
    cl[0, 0] = 0  # the left wing starts at the root node
    R0 = np.vstack([Rr, Rl[1:]])
    return BeamModel(R0, np.vstack([cr, cl]), np.vstack([yr, yl]), np.vstack([Sr, Sl]), np.vstack([Mr, Ml]),
                     clamped=(0,))


def loads_for(model):
    """Uniform upward nodal 'lift' of 1.5 times the wing weight (dead in a); the benchmark
    modulates it sinusoidally so that every step does real Newton work."""
    F = np.zeros((model.n_nodes, 6))
    F[:, 2] = 0.75 * 9.80665 * 32 / model.n_nodes * 1.5
    return F


def time_library(n_elem, free, steps):
    model = hale_wing(n_elem)
    system = BeamSystem(model, free_flight=free)
    integ = NewmarkIntegrator(system)
    st = BeamState.reference(model)
    F = loads_for(model)
    g = np.array([0.0, 0.0, -9.80665])
    loads = [BeamLoads(dead_a=F * (1 + 0.3 * np.sin(2 * np.pi * k * DT)), gravity_G=g) for k in range(steps + 1)]
    st, _ = integ.step(st, DT, loads[0])  # warm-up (numba dispatch)
    iters, t0 = 0, time.perf_counter()
    for k in range(steps):
        st, info = integ.step(st, DT, loads[k + 1])
        iters += info.iterations
    wall = (time.perf_counter() - t0) / steps
    # split of one Newton iteration
    n = 50
    t0 = time.perf_counter()
    for _ in range(n):
        system.jacobian(st.q, st.qd, st.qdd, st.frame, loads[0], 1e-4, 1e-2, 1.0)
    t_jac = (time.perf_counter() - t0) / n
    t0 = time.perf_counter()
    for _ in range(n):
        system.reduced_residual(st.q, st.qd, st.qdd, st.frame, loads[0])
    t_res = (time.perf_counter() - t0) / n
    t0 = time.perf_counter()
    for _ in range(n):
        system.linearise(st.q, st.qd, st.qdd, st.frame, loads[0], 1e-4, 1e-2, 1.0)[1].solve(np.ones(system.n_dof))
    t_lin = (time.perf_counter() - t0) / n  # residual, Jacobian, band + border LU (sharpfmu.beam.banded), a solve
    return wall, iters / steps, t_jac, t_res, t_lin, system.n_dof


def compile_time():
    """Time to import and first-call the kernels in a fresh process (cache load or compile)."""
    code = ("import time; t0 = time.perf_counter(); import sys; sys.path.insert(0, %r);"
            "from bench.bench_beam import hale_wing, time_library; time_library(16, False, 1);"
            "print(time.perf_counter() - t0)") % str(ROOT)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    return float(out.stdout.strip().splitlines()[-1]) if out.returncode == 0 else float("nan")


def time_fmu(steps):
    """Beam FMU of cases/hale_wing.toml in fmpy vs BeamSolver, same input loads."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    from sharpfmu.master.build import build_case
    from sharpfmu.master.case import load_case
    from sharpfmu.beam.solver import BeamSolver
    from sharpfmu.beam.dynamic import NewmarkSettings
    from sharpfmu.beam.static import NewtonSettings

    case_path = ROOT / "cases" / "hale_wing.toml"
    case = load_case(case_path)
    with tempfile.TemporaryDirectory() as tmp:
        fmu_path = build_case(case_path, tmp)["beam"]
        md = read_model_description(fmu_path)
        vr = {v.name: v.valueReference for v in md.modelVariables}
        n = case.structure.n_nodes
        fz = [vr[f"F_a[{i + 1},3]"] for i in range(n)]
        outs = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
        unzip = extract(fmu_path)
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier=md.coSimulation.modelIdentifier,
                        instanceName="bench")
        t0 = time.perf_counter()
        fmu.instantiate()
        t_inst = time.perf_counter() - t0
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        F = np.full(n, 0.75 * 9.80665 * 32 / n * 1.5)
        dt, t = 0.01, 0.0
        fmu.setReal(fz, list(F))
        fmu.doStep(t, dt)
        t += dt
        t0 = time.perf_counter()
        for k in range(steps):
            fmu.setReal(fz, list(F * (1 + 0.3 * np.sin(2 * np.pi * k * dt))))
            fmu.doStep(t, dt)
            fmu.getReal(outs)
            t += dt
        t_fmu = (time.perf_counter() - t0) / steps
        fmu.terminate()
        fmu.freeInstance()

        d = case.study.dynamic
        settings = NewmarkSettings(alpha=d.alpha if d else 0.0,
                                   newton=NewtonSettings(d.tolerance, d.max_iterations) if d else NewtonSettings())
        solver = BeamSolver(case.beam_model(), settings=settings)
        base = case.beam_loads(0.0)
        Fa = np.zeros((n, 6))
        Fa[:, 2] = F
        solver.start(base)
        solver.step(dt, BeamLoads(dead_a=Fa, gravity_G=base.gravity_G))
        t0 = time.perf_counter()
        for k in range(steps):
            Fa[:, 2] = F * (1 + 0.3 * np.sin(2 * np.pi * k * dt))
            loads = BeamLoads(dead_a=Fa, gravity_G=base.gravity_G)
            solver.step(dt, loads)
            solver.support_loads_a(loads)
        t_lib = (time.perf_counter() - t0) / steps
    return t_inst, t_fmu, t_lib, len(outs)


HALE_CASE = ROOT / "cases" / "hale_doublet.toml"
HALE_DT, HALE_SIGMA = 0.02, 0.2


def record_hale(steps, path):
    """Trim the HALE, run the coupled prescribed-wake doublet for ``steps`` steps in fmpy and save the
    beam FMU's document, start parameters and the inputs of every step (row 0: at initialisation)."""
    import zipfile
    from sharpfmu.master.analyses.trim import TrimProblem, trim
    from sharpfmu.master.build import build_case
    from sharpfmu.master.case import load_case
    from sharpfmu.master.cosim.start import start_values
    from sharpfmu.master.cosim.system import CoupledSystem

    case = load_case(HALE_CASE)
    trimmed = trim(TrimProblem(case, HALE_SIGMA, case.study.trim, case.study.static_aeroelastic))
    with tempfile.TemporaryDirectory() as tmp:
        fmus = {u: p for u, p in build_case(HALE_CASE, tmp).items() if u in ("uvlm", "beam", "flightdyn")}
        with zipfile.ZipFile(fmus["beam"]) as z:
            document = z.read("resources/beam.json").decode()
        values = start_values(case, fmus, trimmed, {"beam": {"sigma": HALE_SIGMA}})
        values["uvlm"]["free_wake"] = False
        with CoupledSystem(fmus, "gauss-seidel", start=values) as system:
            beam = system.units["beam"]
            names = beam.names("input")
            refs = beam.refs(names)
            start = {p: beam.get(beam.refs([n for n in beam.names("parameter") if n.startswith(p + "[")]))
                     for p in ("R_a_0", "Psi_0", "quat_0")}
            inputs = [beam.get(refs)]
            for k in range(steps):
                system.step(k * HALE_DT, HALE_DT)
                inputs.append(beam.get(refs))
    np.savez(path, document=document, names=np.array(names), inputs=np.array(inputs), **start)


def replay_hale(path, out):
    """Step the beam unit of a recording through its inputs (after one warm-up step, then from the
    start again); JSON figures on stdout, the states (steps, ...) saved to ``out``."""
    from dataclasses import replace
    from sharpfmu.beam import io as beam_io
    from sharpfmu.beam.params import BeamInputs
    from sharpfmu.beam.unit import Beam
    from sharpfmu.common import ports

    rec = np.load(path)
    with tempfile.TemporaryDirectory() as tmp:
        (Path(tmp) / "beam.json").write_text(str(rec["document"]))
        params = replace(beam_io.read(Path(tmp) / "beam.json"), sigma=HALE_SIGMA)
    n, n_eng = params.n_nodes, len(params.engines)
    names = list(rec["names"])

    def inputs(row):
        value = dict(zip(names, row))
        field = lambda base, shape: np.array([value[v] for v in ports.structured_names(base, shape)]).reshape(shape)
        return BeamInputs.at_rest(params, F_a=field("F_a", (n, 3)), M_a=field("M_a", (n, 3)),
                                  thrust=field("thrust", (n_eng,)))

    U = [inputs(row) for row in rec["inputs"]]
    beam = Beam(params, U[0], R_a_0=rec["R_a_0"].reshape(n, 3), Psi_0=rec["Psi_0"].reshape(n, 3),
                quat_0=rec["quat_0"])
    start = beam.save()
    beam.step(0.0, HALE_DT, U[1])  # warm-up (numba dispatch)
    beam.restore(start)
    states, its = [], 0
    t0, c0 = time.perf_counter(), time.process_time()
    for k in range(1, len(U)):
        o = beam.step((k - 1) * HALE_DT, HALE_DT, U[k])
        its += o.newton_iterations
        states.append(np.concatenate([o.R_a.ravel(), o.Psi.ravel(), o.v_a, o.omega_a, o.quat]))
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    np.save(out, np.array(states))
    steps = len(U) - 1
    print(json.dumps({"wall": 1e3 * wall / steps, "cpu": 1e3 * cpu / steps, "newton": its / steps, "dofs": 6 * n}))


def time_hale(steps, baseline, repeats, recording=None):
    """Record the coupled run (or take the ``recording`` file, made there if missing), replay it
    here (and on ``baseline``'s sharpfmu) ``repeats`` times alternately; prints the fastest of each."""
    with tempfile.TemporaryDirectory() as tmp:
        rec = Path(recording or Path(tmp) / "hale_inputs.npz")
        t0, where = time.perf_counter(), f"read from {rec}"
        if not rec.exists():
            record_hale(steps, rec)
            where = f"recorded in {time.perf_counter() - t0:.0f} s"
        steps = len(np.load(rec)["inputs"]) - 1
        print(f"HALE beam unit (cases/hale_doublet.toml, sigma = {HALE_SIGMA}): inputs of {steps} coupled "
              f"prescribed-wake steps {where}")
        trees = {"this tree": None} if baseline is None else {"baseline": baseline, "this tree": None}
        runs = {name: [] for name in trees}
        for _ in range(repeats):
            for name, src in trees.items():
                env = dict(os.environ)
                if src is not None:
                    env["PYTHONPATH"] = str(src)
                out = Path(tmp) / f"{name.replace(' ', '_')}.npy"
                proc = subprocess.run([sys.executable, __file__, "--replay", str(rec), str(out)], env=env,
                                      capture_output=True, text=True, cwd=ROOT)
                if proc.returncode:
                    raise RuntimeError(f"replay on {name} failed:\n{proc.stderr}")
                runs[name].append(json.loads(proc.stdout.strip().splitlines()[-1]))
        best = {name: {k: min(r[k] for r in rs) for k in ("wall", "cpu")} | {"newton": rs[0]["newton"]}
                for name, rs in runs.items()}
        for name, b in best.items():
            print(f"  {name:>9}: {b['wall']:6.2f} ms/step wall, {b['cpu']:6.2f} ms/step CPU, "
                  f"{b['newton']:.2f} Newton iterations/step (fastest of {repeats})")
        if baseline is not None:
            a, b = best["baseline"], best["this tree"]
            diff = np.abs(np.load(Path(tmp) / "baseline.npy") - np.load(Path(tmp) / "this_tree.npy")).max()
            print(f"  this tree / baseline: {b['wall'] / a['wall']:.2f} wall, {b['cpu'] / a['cpu']:.2f} CPU; largest "
                  f"difference of R_a, Psi, v_a, omega_a, quat over the run: {diff:.1e}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--fmu", action="store_true", help="also time the beam FMU in fmpy")
    ap.add_argument("--hale", action="store_true", help="only the beam unit of the coupled HALE step (replayed)")
    ap.add_argument("--hale-steps", type=int, default=100, help="coupled steps to record for --hale")
    ap.add_argument("--baseline", help="src folder of another tree to replay on as well (e.g. main's)")
    ap.add_argument("--repeats", type=int, default=3, help="alternating replays per tree for --hale")
    ap.add_argument("--recording", help="--hale: inputs file to replay (recorded there first if missing)")
    ap.add_argument("--replay", nargs=2, metavar=("RECORDING", "OUT"), help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.replay:
        return replay_hale(*a.replay)
    if a.hale:
        return time_hale(a.hale_steps, a.baseline, a.repeats, a.recording)
    print(f"numba kernels, first call in a fresh process (cache load or compile): {compile_time():.2f} s")
    print(f"HALE wing (Table 4, sigma = {SIGMA}), dt = {DT} s, {a.steps} steps, loads varying every step")
    print(f"{'elements':>8} {'mode':>7} {'DOFs':>5} {'ms/step':>8} {'Newton/step':>11} "
          f"{'jac ms':>7} {'res ms':>7} {'linearise + solve ms':>20}")
    for n_elem in (16, 32, 64):
        for free in (False, True):
            wall, its, tj, tr, tl, ndof = time_library(n_elem, free, a.steps)
            print(f"{n_elem:8d} {'free' if free else 'clamped':>7} {ndof:5d} {1e3 * wall:8.2f} {its:11.2f} "
                  f"{1e3 * tj:7.3f} {1e3 * tr:7.3f} {1e3 * tl:20.3f}")
    if a.fmu:
        t_inst, t_fmu, t_lib, n_out = time_fmu(a.steps)
        print(f"beam FMU (cases/hale_wing.toml, {n_out} Real outputs read every step): instantiate {t_inst:.2f} s, "
              f"{1e3 * t_fmu:.2f} ms/step in fmpy vs {1e3 * t_lib:.2f} ms/step library "
              f"-> overhead {1e3 * (t_fmu - t_lib):.2f} ms ({100 * (t_fmu / t_lib - 1):.0f} %)")


if __name__ == "__main__":
    main()
