"""Stability of the linear aeroelastic system and the flutter search (Sec. IV.C, V.B-C).

``modes(system)``: the least-damped eigenvalues of x^{n+1} = A x^n (ARPACK on the matrix-free
step, largest real part of lambda: the low-frequency, lightly damped modes sit near
lambda = 1, the wake's and the stiff structure's far from it), as continuous eigenvalues
s = ln(lambda) / dt with frequency |Im s| and damping ratio -Re s / |s|.

``flutter_search(model_at, speeds)``: the growth rate g(V) = max Re s over the modes in a
frequency band, on the whole speed grid (the V-g and V-f data); its first sign change is
refined by Brent's method to the flutter speed, its mode's Im s is the flutter frequency.
``method="track"``: the band's modes are followed from speed to speed on the wake-eliminated
eigenproblem (sharpfmu.master.linear.tracking) instead of one ARPACK solve per speed; ARPACK seeds them
and checks the result at the flutter point.
"""
from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq
from scipy.sparse.linalg import ArpackNoConvergence, eigs

from sharpfmu.beam.linear import to_continuous
from sharpfmu.uvlm.solver import _BLAS


class StabilityError(RuntimeError):
    """The eigenvalue solver or the flutter search failed; the message says where."""


NEUTRAL = 1e-6  # ||lambda| - 1| of a neutral mode: 10x ARPACK's tolerance in modes()
REFERENCES = ("undeformed", "static")  # clamped cases: sharpfmu.master.linear.build.clamped_reference
METHODS = ("arpack", "track")  # flutter_search's eigenvalues at every speed


@dataclass(frozen=True)
class FlutterSettings:
    """``[study.flutter]``: increasing ``speeds`` [m/s] of the sweep, the flight condition
    (``rho`` [kg/m^3], ``alpha`` [rad]; None: the case's [aero]), the ``reference`` state
    (undeformed, or the static aeroelastic equilibrium at each speed), ``modes`` eigenvalues
    per speed, the frequency band [``omega_min``, ``omega_max``] rad/s whose growth rate
    decides flutter, the relative speed ``tolerance`` of the refinement, ``method`` (flutter_search:
    ARPACK at every speed or modes tracked), and ``mode_shape``: ParaView files of the flutter mode."""
    speeds: tuple = ()
    rho: float | None = None
    alpha: float | None = None
    reference: str = "undeformed"
    modes: int = 8
    omega_min: float = 1e-3
    omega_max: float = float("inf")
    tolerance: float = 1e-3
    method: str = "arpack"
    mode_shape: bool = True

    @classmethod
    def from_table(cls, t):
        speeds = t.raw("speeds")
        if (not isinstance(speeds, list) or len(speeds) < 2
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and v > 0 for v in speeds)
                or any(b <= a for a, b in zip(speeds, speeds[1:]))):
            raise t.error("speeds", f"expected at least two increasing speeds > 0 [m/s], got {speeds!r}")
        optional = {k: t.real(k, positive=k == "rho", unit=u) if t.has(k) else None
                    for k, u in (("rho", "kg/m3"), ("alpha", "rad"))}
        return cls(speeds=tuple(float(v) for v in speeds), **optional,
                   reference=t.string("reference", cls.reference, choices=REFERENCES),
                   modes=t.integer("modes", cls.modes, minimum=2),
                   omega_min=t.real("omega_min", cls.omega_min, nonnegative=True, unit="rad/s"),
                   omega_max=t.real("omega_max", positive=True, unit="rad/s") if t.has("omega_max") else cls.omega_max,
                   tolerance=t.real("tolerance", cls.tolerance, positive=True),
                   method=t.string("method", cls.method, choices=METHODS),
                   mode_shape=t.boolean("mode_shape", cls.mode_shape))


@dataclass(frozen=True)
class Modes:
    """Continuous eigenvalues ``s`` [1/s] (Im s >= 0, by frequency), frequency ``omega`` =
    Im s [rad/s], damping ratio ``zeta``, and the state-space eigenvectors (columns) if asked."""
    s: np.ndarray
    vectors: np.ndarray | None = None
    dt: float | None = None

    @classmethod
    def of(cls, lam, dt, vectors=None):
        """Modes of discrete eigenvalues ``lam`` (and eigenvector columns) of a step dt: one of
        each conjugate pair (Im s >= 0), by frequency."""
        s = to_continuous(lam, dt)
        keep = s.imag >= -1e-9
        order = np.argsort(np.abs(s.imag[keep]), kind="stable")
        s = s[keep][order]
        return cls(s.real + 1j * np.abs(s.imag), None if vectors is None else vectors[:, keep][:, order], dt)

    @property
    def omega(self):
        return self.s.imag

    @property
    def zeta(self):
        return -self.s.real / np.maximum(np.abs(self.s), 1e-300)

    def band(self, omega_min=0.0, omega_max=np.inf):
        """Indices of the modes with omega_min <= omega <= omega_max."""
        return np.flatnonzero((self.omega >= omega_min) & (self.omega <= omega_max))

    def neutral(self):
        """Modes on the unit circle within the eigensolver's accuracy, ||lambda| - 1| = |Re s| dt <=
        NEUTRAL: undamped structural modes the air does not touch (a wing's in-plane bending at
        alpha ~ 0), whose Re s is solver noise of either sign."""
        if self.dt is None:
            return np.zeros(self.s.size, bool)
        return np.abs(self.s.real) * self.dt <= NEUTRAL

    def growth(self, omega_min=0.0, omega_max=np.inf):
        """(max Re s, index) over the band, > 0 unstable; a neutral mode counts as just stable
        (Re s = -NEUTRAL / dt): its noise never makes a sign change, and a mode crossing zero is
        still the one found there."""
        idx = self.band(omega_min, omega_max)
        if idx.size == 0:
            raise StabilityError(f"no mode between {omega_min} and {omega_max} rad/s among {self.omega}")
        rate = self.s.real[idx]
        if self.dt is not None:
            rate = np.where(self.neutral()[idx], -NEUTRAL / self.dt, rate)
        j = np.argmax(rate)
        return float(rate[j]), int(idx[j])


def modes(system, k=8, vectors=False, tol=1e-7, which="LR", v0=None):
    """The ``k`` eigenvalues of the system's A with the largest real part (``which = "LR"``) or
    magnitude (``"LM"``: ranks by growth rate, |lambda| = exp(Re s dt); needs Newmark alpha > 0,
    else the undamped stiff modes on |lambda| = 1 stall ARPACK), as Modes (one BLAS thread: the
    products are small and a second thread only competes); ``v0``: ARPACK's start vector (None:
    random)."""
    if which not in ("LR", "LM"):
        raise ValueError(f"which: expected 'LR' or 'LM', got {which!r}")
    k = min(k, system.n_states - 2)
    try:
        with _BLAS.limit(limits=1, user_api="blas"):
            out = eigs(system.operator, k=k, which=which, tol=tol, return_eigenvectors=vectors, v0=v0,
                       ncv=min(system.n_states, max(2 * k + 1, 30)))
    except ArpackNoConvergence as e:
        raise StabilityError(f"ARPACK: {len(e.eigenvalues)} of {k} eigenvalues converged "
                             f"({system.n_states} states)") from None
    lam, vec = out if vectors else (out, None)
    return Modes.of(lam, system.dt, vec)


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
    "track" (sharpfmu.master.linear.tracking.ModeTracker: ARPACK's band modes at the first speed followed
    by Newton; its modes are those only, with eigenvectors); then ``modes`` at V_f (else the last
    speed; started from the tracked eigenvectors) must find the tracked fastest-growing mode as
    its own, or the search is redone with "arpack" (on_speed sees every speed again).
    ``stop_at_flutter``: the sweep ends at the first flutter point (the paper's procedure for the
    aircraft, Sec. V.C: the speed is raised and the aircraft re-trimmed only while it is stable).
    Returns a FlutterResult."""
    speeds = np.asarray(speeds, float)
    if speeds.ndim != 1 or speeds.size < 2 or np.any(np.diff(speeds) <= 0) or np.any(speeds <= 0):
        raise ValueError(f"speeds: expected at least two increasing speeds > 0, got {speeds}")
    if method not in METHODS:
        raise ValueError(f"method: expected one of {METHODS}, got {method!r}")
    result = FlutterResult()
    if method == "track":
        from sharpfmu.master.linear.tracking import ModeTracker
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
