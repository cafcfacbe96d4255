"""Eigenvalues of the linear aeroelastic system (Sec. IV.C): ``modes(system)``, the least-damped
eigenvalues of x^{n+1} = A x^n (ARPACK on the matrix-free step, largest real part of lambda:
the low-frequency, lightly damped modes sit near lambda = 1, the wake's and the stiff
structure's far from it), as continuous eigenvalues s = ln(lambda) / dt with frequency |Im s|
and damping ratio -Re s / |s| (``Modes``).
"""
from dataclasses import dataclass

import numpy as np
from scipy.sparse.linalg import ArpackNoConvergence, eigs

from sharpfmu.beam.linear import to_continuous
from sharpfmu.uvlm.solver import _BLAS


class StabilityError(RuntimeError):
    """The eigenvalue solver or the flutter search failed; the message says where."""


NEUTRAL = 1e-6  # ||lambda| - 1| of a neutral mode: 10x ARPACK's tolerance in modes()
# ARPACK's Krylov basis per wanted eigenvalue: on the HALE of cases/hale_flutter.toml (6057 states,
# k = 20 "LM", 9 of them the rigid-body cluster at lambda = 1) 2 k + 1 took 1922-2991 products,
# 3 k 1331-1426, 4 k 1250-1314, 6 k 1226-1301
NCV_PER_MODE = 4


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
                       ncv=min(system.n_states, max(NCV_PER_MODE * k, 30)))
    except ArpackNoConvergence as e:
        raise StabilityError(f"ARPACK: {len(e.eigenvalues)} of {k} eigenvalues converged "
                             f"({system.n_states} states)") from None
    lam, vec = out if vectors else (out, None)
    return Modes.of(lam, system.dt, vec)
