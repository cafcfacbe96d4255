"""Stability of the linear aeroelastic system and the flutter search (Sec. IV.C, V.B-C).

``modes(system)``: the least-damped eigenvalues of x^{n+1} = A x^n (ARPACK on the matrix-free
step, largest real part of lambda: the low-frequency, lightly damped modes sit near
lambda = 1, the wake's and the stiff structure's far from it), as continuous eigenvalues
s = ln(lambda) / dt with frequency |Im s| and damping ratio -Re s / |s|.

``flutter_search(model_at, speeds)``: the growth rate g(V) = max Re s over the modes in a
frequency band, on a speed grid; the first sign change is refined by Brent's method to the
flutter speed, its mode's Im s is the flutter frequency.
"""
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq
from scipy.sparse.linalg import ArpackNoConvergence, eigs

from fmus.beam.linear import to_continuous


class StabilityError(RuntimeError):
    """The eigenvalue solver or the flutter search failed; the message says where."""


@dataclass(frozen=True)
class Modes:
    """Continuous eigenvalues ``s`` [1/s] (Im s >= 0, by frequency), frequency ``omega`` =
    Im s [rad/s], damping ratio ``zeta``, and the state-space eigenvectors (columns) if asked."""
    s: np.ndarray
    vectors: np.ndarray | None = None

    @property
    def omega(self):
        return self.s.imag

    @property
    def zeta(self):
        return -self.s.real / np.maximum(np.abs(self.s), 1e-300)

    def band(self, omega_min=0.0, omega_max=np.inf):
        """Indices of the modes with omega_min <= omega <= omega_max."""
        return np.flatnonzero((self.omega >= omega_min) & (self.omega <= omega_max))

    def growth(self, omega_min=0.0, omega_max=np.inf):
        """(max Re s, index) over the band: > 0 unstable."""
        idx = self.band(omega_min, omega_max)
        if idx.size == 0:
            raise StabilityError(f"no mode between {omega_min} and {omega_max} rad/s among {self.omega}")
        k = idx[np.argmax(self.s.real[idx])]
        return float(self.s.real[k]), int(k)


def modes(system, k=12, vectors=False, tol=1e-10):
    """The ``k`` eigenvalues of the system's A with the largest real part, as Modes."""
    k = min(k, system.n_states - 2)
    try:
        out = eigs(system.operator, k=k, which="LR", tol=tol, return_eigenvectors=vectors,
                   ncv=min(system.n_states, max(2 * k + 1, 40)))
    except ArpackNoConvergence as e:
        raise StabilityError(f"ARPACK: {len(e.eigenvalues)} of {k} eigenvalues converged "
                             f"({system.n_states} states)") from None
    lam, vec = out if vectors else (out, None)
    s = to_continuous(lam, system.dt)
    keep = s.imag >= -1e-9
    order = np.argsort(np.abs(s.imag[keep]), kind="stable")
    s = s[keep][order]
    s = s.real + 1j * np.abs(s.imag)
    return Modes(s, None if vec is None else vec[:, keep][:, order])


@dataclass
class FlutterResult:
    """Speeds swept [m/s] and their Modes; flutter speed ``V_f`` [m/s] and frequency
    ``omega_f`` [rad/s] (None if no sign change of the growth rate on the grid); the speeds
    evaluated in the refinement."""
    speeds: list = field(default_factory=list)
    modes: list = field(default_factory=list)
    V_f: float | None = None
    omega_f: float | None = None
    refinement: list = field(default_factory=list)

    def growth(self, omega_min=0.0, omega_max=np.inf):
        return np.array([m.growth(omega_min, omega_max)[0] for m in self.modes])


def flutter_search(model_at, speeds, k=12, omega_min=1e-3, omega_max=np.inf, xtol=1e-3, log=None):
    """Flutter of ``model_at(V)`` (an AeroelasticSystem at speed V) over increasing ``speeds``:
    growth rate over the modes in [omega_min, omega_max] rad/s, refined at its first sign
    change to a relative speed tolerance ``xtol``. Returns a FlutterResult."""
    speeds = np.asarray(speeds, float)
    if speeds.ndim != 1 or speeds.size < 2 or np.any(np.diff(speeds) <= 0) or np.any(speeds <= 0):
        raise ValueError(f"speeds: expected at least two increasing speeds > 0, got {speeds}")
    result = FlutterResult()

    def at(V):
        m = modes(model_at(V), k)
        g, i = m.growth(omega_min, omega_max)
        if log:
            log(f"V = {V:.4g} m/s: max Re s = {g:+.4g} 1/s at {m.omega[i]:.4g} rad/s")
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
        if np.isfinite(V_lo) and cache[V_lo][1] < 0 <= g:
            V_f = brentq(g_of, V_lo, V, xtol=xtol * V)
            m_f, _, i_f = cache[V_f]
            result.V_f, result.omega_f = float(V_f), float(m_f.omega[i_f])
            break
    return result
