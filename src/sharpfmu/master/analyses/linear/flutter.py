"""The flutter search (Sec. IV.C, V.B-C).

``flutter_search(model_at, speeds)``: the growth rate g(V) = max Re s over the modes
(sharpfmu.master.analyses.linear.modes) in a frequency band, on the whole speed grid (the V-g
and V-f data); its first sign change is refined by Brent's method to the flutter speed, its
mode's Im s is the flutter frequency. ``method="track"``: the band's modes are followed from
speed to speed on the wake-eliminated eigenproblem (sharpfmu.master.analyses.linear.tracking)
instead of one ARPACK solve per speed; ARPACK seeds them and checks the result at the flutter point.
"""
from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq

from sharpfmu.master.analyses.linear.modes import modes
from sharpfmu.master.analyses.linear.tracking import ModeTracker
from sharpfmu.master.settings import FLUTTER_METHODS


@dataclass
class FlutterResult:
    """Speeds swept [m/s] and their Modes; flutter speed ``V_f`` [m/s] and frequency
    ``omega_f`` [rad/s] (None if no sign change of the growth rate on the grid; ``unstable_from_start``
    if the growth is not negative at the first speed already: flutter below the grid); the speeds
    evaluated in the refinement; the speeds where ARPACK ran (method "track": the seed, fallbacks
    and the check)."""
    speeds: list = field(default_factory=list)
    modes: list = field(default_factory=list)
    V_f: float | None = None
    omega_f: float | None = None
    refinement: list = field(default_factory=list)
    arpack: list = field(default_factory=list)
    unstable_from_start: bool = False

    def growth(self, omega_min=0.0, omega_max=np.inf):
        return np.array([m.growth(omega_min, omega_max)[0] for m in self.modes])


def _band_modes(system, k, omega_min, omega_max, which, v0=None):
    """``modes(system, n)`` for n = k, 2 k, 4 k, 8 k until one lies in [omega_min, omega_max]."""
    for n in (k, 2 * k, 4 * k, 8 * k):
        m = modes(system, n, which=which, v0=v0)
        if m.band(omega_min, omega_max).size:
            break
    return m


def flutter_search(model_at, speeds, k=8, omega_min=1e-3, omega_max=np.inf, xtol=1e-3, on_speed=None, which="LR",
                   method="arpack", stop_at_flutter=False):
    """Flutter of ``model_at(V)`` (an AeroelasticSystem at speed V) over all increasing ``speeds``:
    growth rate over the modes in [omega_min, omega_max] rad/s, refined at its first sign
    change to a relative speed tolerance ``xtol``; ``on_speed(V, modes, growth, index)`` is
    called after each speed's eigenvalues; ``which``: as ``modes``. When none of the k modes is
    in the band, k is doubled (up to 8 k). ``method``: "arpack" (the k modes at every speed) or
    "track" (sharpfmu.master.analyses.linear.tracking.ModeTracker: ARPACK's band modes at the first speed followed
    by Newton; its modes are those only, with eigenvectors); then ``modes`` at V_f (else the last
    speed; started from the tracked eigenvectors) must find the tracked fastest-growing mode as
    its own, or the search is redone with "arpack" (on_speed sees every speed again).
    ``stop_at_flutter``: the sweep ends at the first flutter point (the paper's procedure for the
    aircraft, Sec. V.C: the speed is raised and the aircraft re-trimmed only while it is stable).
    Returns a FlutterResult."""
    speeds = np.asarray(speeds, float)
    if speeds.ndim != 1 or speeds.size < 2 or np.any(np.diff(speeds) <= 0) or np.any(speeds <= 0):
        raise ValueError(f"speeds: expected at least two increasing speeds > 0, got {speeds}")
    if method not in FLUTTER_METHODS:
        raise ValueError(f"method: expected one of {FLUTTER_METHODS}, got {method!r}")
    result = FlutterResult()
    if method == "track":
        tracker, systems = ModeTracker(k, omega_min, omega_max, which), OrderedDict()

    def at(V):
        system = model_at(V)
        if method == "track":
            m = tracker(V, system)
            systems[V] = system
            while len(systems) > 3:  # brentq's root is one of its last iterates
                systems.popitem(last=False)
        else:
            m = _band_modes(system, k, omega_min, omega_max, which)
            result.arpack.append(float(V))
        g, i = m.growth(omega_min, omega_max)
        if on_speed:
            on_speed(V, m, g, i)
        return m, g, i

    cache = {}

    def g_of(V):
        if V not in cache:
            cache[V] = at(V)
            if result.speeds and V < result.speeds[-1]:
                result.refinement.append(float(V))
        return cache[V][1]

    for V_lo, V in zip(np.r_[np.nan, speeds[:-1]], speeds):
        g = g_of(V)
        result.speeds.append(float(V)), result.modes.append(cache[V][0])
        if not np.isfinite(V_lo) and g >= 0:
            result.unstable_from_start = True
        if result.V_f is None and np.isfinite(V_lo) and cache[V_lo][1] < 0 <= g:
            V_f = brentq(g_of, V_lo, V, xtol=xtol * V)
            m_f, _, i_f = cache[V_f]
            result.V_f, result.omega_f = float(V_f), float(m_f.omega[i_f])
            if stop_at_flutter:
                break
    if method == "track":
        V_c = speeds[-1] if result.V_f is None else result.V_f
        m_c, _, i_c = cache[V_c]
        system = systems[V_c] if V_c in systems else model_at(V_c)
        v0 = np.real(m_c.vectors / np.linalg.norm(m_c.vectors, axis=0)).sum(axis=1)  # the tracked modes
        m = _band_modes(system, k, omega_min, omega_max, which, v0)
        _, i = m.growth(omega_min, omega_max)
        if abs(m.s[i] - m_c.s[i_c]) * system.dt > 1e-6:  # ARPACK's fastest-growing band mode is not tracked
            return flutter_search(model_at, speeds, k, omega_min, omega_max, xtol, on_speed, which, "arpack",
                                  stop_at_flutter)
        result.arpack = tracker.arpack + [float(V_c)]
    return result
