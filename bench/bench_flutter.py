"""Wall time of one Goland flutter search (cases/goland_flutter.toml: 32 elements, M = 16,
N = 32, 160 wake rows, rho = 1.020 kg/m^3, alpha = 0.01 deg, about the undeformed wing) and
where it goes: the models (the first builds the LinearUVLM) and the eigenvalues;
the state-vector size (one LinearUVLM for all speeds: LinearUVLM.at_flight). For comparison (issue 5): SHARPy 2.4 on this machine, the same
lattice with a Krylov reduced model, 20.6 s to 165.8 m/s.

    python bench/bench_flutter.py                 # speeds 150, 190 m/s, then Brent to 0.1 %
"""
import argparse
import time

import numpy as np

from master.case import load_case
from master.linear.build import undeformed_model_at
from master.linear.flutter import flutter_search, modes

CASE = "cases/goland_flutter.toml"


def timed_model(case, times):
    """V -> AeroelasticSystem (master.linear.build.undeformed_model_at: one LinearUVLM, moved from
    speed to speed), adding the wall time of each model to ``times``."""
    s = case.study.flutter
    model = undeformed_model_at(case, s.rho, s.alpha)

    def at(V):
        key = "other models (LinearUVLM moved, LinearBeam, coupling)" if times else "first model (LinearUVLM built)"
        t0 = time.perf_counter()
        system = model(V)
        times[key] = times.get(key, 0.0) + time.perf_counter() - t0
        return system
    return at


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--speeds", type=float, nargs="+", default=[150.0, 190.0], help="sweep speeds [m/s]")
    args = p.parse_args()
    case = load_case(CASE)
    modes(timed_model(case, {})(150.0))  # numba and BLAS warm-up, not timed (nor its LinearUVLM)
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
    system = timed_model(case, {})(r.V_f)
    print(f"Goland flutter: V_f = {r.V_f:.2f} m/s, omega_f = {r.omega_f:.2f} rad/s in {wall:.2f} s wall "
          f"({n_eigs[0]} speeds: {', '.join(f'{v:.2f}' for v in r.speeds + r.refinement)})")
    print(f"states: {system.n_states} ({system.n_S} beam, {system.aero.n_b} bound, {system.aero.n_w} wake, "
          f"{system.n_A - system.aero.n_b - system.aero.n_w} dGamma/dt + BDF2 history)")
    print("where the time goes: " + ", ".join(f"{k} {v:.2f} s ({100 * v / wall:.0f} %)" for k, v in times.items()))
    print(f"SHARPy 2.4 (issue 5, same lattice): 20.6 s to 165.8 m/s; ratio {20.6 / wall:.2f}")


if __name__ == "__main__":
    main()
