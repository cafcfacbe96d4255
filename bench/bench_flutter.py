"""Wall time of one Goland flutter search (cases/goland_flutter.toml: 32 elements, M = 16,
N = 32, 160 wake rows, rho = 1.020 kg/m^3, alpha = 0.01 deg, about the undeformed wing) and
where it goes: steady reference, LinearUVLM, LinearBeam, coupling, eigenvalues per speed;
the state-vector size. For comparison (issue 5): SHARPy 2.4 on this machine, the same
lattice with a Krylov reduced model, 20.6 s to 165.8 m/s.

    python bench/bench_flutter.py                 # speeds 150, 190 m/s, then Brent to 0.1 %
"""
import argparse
import time

import numpy as np

from fmus.beam.assembly import BeamSystem
from fmus.beam.linear import LinearBeam
from fmus.uvlm.linear import LinearUVLM
from master.aeroelastic import uvlm_inputs
from master.case import load_case
from master.linear.build import clamped_reference, flight_params
from master.linear.flutter import flutter_search, modes
from master.linear.system import AeroelasticSystem

CASE = "cases/goland_flutter.toml"


def timed_model(case, times):
    """V -> AeroelasticSystem, adding the wall time of each part to ``times``."""
    def add(key, t0):
        times[key] = times.get(key, 0.0) + time.perf_counter() - t0

    def at(V):
        s = case.study.flutter
        t0 = time.perf_counter()
        params, dt = flight_params(case, V, s.rho, s.alpha)
        state, loads = clamped_reference(case, params, dt)
        add("steady reference", t0)
        t0 = time.perf_counter()
        aero = LinearUVLM(params, uvlm_inputs(params, state, np.zeros(0)), dt)
        add("LinearUVLM", t0)
        t0 = time.perf_counter()
        beam = LinearBeam(BeamSystem(case.beam_model()), state, loads, dt)
        add("LinearBeam", t0)
        t0 = time.perf_counter()
        system = AeroelasticSystem(beam, aero)
        add("coupling", t0)
        return system
    return at


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--speeds", type=float, nargs="+", default=[150.0, 190.0], help="sweep speeds [m/s]")
    args = p.parse_args()
    case = load_case(CASE)
    modes(timed_model(case, {})(150.0))  # numba and BLAS warm-up, not timed
    times = {}
    model = timed_model(case, times)
    n_eigs = [0]

    def counted(V):
        n_eigs[0] += 1
        return model(V)

    t0 = time.perf_counter()
    s = case.study.flutter
    r = flutter_search(counted, args.speeds, s.modes, s.omega_min, s.omega_max, 1e-3)
    wall = time.perf_counter() - t0
    times["eigenvalues"] = wall - sum(times.values())
    system = model(r.V_f)
    print(f"Goland flutter: V_f = {r.V_f:.2f} m/s, omega_f = {r.omega_f:.2f} rad/s in {wall:.2f} s wall "
          f"({n_eigs[0]} speeds: {', '.join(f'{v:.2f}' for v in r.speeds + r.refinement)})")
    print(f"states: {system.n_states} ({system.n_S} beam, {system.aero.n_b} bound, {system.aero.n_w} wake, "
          f"{system.n_A - system.aero.n_b - system.aero.n_w} dGamma/dt + BDF2 history)")
    print("where the time goes: " + ", ".join(f"{k} {v:.2f} s ({100 * v / wall:.0f} %)" for k, v in times.items()))
    print(f"SHARPy 2.4 (issue 5, same lattice): 20.6 s to 165.8 m/s; ratio {20.6 / wall:.2f}")


if __name__ == "__main__":
    main()
