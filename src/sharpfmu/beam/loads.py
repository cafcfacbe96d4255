"""Applied loads on the beam (Eqs. 21-24): nodal dead/follower loads, gravity and engines.

``BeamLoads`` is the load state of one instant that the solvers take. A case's loads are
``NodalLoad``s scaled by load histories (sharpfmu.beam.histories), ``Gravity`` and ``Engine``s
(follower thrust); ``assemble_loads`` and ``engine_loads`` turn them into BeamLoads arrays.
Bad values raise ValueError naming the field.
"""
from dataclasses import dataclass, field, replace

import numpy as np

from sharpfmu.common.validation import finite_array, finite_number, flag, index

# load frame -> BeamLoads field: dead in a, dead in G, follower in B (the node triad)
LOAD_FRAMES = {"a": "dead_a", "G": "dead_G", "B": "follower_B"}


def _zeros6():
    return np.zeros((0, 6))


@dataclass(frozen=True)
class BeamLoads:
    """External loads at a time instant; every array is (n_nodes, 6) = force [N], moment [N m].

    ``dead_a``: fixed in frame a (e.g. aerodynamic loads of the current step);
    ``dead_G``: fixed in the inertial frame G (turned into a with C^{aG});
    ``follower_B``: fixed in the node triad B, rotating with the section; its components are
    along the a axes of the undeformed structure (the node triad there), not along the
    cross-section axes: a load given in those is ``C_sec`` times it
    (sharpfmu.beam.element.node_section_frame);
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


@dataclass(frozen=True)
class NodalLoad:
    """Force [N] and moment [N m] (``values`` = (Fx, Fy, Fz, Mx, My, Mz)) at ``node`` in
    ``frame`` ("a": dead in a, "G": dead in G, "B": follower in the node triad), scaled in
    time by the history named ``history``."""
    node: int
    frame: str
    values: np.ndarray
    history: str = "constant"

    def __post_init__(self):
        object.__setattr__(self, "node", index("node", self.node))
        if self.frame not in LOAD_FRAMES:
            raise ValueError(f"frame: must be one of {', '.join(map(repr, LOAD_FRAMES))}, got {self.frame!r}")
        object.__setattr__(self, "values", finite_array("values", self.values, (6,)))
        if not isinstance(self.history, str):
            raise ValueError(f"history: expected a history name, got {self.history!r}")


@dataclass(frozen=True)
class Gravity:
    """Gravitational acceleration ``g_G`` [m/s^2] in G, applied when ``enabled``."""
    enabled: bool = False
    g_G: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, -9.80665]))

    def __post_init__(self):
        object.__setattr__(self, "enabled", flag("enabled", self.enabled))
        object.__setattr__(self, "g_G", finite_array("g_G", self.g_G, (3,)))


@dataclass(frozen=True)
class Engine:
    """A propeller rigidly linked to ``node``: thrust T [N] along the unit vector ``direction``
    at ``offset`` [m] from the node, both in the node triad (a axes in the reference
    configuration), i.e. a follower force ``T d`` and moment ``offset x T d`` at the node (the
    HALE's propellers, Sec. V.C); ``thrust``: the nominal (trim) value."""
    name: str
    node: int
    direction: np.ndarray
    offset: np.ndarray
    thrust: float

    def __post_init__(self):
        object.__setattr__(self, "node", index("node", self.node))
        d = finite_array("direction", self.direction, (3,))
        if abs(np.linalg.norm(d) - 1.0) > 1e-12:
            raise ValueError(f"direction: must be a unit vector, got {d.tolist()}")
        object.__setattr__(self, "direction", d)
        object.__setattr__(self, "offset", finite_array("offset", self.offset, (3,)))
        finite_number("thrust", self.thrust)
        object.__setattr__(self, "_unit_load", np.concatenate([d, np.cross(self.offset, d)]))

    def follower_load(self, thrust):
        """Force and moment (6,) in the node triad for a thrust [N]: ``T (d, offset x d)``."""
        return thrust * self._unit_load


def assemble_loads(loads, gravity, histories, n_nodes, t=None):
    """BeamLoads at time ``t`` [s] of NodalLoads ``loads`` (each times the factor of its history in
    ``histories`` {name: history}; ``t=None``: full loads) and Gravity ``gravity`` (if enabled)."""
    arrays = {name: np.zeros((n_nodes, 6)) for name in LOAD_FRAMES.values()}
    for load in loads:
        scale = 1.0 if t is None else float(histories[load.history].factor(t))
        arrays[LOAD_FRAMES[load.frame]][load.node] += scale * load.values
    g = gravity.g_G if gravity.enabled else np.zeros(3)
    return BeamLoads(gravity_G=g, **arrays)


def engine_loads(engines, thrust, n_nodes):
    """Follower force/moment (n_nodes, 6) of ``engines`` for ``thrust`` [N] per engine."""
    if len(thrust) != len(engines):
        raise ValueError(f"thrust: {len(thrust)} values for {len(engines)} engines")
    out = np.zeros((n_nodes, 6))
    for engine, T in zip(engines, thrust):
        out[engine.node] += engine.follower_load(T)
    return out
