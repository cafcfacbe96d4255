"""UVLM benchmark: per-step time and memory vs panels and wake rows, kernel rate, and a
side-by-side run of Ptera Software on the same case. Prints figures, asserts nothing.

Reference case (the issue's): flat rectangular wing, chord 1 m, span 8 m (AR 8),
8 chordwise x 32 spanwise uniform panels, V = 10 m/s, alpha = 5 deg, rho = 1.225,
dt = c/(M V) = 0.0125 s, 200 steps with a growing prescribed wake (200 rows kept).
Ptera Software is set up with the same numbers: its defaults are V = 10, alpha = 5 deg,
and its automatic delta_time gives wake rings as long as the trailing-edge rings,
i.e. the same c/(M V); chordwise spacing is forced to uniform (its default is cosine).

Run: python bench/bench_uvlm.py [--no-ptera]
"""
import os
import pickle
import subprocess
import sys
import tempfile
import time
import tracemalloc

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
from sharpfmu.uvlm import UVLM, UVLMInputs, UVLMParams, rectangular_surface, span_stations  # noqa: E402
from sharpfmu.uvlm import kernels  # noqa: E402

CHORD, SPAN, V, ALPHA = 1.0, 8.0, 10.0, np.radians(5.0)


def wing_params(M, N, wake_rows, free_wake=False, load_form="kutta_joukowski"):
    R0 = np.zeros((N + 1, 3))
    R0[:, 1] = span_stations(SPAN, N)
    surface = rectangular_surface("wing", np.arange(N + 1), CHORD, M, elastic_axis=0.0)
    return UVLMParams(surfaces=(surface,), R0_a=R0, V_inf=V, alpha=ALPHA, wake_rows=wake_rows,
                      free_wake=free_wake, core_radius=0.02 if free_wake else 1e-4, load_form=load_form)


def run_sharpfmu(M, N, n_steps, wake_rows, free_wake=False, repeats=2, load_form="kutta_joukowski"):
    """(s/step excluding the first, first-step s, final CL, state bytes, peak MiB).

    The machine is shared, so the time per step is the best of ``repeats`` runs.
    """
    params = wing_params(M, N, wake_rows, free_wake, load_form)
    inputs = UVLMInputs.at_rest(params)
    dt = CHORD / (M * V)
    per_step = np.inf
    for _ in range(repeats):
        model = UVLM(params, inputs)
        t0 = time.perf_counter()
        out = model.step(0.0, dt, inputs)
        first = time.perf_counter() - t0
        t0 = time.perf_counter()
        for k in range(1, n_steps):
            out = model.step(k * dt, dt, inputs)
        per_step = min(per_step, (time.perf_counter() - t0) / (n_steps - 1))
    tracemalloc.start()  # peak Python allocation of one more step (traced apart: tracing slows Python)
    model.step(n_steps * dt, dt, inputs)
    peak = tracemalloc.get_traced_memory()[1] / 2 ** 20
    tracemalloc.stop()
    return per_step, first, out.CL[0], len(pickle.dumps(model.state)), peak


def kernel_rate(n_targets=256, rows=200, N=32):
    """Segment evaluations per second of the wake kernel on the case's wake geometry."""
    x = np.arange(rows + 1)[:, None] * CHORD / 8 + CHORD
    y = span_stations(SPAN, N)[None, :]
    X = np.stack(np.broadcast_arrays(x, y, 0.0 * x), axis=-1)
    span, chord = kernels.grid_segments(X, np.ones((rows, N)))
    A, B, G = kernels.concat_segments([span, chord])
    P = np.random.default_rng(0).random((n_targets, 3)) * [1, SPAN, 0.1] - [0, SPAN / 2, 0]
    kernels.induced_velocity(P, A, B, G, 1e-4)
    best = np.inf
    for _ in range(20):
        t0 = time.perf_counter()
        kernels.induced_velocity(P, A, B, G, 1e-4)
        best = min(best, time.perf_counter() - t0)
    return n_targets * G.size / best, G.size


def time_breakdown(M=8, N=32, n_steps=200):
    """Fractions of the step time per part (cProfile, cumulative), 8x32 prescribed case."""
    import cProfile
    import pstats
    params = wing_params(M, N, n_steps)
    inputs = UVLMInputs.at_rest(params)
    model = UVLM(params, inputs)
    dt = CHORD / (M * V)
    model.step(0.0, dt, inputs)
    profile = cProfile.Profile()
    profile.enable()
    for k in range(1, n_steps):
        model.step(k * dt, dt, inputs)
    profile.disable()
    stats = pstats.Stats(profile).stats
    total = sum(v[3] for k, v in stats.items() if k[2] == "step")
    parts = {"Biot-Savart kernel": "_velocity_from_segments", "segment lists": "grid_segments",
             "lattice geometry (Eqs. 33-34)": "surface_geometry", "loads": "kutta_joukowski_forces",
             "nodal mapping (Eq. 36)": "panel_loads_to_nodes", "LU solve": "lu_solve",
             "input validation": "validated", "state copy": "deepcopy"}
    return {name: sum(v[3] for k, v in stats.items() if k[2] in (fn, fn + "_serial")) / total
            for name, fn in parts.items()}


def cold_compile_seconds():
    """Numba compile time of the kernels in a fresh process with an empty cache."""
    code = ("import time; t=time.perf_counter(); import numpy as np; from sharpfmu.uvlm import kernels as k;"
            "P=np.zeros((2,3)); A=np.zeros((1,3)); B=np.ones((1,3));"
            "k.induced_velocity(P+0.5,A,B,[1.0],1e-4); k.normal_influence_matrix(P+0.5,P,A,B,[0],1,1e-4);"
            "print(time.perf_counter()-t)")
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache, PYTHONPATH=os.path.join(os.path.dirname(__file__), ".."))
        cold = float(subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                                    check=True).stdout)
        warm = float(subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                                    check=True).stdout)
    return cold, warm


def ptera_airplane(M=8, N=32):
    """The reference wing in Ptera Software: symmetric, N/2 uniform panels per side, M uniform chordwise."""
    import logging

    import pterasoftware as ps
    logging.disable(logging.WARNING)
    sections = [ps.geometry.wing_cross_section.WingCrossSection(
        airfoil=ps.geometry.airfoil.Airfoil(name="naca0012"), num_spanwise_panels=n, chord=CHORD,
        Lp_Wcsp_Lpp=(0, y, 0), spanwise_spacing=sp, control_surface_symmetry_type="symmetric")
        for n, y, sp in ((N // 2, 0.0, "uniform"), (None, SPAN / 2, None))]
    wing = ps.geometry.wing.Wing(wing_cross_sections=sections, symmetric=True, symmetryNormal_G=(0, 1, 0),
                                 symmetryPoint_G_Cg=(0, 0, 0), num_chordwise_panels=M,
                                 chordwise_spacing="uniform")
    return ps.geometry.airplane.Airplane(wings=[wing])


def ptera_operating_point():
    import pterasoftware as ps
    return ps.operating_point.OperatingPoint(rho=1.225, vCg__E=V, alpha=5.0)


def run_ptera_steady():
    """Ptera Software steady ring VLM CL on the reference wing."""
    import pterasoftware as ps
    problem = ps.problems.SteadyProblem(airplanes=[ptera_airplane()], operating_point=ptera_operating_point())
    solver = ps.steady_ring_vortex_lattice_method.SteadyRingVortexLatticeMethodSolver(steady_problem=problem)
    solver.run()
    return -float(solver.airplanes[0].forceCoefficients_W[2])


def run_ptera(n_steps=200, delta_time=CHORD / (8 * V)):
    """Ptera Software 5 UnsteadyRingVortexLatticeMethodSolver on the same wing: (s/step, CL, dt)."""
    import pterasoftware as ps
    airplane = ptera_airplane()
    wing_movement = ps.movements.wing_movement.WingMovement(
        base_wing=airplane.wings[0], wing_cross_section_movements=[
            ps.movements.wing_cross_section_movement.WingCrossSectionMovement(base_wing_cross_section=x)
            for x in airplane.wings[0].wing_cross_sections])
    movement = ps.movements.movement.Movement(
        airplane_movements=[ps.movements.airplane_movement.AirplaneMovement(
            base_airplane=airplane, wing_movements=[wing_movement])],
        operating_point_movement=ps.movements.operating_point_movement.OperatingPointMovement(
            base_operating_point=ptera_operating_point()),
        delta_time=delta_time, num_steps=n_steps)
    problem = ps.problems.UnsteadyProblem(movement=movement)
    solver = ps.unsteady_ring_vortex_lattice_method.UnsteadyRingVortexLatticeMethodSolver(unsteady_problem=problem)
    t0 = time.perf_counter()
    solver.run(prescribed_wake=True, calculate_streamlines=False, show_progress=False)
    per_step = (time.perf_counter() - t0) / n_steps
    return per_step, -float(problem.finalForceCoefficients_W[0][2]), movement.delta_time


def main():
    import numba
    print(f"numba {numba.__version__}, threads {numba.get_num_threads()}")
    cold, warm = cold_compile_seconds()
    print(f"numba kernels: cold compile {cold:.2f} s, cached load {warm:.2f} s (fresh process, incl. imports)")
    rate, n_seg = kernel_rate()
    print(f"wake kernel (best of 20): {rate:.3g} segment evaluations/s (256 targets x {n_seg} segments); "
          f"issue's plain-kernel reference 2.6e8/s -> {rate / 2.6e8:.0%}")

    print("\nprescribed wake, 200 steps (wake grows to 200 rows), dt = c/(M V):")
    print(" panels  MxN     s/step   first step s   CL_end    state KiB  peak MiB/step")
    results = {}
    for M, N in ((4, 16), (8, 32), (16, 64)):
        r = run_sharpfmu(M, N, 200, 200)
        results[(M, N)] = r
        print(f" {M * N:6d}  {M}x{N:<4d} {r[0]:9.4f}   {r[1]:9.3f}    {r[2]:.5f}  {r[3] / 1024:9.0f}  {r[4]:8.2f}")
    print("\n8x32 prescribed, wake rows kept (truncation) vs s/step over 300 steps:")
    for rows in (25, 50, 100, 200):
        r = run_sharpfmu(8, 32, 300, rows)
        print(f"  rows {rows:4d}: {r[0]:.4f} s/step, CL {r[2]:.5f}, state {r[3] / 1024:.0f} KiB")
    print("\nload forms (docs/uvlm.md, Loads), 8x32 prescribed, 200 steps, alternating runs:")
    best = {}
    for _ in range(2):
        for form in ("kutta_joukowski", "pressure"):
            r = run_sharpfmu(8, 32, 200, 200, load_form=form, repeats=1)
            best[form] = min(best.get(form, (np.inf,)), r, key=lambda x: x[0])
    for form, r in best.items():
        print(f"  {form:16s} {r[0] * 1e3:.2f} ms/step, CL(200) {r[2]:.5f}")
    print(f"  ratio kutta_joukowski / pressure: {best['kutta_joukowski'][0] / best['pressure'][0]:.2f}")
    print("\nfree wake (Eq. 5), wake rows = steps:")
    for M, N, steps in ((4, 16, 60), (8, 32, 60)):
        r = run_sharpfmu(M, N, steps, steps, free_wake=True)
        print(f"  {M}x{N}, {steps} steps: {r[0]:.4f} s/step (mean), CL {r[2]:.5f}")

    print("\nwhere the time goes (8x32, 200 steps, cProfile):")
    for name, fraction in time_breakdown().items():
        print(f"  {name:30s} {fraction:6.1%}")

    steady_params = wing_params(8, 32, 200)
    inputs = UVLMInputs.at_rest(steady_params)
    CL_steady = UVLM(steady_params, inputs).solve_steady(inputs, CHORD / (8 * V)).CL[0]
    ours = results[(8, 32)]
    print(f"\n8x32 case: sharpfmu {ours[0] * 1e3:.2f} ms/step, CL(200) {ours[2]:.5f}, "
          f"steady ring-vortex CL {CL_steady:.5f} (diff {ours[2] / CL_steady - 1:+.2%})")
    if "--no-ptera" not in sys.argv:
        pt_steady = run_ptera_steady()
        pt_step, pt_CL, pt_dt = run_ptera()
        print(f"pterasoftware: {pt_step * 1e3:.1f} ms/step, CL(200) {pt_CL:.5f}, dt {pt_dt:.5f} s; "
              f"its steady ring VLM CL {pt_steady:.5f}")
        print(f"sharpfmu CL(200) vs pterasoftware steady ring VLM: {ours[2] / pt_steady - 1:+.2%}")
        print(f"ratio pterasoftware/sharpfmu time per step: {pt_step / ours[0]:.1f}x; "
              f"CL difference {ours[2] - pt_CL:+.5f} ({ours[2] / pt_CL - 1:+.2%})")


if __name__ == "__main__":
    main()
