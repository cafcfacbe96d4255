"""Coarse variants of the shipped cases for fast tests (case-file text merged over the shipped file)."""
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

# hale.toml with 4 elements per wing side and 10 wake rows: the free-flying HALE's three lattices
# (wing, tail, fin) and rigid-body states in a few hundred states; its steady solutions (trims) take
# the semi-infinite wake: 10 rows of 0.5 m behind a 32 m span lift too little to trim (elevator
# beyond 30 deg with the finite steady wake of those rows)
COARSE_HALE = f'''[case]
base = "{(ROOT / "cases" / "hale.toml").as_posix()}"
name = "coarse_hale"
[beams.right_wing]
n_elem = 4
points = {{ engine = 0.25 }}
[beams.left_wing]
n_elem = 4
points = {{ engine = 0.25 }}
[beams.fuselage]
n_elem = 2
[beams.fin]
n_elem = 1
[beams.right_tail]
n_elem = 1
[beams.left_tail]
n_elem = 1
[aero]
wake_rows = 10
steady_wake = "semi_infinite"
'''

# the coarse HALE's half model (cases/hale_half.toml, the plane y_a = 0 mirroring it): equal to
# COARSE_HALE in symmetric flight, at half the unknowns
COARSE_HALF_HALE = f'''[case]
base = "{(ROOT / "cases" / "hale_half.toml").as_posix()}"
name = "coarse_hale_half"
[beams.right_wing]
n_elem = 4
points = {{ engine = 0.25 }}
[beams.fuselage]
n_elem = 2
[beams.fin]
n_elem = 1
[beams.right_tail]
n_elem = 1
[aero]
wake_rows = 10
steady_wake = "semi_infinite"
'''
