"""Applied loads: ``[[loads]]`` nodal forces/moments and ``[gravity]``."""
from dataclasses import dataclass

import numpy as np

from sharpfmu.beam.loads import BeamLoads

# load frame -> BeamLoads field: dead in a, dead in G, follower in B (the node triad)
LOAD_FRAMES = {"a": "dead_a", "G": "dead_G", "B": "follower_B"}


@dataclass(frozen=True)
class NodalLoad:
    """Force [N] and moment [N m] (``values`` = (Fx, Fy, Fz, Mx, My, Mz)) at ``node`` in
    ``frame``, scaled in time by the history named ``history``."""
    node: int
    frame: str
    values: np.ndarray
    history: str


@dataclass(frozen=True)
class Gravity:
    """Gravitational acceleration ``g_G`` [m/s^2] in G, applied when ``enabled``."""
    enabled: bool
    g_G: np.ndarray


def parse_load(t, structure, histories):
    """One ``[[loads]]`` table -> NodalLoad."""
    node = structure.node(t.raw("node"), t.key("node"))
    frame = t.string("frame", choices=tuple(LOAD_FRAMES))
    values = np.concatenate([t.array("force", (3,), [0.0, 0.0, 0.0]), t.array("moment", (3,), [0.0, 0.0, 0.0])])
    history = t.string("history", "constant")
    if history not in histories:
        raise t.error("history", f"unknown history '{history}' (histories: {sorted(histories)})")
    t.done()
    return NodalLoad(node=node, frame=frame, values=values, history=history)


def parse_gravity(root):
    t = root.table("gravity", {})
    g = Gravity(enabled=t.boolean("enabled", False), g_G=t.array("g", (3,), [0.0, 0.0, -9.80665]))
    t.done()
    return g


def assemble_loads(loads, gravity, histories, n_nodes, t=None):
    """BeamLoads at time ``t`` [s] (each load times its history factor); ``t=None``: full loads."""
    arrays = {field: np.zeros((n_nodes, 6)) for field in LOAD_FRAMES.values()}
    for load in loads:
        scale = 1.0 if t is None else float(histories[load.history].factor(t))
        arrays[LOAD_FRAMES[load.frame]][load.node] += scale * load.values
    g = gravity.g_G if gravity.enabled else np.zeros(3)
    return BeamLoads(gravity_G=g, **arrays)
