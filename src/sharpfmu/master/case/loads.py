"""Applied loads: ``[[loads]]`` nodal forces/moments and ``[gravity]`` -> sharpfmu.beam.loads objects."""
import numpy as np

from sharpfmu.beam.loads import LOAD_FRAMES, Gravity, NodalLoad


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
    """``[gravity]`` -> Gravity (``enabled``, ``g`` [m/s^2] in G)."""
    t = root.table("gravity", {})
    g = Gravity(enabled=t.boolean("enabled", False), g_G=t.array("g", (3,), [0.0, 0.0, -9.80665]))
    t.done()
    return g
