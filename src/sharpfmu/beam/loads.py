"""Applied loads on the beam (Eqs. 21-24): nodal dead/follower loads and gravity."""
from dataclasses import dataclass, field, replace

import numpy as np


def _zeros6():
    return np.zeros((0, 6))


@dataclass(frozen=True)
class BeamLoads:
    """External loads at a time instant; every array is (n_nodes, 6) = force [N], moment [N m].

    ``dead_a``: fixed in frame a (e.g. aerodynamic loads of the current step);
    ``dead_G``: fixed in the inertial frame G (turned into a with C^{aG});
    ``follower_B``: fixed in the node triad B, rotating with the section;
    ``gravity_G``: gravitational acceleration in G [m/s^2], applied to the element
    mass (with its cg offset) and to the lumped masses. Empty arrays mean no load.
    """
    dead_a: np.ndarray = field(default_factory=_zeros6)
    dead_G: np.ndarray = field(default_factory=_zeros6)
    follower_B: np.ndarray = field(default_factory=_zeros6)
    gravity_G: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self):
        for name in ("dead_a", "dead_G", "follower_B"):
            arr = np.asarray(getattr(self, name), dtype=float)
            if arr.size == 0:
                arr = np.zeros((0, 6))
            if arr.ndim != 2 or arr.shape[1] != 6:
                raise ValueError(f"{name}: expected shape (n_nodes, 6), got {arr.shape}")
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"{name}: contains NaN or inf")
            object.__setattr__(self, name, arr)
        g = np.asarray(self.gravity_G, dtype=float)
        if g.shape != (3,) or not np.all(np.isfinite(g)):
            raise ValueError(f"gravity_G: expected 3 finite values, got {g}")
        object.__setattr__(self, "gravity_G", g)

    def check_nodes(self, n_nodes):
        """Raise if a nodal load array does not have one row per node."""
        for name in ("dead_a", "dead_G", "follower_B"):
            rows = getattr(self, name).shape[0]
            if rows not in (0, n_nodes):
                raise ValueError(f"{name}: has {rows} rows, the model has {n_nodes} nodes")

    def scaled(self, factor):
        """Loads multiplied by ``factor`` (load stepping); gravity included."""
        return replace(self, dead_a=self.dead_a * factor, dead_G=self.dead_G * factor,
                       follower_B=self.follower_B * factor, gravity_G=self.gravity_G * factor)

    def nodal(self, name, n_nodes):
        """The (n_nodes, 6) array ``name``, zeros when not given."""
        arr = getattr(self, name)
        return arr if arr.shape[0] else np.zeros((n_nodes, 6))
