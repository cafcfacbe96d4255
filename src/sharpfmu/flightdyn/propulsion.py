"""Propulsion: thrust per propeller (trim + schedule) and, for a rigid vehicle, its loads on frame a.

Engine k pushes with thrust T_k along the unit vector ``direction_a[k]`` at ``position_a[k]``
(a axes, from the origin of a; the [[engines]] of a case: node position + offset). In the
flexible mode the thrust goes to the beam FMU as follower forces; in the rigid mode the
engines are fixed to the rigid body and give ``F_a = sum T_k d_k``, ``M_a = sum r_k x T_k d_k``.
"""
from dataclasses import dataclass

import numpy as np

from sharpfmu.flightdyn.schedules import Commands


@dataclass(frozen=True)
class Propulsion:
    """Thrust commands (N) and engine geometry in a: position_a, direction_a (k, 3)."""
    thrust: Commands
    position_a: np.ndarray
    direction_a: np.ndarray

    def __post_init__(self):
        k = self.thrust.trim.shape[0]
        for name in ("position_a", "direction_a"):
            arr = np.asarray(getattr(self, name), dtype=float).reshape(-1, 3) if k else np.zeros((0, 3))
            if arr.shape != (k, 3) or not np.all(np.isfinite(arr)):
                raise ValueError(f"Propulsion.{name}: expected finite (k, 3) with k = {k} engines")
            object.__setattr__(self, name, arr)
        norm = np.linalg.norm(self.direction_a, axis=1)
        if np.any(norm == 0):
            raise ValueError(f"Propulsion.direction_a: engine {int(np.argmin(norm))} has a zero direction")
        object.__setattr__(self, "direction_a", self.direction_a / norm[:, None])

    def thrust_at(self, t: float) -> np.ndarray:
        """Scheduled thrust per engine (k,) [N] at time t (trim + schedule)."""
        return self.thrust.values(t)

    def loads_a(self, thrust: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Resultant force [N] and moment about the origin of a [N.m], in a, of the engines
        pushing with ``thrust`` (k,) [N]."""
        F_k = np.asarray(thrust, dtype=float)[:, None] * self.direction_a
        return F_k.sum(axis=0), np.cross(self.position_a, F_k).sum(axis=0)
