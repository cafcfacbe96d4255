"""Engines ``[[engines]]``: propellers as point forces rigidly linked to the structure ->
sharpfmu.beam.loads.Engine.

``direction`` (normalised here) and ``offset`` [m] are in the triad of the engine's node (a
axes in the reference configuration); ``thrust`` [N] is the nominal (trim) value; the beam
FMU takes the thrust of each engine as an input.
"""
import numpy as np

from sharpfmu.beam.loads import Engine


def parse_engine(t, structure):
    """One ``[[engines]]`` table -> Engine."""
    d = t.array("direction", (3,), [-1.0, 0.0, 0.0])
    norm = np.linalg.norm(d)
    if norm == 0:
        raise t.error("direction", "must not be the zero vector")
    thrust = t.real("thrust", 0.0, unit="N")
    engine = Engine(name=t.string("name"), node=structure.node(t.raw("node"), t.key("node")),
                    direction=d / norm, offset=t.array("offset", (3,), [0.0, 0.0, 0.0]), thrust=thrust)
    t.done()
    return engine
