"""Command channels: a trim value plus a time schedule (control deflections, engine thrust).

Each channel k has ``trim``, a schedule ``kind``, ``amplitude`` A, start ``t0`` and duration
T (> 0); with tau = (t - t0)/T the command is ``trim + A s(tau)``:

  none     s = 0
  step     s = 1 for tau >= 0, else 0
  ramp     s = clip(tau, 0, 1)
  doublet  s = (1 - cos 2 pi tau)/2 for 0 <= tau < 1, -(1 - cos 2 pi tau)/2 for 1 <= tau < 2,
           else 0: the (1-cos) doublet of Fig. 11a, up to +A at t0 + T/2 and down to -A at
           t0 + 3T/2; continuous with its first derivative, zero mean over [t0, t0 + 2T].

``rates(t)`` is the time derivative A s'(tau)/T of the command (the step's jump is left out:
its rate is an impulse at t0; the ramp's is A/T inside 0 <= tau < 1).
"""
from dataclasses import dataclass

import numpy as np

KINDS = ("none", "step", "ramp", "doublet")  # kind code = index (the FMU's Integer parameters)


def _none(tau):
    return np.zeros_like(tau)


def _step(tau):
    return (tau >= 0).astype(float)


def _ramp(tau):
    return np.clip(tau, 0.0, 1.0)


def _doublet(tau):
    bump = 0.5 * (1 - np.cos(2 * np.pi * tau))
    return np.where((tau >= 0) & (tau < 1), bump, np.where((tau >= 1) & (tau < 2), -bump, 0.0))


def _ramp_slope(tau):
    return ((tau >= 0) & (tau < 1)).astype(float)


def _doublet_slope(tau):
    slope = np.pi * np.sin(2 * np.pi * tau)
    return np.where((tau >= 0) & (tau < 1), slope, np.where((tau >= 1) & (tau < 2), -slope, 0.0))


SHAPES = (_none, _step, _ramp, _doublet)  # in KINDS order
SLOPES = (_none, _none, _ramp_slope, _doublet_slope)  # ds/dtau, in KINDS order


@dataclass(frozen=True)
class Commands:
    """k channels: arrays (k,) of trim, kind code (index in KINDS), amplitude A, t0 [s], T [s]."""
    trim: np.ndarray
    kind: np.ndarray
    amplitude: np.ndarray
    t0: np.ndarray
    duration: np.ndarray

    def __post_init__(self):
        arrays = {name: np.atleast_1d(np.asarray(getattr(self, name), dtype=float))
                  for name in ("trim", "kind", "amplitude", "t0", "duration")}
        k = arrays["trim"].shape
        for name, arr in arrays.items():
            if arr.shape != k:
                raise ValueError(f"Commands.{name}: shape {arr.shape}, expected {k} (one per channel)")
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"Commands.{name}: channel {int(np.argmin(np.isfinite(arr)))} is not finite")
            object.__setattr__(self, name, arr)
        bad = np.flatnonzero((arrays["kind"] != np.round(arrays["kind"])) | (arrays["kind"] < 0)
                             | (arrays["kind"] >= len(KINDS)))
        if bad.size:
            raise ValueError(f"Commands.kind: channel {bad[0]} has kind {arrays['kind'][bad[0]]:g}, "
                             f"expected 0..{len(KINDS) - 1} ({', '.join(KINDS)})")
        bad = np.flatnonzero(arrays["duration"] <= 0)
        if bad.size:
            raise ValueError(f"Commands.duration: channel {bad[0]} has duration {arrays['duration'][bad[0]]:g}, "
                             "must be > 0")
        object.__setattr__(self, "kind", arrays["kind"].astype(int))

    @classmethod
    def constant(cls, trim):
        """Channels held at ``trim`` (no schedule)."""
        trim = np.atleast_1d(np.asarray(trim, dtype=float))
        return cls(trim, np.zeros(trim.shape, int), np.zeros(trim.shape), np.zeros(trim.shape), np.ones(trim.shape))

    def values(self, t: float) -> np.ndarray:
        """Commands (k,) at time t [s]."""
        return self.trim + self.amplitude * self._shape(SHAPES, t)

    def rates(self, t: float) -> np.ndarray:
        """Time derivatives (k,) of the commands at time t [1/s times their unit]."""
        return self.amplitude * self._shape(SLOPES, t) / self.duration

    def _shape(self, functions, t):
        tau = (t - self.t0) / self.duration
        return np.array([functions[kind](tau[i]) for i, kind in enumerate(self.kind)]).reshape(self.trim.shape)
