"""Flutter modes tracked from speed to speed on the wake-eliminated eigenproblem (Sec. IV.C, Eq. 41).

The wake of the step x^{n+1} = A x^n (sharpfmu.master.analyses.linear.system) is a delay line:
``Gamma_w' = B_b Gamma_b + B_w Gamma_w`` sheds the trailing-edge circulation g = P Gamma_b into
row 0, moves row r to r + 1 and drops the last row (B_w^R = 0 for R wake rows). For an
eigenpair A x = lambda x, with z = 1 / lambda,

    Gamma_w' = lambda Gamma_w = M(z) g,      M(z) = sum_r z^r B_w^r B_b       (row r: z^r g)
    Gamma_b_old = z Gamma_b,   Gamma_b_dot = (c1 + z p) Gamma_b,   p = c0 + cm1 z,

so the wake products of a step, ``[Gamma_b'; y'] parts = HK_w Gamma_w'``, become
``H^(z) g = sum_r z^r HK_w[:, row r] g`` (H^_b: the Gamma_b rows, H^_y: the load rows) and the
7232-state eigenproblem of the Goland lattice is the nonlinear one T(lambda) v = 0 of size
n_S + n_te (608), v = [x_S, g]:

    T(lambda) = [ lambda S - F_S - p G_y C_d H_S     -G_y (H^_y + p z C_d H^_b) ]
                [ -P H_S                              I - z P H^_b              ]

with S = E_S - G_y H (the structure's implicit solve of a step; its rows scaled to ~1) and
Gamma_b = H_S x_S + z H^_b g. Its eigenvalues are those of A (lambda != 0).

``ModeTracker`` seeds the modes of the frequency band with ARPACK (sharpfmu.master.analyses.linear.modes.modes)
at the first speed and follows each from speed to speed by Newton on [T(lambda) v; c^H v - 1]
= 0, starting from the eigenvalue interpolated in V. A track is lost when Newton fails, its
eigenvector jumps (MAC) or it reaches another track's eigenvalue (mode swap): it is dropped,
or, if it was the fastest-growing one, the tracker falls back to ARPACK at that speed.
"""
import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from sharpfmu.beam.linear import to_continuous
from sharpfmu.uvlm.solver import _BLAS
from sharpfmu.master.analyses.linear.modes import Modes, StabilityError, modes

SEED_TOL = 1e-4  # ARPACK's tolerance for the seed, which Newton polishes: 25-50 % fewer products than 1e-7


def delay_line(B_b, B_w):
    """(te, rows) of a wake shift that is a delay line: ``te`` the bound panels shed into row 0,
    ``rows[r, j]`` the wake panel holding te[j]'s circulation r steps after it was shed.
    ValueError if some wake panel is not fed by exactly one unit entry or the lines differ in length."""
    B_b, B_w = sp.csr_matrix(B_b), sp.csr_matrix(B_w)
    n_w = B_w.shape[0]
    fed = B_b.getnnz(axis=1) + B_w.getnnz(axis=1)
    if (np.any(fed != 1) or np.any(B_b.data != 1) or np.any(B_w.data != 1)
            or np.any(B_b.getnnz(axis=0) > 1) or np.any(B_w.getnnz(axis=0) > 1)):
        raise ValueError("the wake shift is not a delay line (every wake panel fed by one unit entry)")
    first = np.flatnonzero(B_b.getnnz(axis=1))
    te = B_b[first].indices
    successor = np.full(n_w, -1)
    W = B_w.tocoo()
    successor[W.col] = W.row
    rows = [first]
    while np.any(successor[rows[-1]] >= 0):
        nxt = successor[rows[-1]]
        if np.any(nxt < 0):
            raise ValueError("the wake shift's lines differ in length")
        rows.append(nxt)
    rows = np.array(rows)
    if rows.size != n_w:
        raise ValueError(f"the wake shift's lines reach {rows.size} of {n_w} wake panels")
    return te, rows


class ReducedProblem:
    """T(lambda) v = 0 (module docstring) of an AeroelasticSystem ``system``."""

    def __init__(self, system):
        aero = system.aero
        self.system, self.n_S, self.n_b = system, system.n_S, aero.n_b
        self.te, self.rows = delay_line(aero.B_b, aero.B_w)
        self.n = self.n_S + self.te.size
        self.HK_r = np.ascontiguousarray(np.moveaxis(system.HK_w[:, self.rows], 1, 0))  # (R, n_b + n_y, n_te)
        S, F = system.structure_matrix(), sp.csr_matrix(system.beam.F).toarray()
        d = 1.0 / np.maximum(np.abs(S).max(axis=1), np.abs(F).max(axis=1))  # the structure's rows scaled to ~1
        self.S, self.F, self.G_y = d[:, None] * S, d[:, None] * F, sp.diags(d) @ sp.csr_matrix(system.G_y)
        self.GC = self.G_y @ system.C_d                 # G_y C_d (n_S x n_b)
        self.B_1 = self.G_y @ (system.C_d @ system.H_S)  # G_y C_d H_S (n_S x n_S)
        self.H_te = system.H_S[self.te]
        self.second_order = aero.params.second_order_Gamma_dot
        c1, c0, cm1 = aero.rate
        self.c1, self.c0, self.cm1 = c1, c0, cm1 if self.second_order else 0.0

    def _coefficients(self, lam):
        """z = 1 / lambda, p, q = p z and the lambda-derivatives of p and q."""
        z = 1.0 / lam
        p = self.c0 + self.cm1 * z
        return z, p, p * z, -self.cm1 * z ** 2, -(self.c0 + 2 * self.cm1 * z) * z ** 2

    def wake(self, lam, derivative=False):
        """H^(z) = sum_r z^r HK_w[:, row r], (n_b + n_y, n_te) complex, and dH^/dlambda if
        ``derivative``: one pass over HK_w (the weights' real and imaginary parts as rows)."""
        z, r = 1.0 / complex(lam), np.arange(self.rows.shape[0])
        w = np.array([z ** r, -r * z ** (r + 1)] if derivative else [z ** r])
        out = np.concatenate([w.real, w.imag]) @ self.HK_r.reshape(r.size, -1)
        H = (out[:len(w)] + 1j * out[len(w):]).reshape(len(w), *self.HK_r.shape[1:])
        return tuple(H) if derivative else H[0]

    def matrix(self, lam, H=None, border=0):
        """T(lambda), dense (n x n), in the top left of an (n + border) square; ``H``: wake(lam)."""
        z, p, q, _, _ = self._coefficients(lam)
        nS, nb = self.n_S, self.n_b
        H = self.wake(lam) if H is None else H
        T = np.zeros((self.n + border, self.n + border), complex)
        T[:nS, :nS] = lam * self.S - self.F - p * self.B_1
        T[:nS, nS:self.n] = -(self.G_y @ H[nb:] + q * (self.GC @ H[:nb]))
        T[nS:self.n, :nS] = -self.H_te
        T[nS:self.n, nS:self.n] = np.eye(self.te.size) - z * H[:nb][self.te]
        return T

    def apply(self, lam, v, H=None):
        """T(lambda) v; ``H``: wake(lam)."""
        x, g = v[:self.n_S], v[self.n_S:]
        z, p, q, _, _ = self._coefficients(lam)
        nb = self.n_b
        Hg = (self.wake(lam) if H is None else H) @ g
        return np.concatenate([lam * (self.S @ x) - self.F @ x - p * (self.B_1 @ x) - self.G_y @ Hg[nb:]
                               - q * (self.GC @ Hg[:nb]), g - self.H_te @ x - z * Hg[:nb][self.te]])

    def derivative(self, lam, v, H, dH):
        """T'(lambda) v, with (H, dH) = wake(lam)."""
        x, g = v[:self.n_S], v[self.n_S:]
        z, _, q, dp, dq = self._coefficients(lam)
        nb = self.n_b
        Hg, dHg = H @ g, dH @ g
        top = self.S @ x - dp * (self.B_1 @ x) - self.G_y @ dHg[nb:] - self.GC @ (dq * Hg[:nb] + q * dHg[:nb])
        return np.concatenate([top, (z ** 2 * Hg[:nb] - z * dHg[:nb])[self.te]])

    def reduce(self, x):
        """v = [x_S, g] of a full state vector x."""
        if np.shape(x) != (self.system.n_states,):
            raise ValueError(f"x: expected a state vector of {self.system.n_states}, got shape {np.shape(x)}")
        return np.concatenate([x[:self.n_S], x[self.n_S:][self.te]])

    def full_vector(self, lam, v):
        """The eigenvector x of A (AeroelasticSystem state order) of an eigenpair (lambda, v) of T."""
        x, g = v[:self.n_S], v[self.n_S:]
        z, _, q, _, _ = self._coefficients(lam)
        G_b = self.system.H_S @ x + z * (self.wake(lam)[:self.n_b] @ g)
        G_w = np.zeros(self.system.aero.n_w, complex)
        G_w[self.rows] = (z ** np.arange(1, self.rows.shape[0] + 1))[:, None] * g[None, :]
        parts = [x, G_b, G_w, (self.c1 + q) * G_b] + ([z * G_b] if self.second_order else [])
        return np.concatenate(parts)

    def newton(self, lam, v, tol=1e-11, maxiter=30):
        """Eigenpair (lambda, v) of T near the start (lam, v): Newton on [T(lambda) v; c^H v - 1] = 0
        with c = v / |v|^2, the bordered Jacobian refactored only when a step contracts less than 10x.
        None if |d lambda| does not fall below ``tol`` |lambda| in ``maxiter`` steps."""
        v = np.asarray(v, complex)
        if v.shape != (self.n,) or not np.all(np.isfinite(v)) or not np.any(v):
            raise ValueError(f"v: expected a finite, non-zero vector of {self.n}, got shape {v.shape}")
        if not (np.isfinite(lam) and lam != 0):
            raise ValueError(f"lam: expected a finite, non-zero eigenvalue estimate, got {lam}")
        c = v / np.vdot(v, v).real
        lu, previous = None, np.inf
        for _ in range(maxiter):
            if lu is None:
                H, dH = self.wake(lam, derivative=True)
                J = self.matrix(lam, H, border=1)
                J[:-1, -1], J[-1, :-1] = self.derivative(lam, v, H, dH), c.conj()
                lu = sla.lu_factor(J, overwrite_a=True, check_finite=False)
            else:
                H = self.wake(lam)
            Tv = self.apply(lam, v, H)
            step = sla.lu_solve(lu, -np.r_[Tv, np.vdot(c, v) - 1.0], check_finite=False)
            v, lam = v + step[:-1], lam + step[-1]
            size = abs(step[-1])
            if not np.isfinite(size):
                return None
            if size <= tol * abs(lam):
                return lam, v
            if size > 0.1 * previous:
                lu = None
            previous = size
        return None


def _mac(a, b):
    """|a^H b|^2 / (|a|^2 |b|^2): 1 for parallel eigenvectors."""
    return abs(np.vdot(a, b)) ** 2 / (np.vdot(a, a).real * np.vdot(b, b).real)


class ModeTracker:
    """Modes in the band [omega_min, omega_max] of AeroelasticSystems at any sequence of speeds:
    ``tracker(V, system)`` returns the tracked Modes with their eigenvectors (Newton on
    ReducedProblem from the modes at the nearest speeds), seeded by ARPACK (``seed``) at the
    first speed and again wherever the fastest-growing track is lost; ``arpack`` lists those
    speeds. A tracked mode must keep ``mac_min`` of its eigenvector (MAC of v); a lost track
    other than the fastest-growing one is dropped (flutter_search's ARPACK check at the flutter
    point covers it)."""

    def __init__(self, k=8, omega_min=1e-3, omega_max=np.inf, which="LR", mac_min=0.5):
        if not (isinstance(k, (int, np.integer)) and k >= 1):
            raise ValueError(f"k: expected an integer >= 1, got {k!r}")
        if not (0.0 < mac_min <= 1.0):
            raise ValueError(f"mac_min: expected 0 < mac_min <= 1, got {mac_min}")
        if not (0.0 <= omega_min < omega_max):
            raise ValueError(f"band: expected 0 <= omega_min < omega_max, got [{omega_min}, {omega_max}]")
        self.k, self.band, self.which, self.mac_min = k, (omega_min, omega_max), which, mac_min
        self.tracks, self.arpack = [], []

    def seed(self, V, system):
        """The band's modes among ARPACK's (``modes(system, k, which=which)``, k doubled up to 8 k
        until one lies in the band, as flutter_search's method "arpack", but to SEED_TOL) of
        ``system`` at speed V, each polished by Newton; the tracks restart."""
        for n in (self.k, 2 * self.k, 4 * self.k, 8 * self.k):
            m = modes(system, n, vectors=True, tol=SEED_TOL, which=self.which)
            if m.band(*self.band).size:
                break
        problem = ReducedProblem(system)
        self.tracks = []
        for i in m.band(*self.band):
            found = problem.newton(np.exp(m.s[i] * system.dt), problem.reduce(m.vectors[:, i]))
            if found is None:
                raise StabilityError(f"V = {V}: Newton on the reduced problem did not converge from ARPACK's "
                                     f"s = {m.s[i]}")
            self.tracks.append({V: self._entry(found, system.dt)})
        self.arpack.append(float(V))
        return self._modes(V, problem)

    def __call__(self, V, system):
        with _BLAS.limit(limits=1, user_api="blas"):  # small products: a second thread only competes
            if self.tracks:
                problem = ReducedProblem(system)
                kept = self._follow(V, problem)
                if kept is not None:
                    self.tracks = kept
                    return self._modes(V, problem)
            return self.seed(V, system)

    def _follow(self, V, problem):
        """The tracks continued to speed V, or None if the fastest-growing one at the nearest speed is
        lost: Newton fails, its eigenvector's MAC drops below mac_min, or it reaches the eigenvalue
        of a track with a higher MAC (which keeps it). Other lost tracks are dropped."""
        dt = problem.system.dt
        near = sorted(self.tracks[0], key=lambda U: abs(U - V))[:2]
        found = []
        for track in self.tracks:
            s0, v0 = track[near[0]]
            if len(near) == 2:
                s0 += (track[near[1]][0] - s0) * (V - near[0]) / (near[1] - near[0])
            out = problem.newton(np.exp(s0 * dt), v0)
            if out is not None:
                s, v = self._entry(out, dt)
                found.append((_mac(v, v0), s, v, track))
        kept = []
        for mac, s, v, track in sorted(found, key=lambda f: -f[0]):
            if mac >= self.mac_min and all(abs(s - t[V][0]) > 1e-6 * abs(s) for t in kept):
                track[V] = (s, v)
                kept.append(track)
        lead = max(self.tracks, key=lambda t: t[near[0]][0].real)
        return kept if any(t is lead for t in kept) else None

    @staticmethod
    def _entry(found, dt):
        """(s, v) of an eigenpair (lambda, v), the conjugate pair's member with Im s >= 0."""
        lam, v = found
        s = complex(to_continuous(lam, dt))
        return (s, v) if s.imag >= 0 else (s.conjugate(), v.conj())

    def _modes(self, V, problem):
        """Modes of the tracks at V, with the eigenvectors of A."""
        entries = sorted((track[V] for track in self.tracks), key=lambda e: e[0].imag)
        s = np.array([e[0] for e in entries])
        x = [problem.full_vector(np.exp(e[0] * problem.system.dt), e[1]) for e in entries]
        return Modes(s, np.column_stack(x) if x else None, problem.system.dt)
