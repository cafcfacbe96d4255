"""Engines ``[[engines]]``: propellers as point forces rigidly linked to the structure.

Each engine pushes with its thrust T [N] along ``direction`` (a unit vector in the triad of
its node, i.e. in a axes in the reference configuration) at ``offset`` [m] from the node
(same axes): a follower force ``T d`` and moment ``offset x T d`` at the node (the
propellers of the paper's HALE model, Sec. V.C). ``thrust`` is the nominal (trim) value;
the beam FMU takes the thrust of each engine as an input.
"""
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Engine:
    name: str
    node: int
    direction: np.ndarray
    offset: np.ndarray
    thrust: float

    def follower_load(self, thrust):
        """Force and moment (6,) in the node triad for a thrust [N]."""
        F = thrust * self.direction
        return np.concatenate([F, np.cross(self.offset, F)])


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
