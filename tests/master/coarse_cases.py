"""Coarse variants of the shipped cases for fast tests (case-file text merged over the shipped file)."""
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _coarse_hale(base, name, sides):
    """Case text over cases/``base``: 4 elements per wing, 2 on the fuselage, 1 on the fin and each tail
    side (of ``sides``), 10 rows of semi-infinite steady wake."""
    wings = "".join(f"[beams.{side}_wing]\nn_elem = 4\npoints = {{ engine = 0.25 }}\n" for side in sides)
    tails = "".join(f"[beams.{side}_tail]\nn_elem = 1\n" for side in sides)
    return (f'[case]\nbase = "{(ROOT / "cases" / base).as_posix()}"\nname = "{name}"\n{wings}'
            f'[beams.fuselage]\nn_elem = 2\n[beams.fin]\nn_elem = 1\n{tails}'
            '[aero]\nwake_rows = 10\nsteady_wake = "semi_infinite"\n')


# hale.toml with 4 elements per wing side and 10 wake rows: the free-flying HALE's three lattices
# (wing, tail, fin) and rigid-body states in a few hundred states; its steady solutions (trims) take
# the semi-infinite wake: 10 rows of 0.5 m behind a 32 m span lift too little to trim (elevator
# beyond 30 deg with the finite steady wake of those rows)
COARSE_HALE = _coarse_hale("hale.toml", "coarse_hale", ("right", "left"))

# the coarse HALE's half model (cases/hale_half.toml, the plane y_a = 0 mirroring it): equal to
# COARSE_HALE in symmetric flight, at half the unknowns
COARSE_HALF_HALE = _coarse_hale("hale_half.toml", "coarse_hale_half", ("right",))
