"""Load time histories ``[histories.NAME]``: a dimensionless factor f(t) that scales a load.

Kinds (t in s; every factor is 0 before the rise and stays at its last value after it):
  constant      f = 1
  step          f = 0 for t < start, 1 for t >= start
  ramp          f = clip((t - start) / duration, 0, 1)
  one_minus_cos f = (1 - cos(pi tau)) / 2, tau = clip((t - start) / duration, 0, 1)
  table         piecewise linear through (time[i], factor[i]), constant outside
"""
from dataclasses import dataclass

import numpy as np

from sharpfmu.master.case.reader import CaseError


def _tau(t, start, duration):
    return np.clip((np.asarray(t, float) - start) / duration, 0.0, 1.0)


@dataclass(frozen=True)
class Constant:
    def factor(self, t):
        return np.ones_like(np.asarray(t, float))

    @classmethod
    def from_table(cls, t):
        return cls()


@dataclass(frozen=True)
class Step:
    start: float

    def factor(self, t):
        return (np.asarray(t, float) >= self.start).astype(float)

    @classmethod
    def from_table(cls, t):
        return cls(start=t.real("start", 0.0, unit="s"))


@dataclass(frozen=True)
class Ramp:
    start: float
    duration: float

    def factor(self, t):
        return _tau(t, self.start, self.duration)

    @classmethod
    def from_table(cls, t):
        return cls(start=t.real("start", 0.0, unit="s"), duration=t.real("duration", positive=True, unit="s"))


@dataclass(frozen=True)
class OneMinusCos(Ramp):
    def factor(self, t):
        return 0.5 * (1.0 - np.cos(np.pi * _tau(t, self.start, self.duration)))


@dataclass(frozen=True)
class Tabulated:
    time: np.ndarray
    values: np.ndarray

    def factor(self, t):
        return np.interp(np.asarray(t, float), self.time, self.values)

    @classmethod
    def from_table(cls, t):
        time = t.raw("time")
        n = len(time) if isinstance(time, list) else 0
        if n < 2:
            raise t.error("time", "expected a list of at least 2 times [s]")
        time = t.as_array("time", time, (n,))
        if np.any(np.diff(time) <= 0):
            raise t.error("time", "times must be strictly increasing")
        return cls(time=time, values=t.array("factor", (n,)))


HISTORY_KINDS = {"constant": Constant, "step": Step, "ramp": Ramp, "one_minus_cos": OneMinusCos,
                 "table": Tabulated}


def parse_histories(root):
    """``[histories]`` -> {name: history}; the name "constant" is predefined."""
    out = {"constant": Constant()}
    for name, t in root.tables("histories").items():
        if name == "constant":
            raise CaseError(f"{t.path}: the history name 'constant' is predefined")
        out[name] = HISTORY_KINDS[t.string("kind", choices=tuple(HISTORY_KINDS))].from_table(t)
        t.done()
    return out
