"""Convergence of the Goland flutter point (cases/goland_flutter.toml) with the chordwise
panels M, the wake length (rows, in chords = rows / M) and the beam elements N (= spanwise
panels), one at a time from the reference lattice (M = 16, 160 rows, N = 32).

    python bench/goland_convergence.py      # about 5 min on this 2-core machine
"""
import tempfile
import time
from pathlib import Path

from sharpfmu.master.case import load_case
from sharpfmu.master.analyses.linear.flutter import flutter_search
from sharpfmu.master.studies.flutter import model_at

ROOT = Path(__file__).resolve().parents[1]
VARIANTS = [dict(M=16, rows=160, N=32), dict(M=8, rows=80, N=32), dict(M=4, rows=40, N=32),
            dict(M=16, rows=80, N=32), dict(M=16, rows=320, N=32), dict(M=16, rows=160, N=16)]


def case_text(M, rows, N):
    return (f'[case]\nbase = "{(ROOT / "cases" / "goland_flutter.toml").as_posix()}"\n[beams.wing]\nn_elem = {N}\n'
            f'[[surfaces]]\nname = "wing"\nbeam = "wing"\nchord = 1.8288\nelastic_axis = 0.33\n'
            f'leading_edge = [-1.0, 0.0, 0.0]\nM = {M}\n[aero]\nwake_rows = {rows}\n')


def main():
    with tempfile.TemporaryDirectory() as tmp:
        for v in VARIANTS:
            path = Path(tmp) / "goland.toml"
            path.write_text(case_text(**v))
            case = load_case(path)
            s = case.study.flutter
            t0 = time.perf_counter()
            r = flutter_search(model_at(case, s), [150.0, 190.0], s.modes, s.omega_min, s.omega_max, 1e-3)
            print(f"M = {v['M']:2d}, wake {v['rows']:3d} rows ({v['rows'] / v['M']:.0f} chords), N = {v['N']}: "
                  f"V_f = {r.V_f:.2f} m/s, omega_f = {r.omega_f:.2f} rad/s ({time.perf_counter() - t0:.1f} s)",
                  flush=True)


if __name__ == "__main__":
    main()
