"""Flight condition and UVLM settings ``[aero]`` (with optional ``[aero.gust]`` and ``[aero.turbulence]``)."""
from dataclasses import dataclass, replace

import numpy as np

from sharpfmu.uvlm.params import LOAD_FORMS, SPECTRA, STEADY_WAKES, WAKE_SUMMATIONS, Gust, Turbulence, UVLMParams
from sharpfmu.master.case.reader import CaseError
from sharpfmu.master.case.size import check_size, uvlm_bytes

GUST_KINDS = ("1-cos", "sharp")


@dataclass(frozen=True)
class Aero:
    """Free stream u_inf_G = V_inf (cos a cos b, -sin b, sin a cos b) [m/s], density rho
    [kg/m^3], wake rows kept, the steady wake (``steady_wake``: 'finite', those rows, or
    'semi_infinite'; UVLMParams.steady_wake), free or prescribed wake, vortex core radius [m], the
    time-integration point epsilon of Eq. 2, the gust and the turbulence (None: none), ``steady_start``
    (the UVLM FMU starts from the steady solution) and ``dt`` [s], the aero step: the
    steady-wake panel step, and the communication step of a case without a [study] dt
    (sharpfmu.master.build.communication_step; None: chordwise panel length / V_inf), and the
    UVLM's ``load_form`` (sharpfmu.uvlm.loads: 'kutta_joukowski' or 'pressure'), ``wake_summation``
    of the free wake ('auto', 'direct', 'tree': sharpfmu.uvlm.treecode), ``symmetry``: a half
    model mirrored in the plane y_a = 0 (sharpfmu.uvlm.symmetry; checked by master.case.symmetry)."""
    V_inf: float
    rho: float = 1.225
    alpha: float = 0.0
    beta: float = 0.0
    wake_rows: int = 100
    steady_wake: str = "finite"
    free_wake: bool = False
    core_radius: float = 1e-4
    epsilon: float = 1.0
    steady_start: bool = False
    gust: Gust | None = None
    turbulence: Turbulence | None = None
    dt: float | None = None
    load_form: str = "kutta_joukowski"
    wake_summation: str = "auto"
    symmetry: bool = False

    def uvlm_params(self, surfaces, R0_a):
        """sharpfmu.uvlm UVLMParams of these surfaces on beam nodes R0_a (n_nodes, 3) [m]."""
        return UVLMParams(surfaces=surfaces, R0_a=R0_a, rho=self.rho, V_inf=self.V_inf, alpha=self.alpha,
                          beta=self.beta, wake_rows=self.wake_rows, steady_wake=self.steady_wake,
                          free_wake=self.free_wake,
                          core_radius=self.core_radius, epsilon=self.epsilon, gust=self.gust,
                          turbulence=self.turbulence, load_form=self.load_form,
                          wake_summation=self.wake_summation, symmetry=self.symmetry)

    def step_size(self, surfaces):
        """``dt``, or the smallest mean chordwise panel length over V_inf (wake panel = bound panel)."""
        if self.dt is not None:
            return self.dt
        panel = min(np.linalg.norm(s.xi_a[:, -1] - s.xi_a[:, 0], axis=-1).mean() / s.M for s in surfaces)
        return float(panel / self.V_inf)


def parse_gust(t):
    """``[aero.gust]`` -> Gust."""
    kind = t.string("kind", "1-cos", choices=GUST_KINDS)
    direction = t.array("direction", (3,), [0.0, 0.0, 1.0])
    if np.linalg.norm(direction) == 0:
        raise t.error("direction", "must not be the zero vector")
    gust = Gust(kind=kind, length=t.real("length", 10.0, positive=True, unit="m"),
                amplitude=t.real("amplitude", unit="m/s"), x0=t.real("x0", 0.0, unit="m"),
                direction_G=tuple(float(x) for x in direction / np.linalg.norm(direction)))
    t.done()
    return gust


def _per_component(t, name, default, unit):
    """A number (all three components) or [u, v, w] of key ``name``, each > 0 (sigma: >= 0);
    ``default`` None: required."""
    value = t.raw(name) if default is None else t.raw(name, default)
    arr = t.as_array(name, value if isinstance(value, (list, tuple)) else [value] * 3, (3,))
    if np.any(arr < 0) or (name != "sigma" and np.any(arr == 0)):
        raise t.error(name, f"must be {'>= 0' if name == 'sigma' else '> 0'} [{unit}], got {value!r}")
    return tuple(float(a) for a in arr)


def parse_turbulence(t, lattice_G, dx):
    """``[aero.turbulence]`` -> Turbulence on a grid across the lattice corners ``lattice_G``
    (n, 3) [m] (plus a margin of a tenth of the span), ``dx`` [m] the default step along the path."""
    from sharpfmu.uvlm.turbulence import MEDIUM_HIGH_ALTITUDE_L, low_altitude  # scipy.fft: only if asked
    spectrum = t.string("spectrum", "von_karman", choices=SPECTRA)
    if t.has("altitude"):
        h = t.real("altitude", positive=True, unit="m")
        W20 = t.real("W20", unit="m/s", nonnegative=True) if t.has("W20") else None
        if h <= 1000 * 0.3048:
            if W20 is None:
                raise t.error("W20", "missing required key (the low-altitude model needs the wind at 20 ft, m/s)")
            try:
                sigma, L = low_altitude(h, W20)
            except ValueError as exc:
                raise t.error("altitude", str(exc)) from None
        elif h >= 2000 * 0.3048:
            if W20 is not None:
                raise t.error("W20", "only for the low-altitude model (altitude <= 304.8 m)")
            sigma, L = None, (MEDIUM_HIGH_ALTITUDE_L[spectrum],) * 3
        else:
            raise t.error("altitude", f"{h:g} m lies between the low- (<= 304.8 m) and medium/high-altitude "
                                      f"(>= 609.6 m) models: give sigma and length_scale instead")
    else:
        sigma, L = None, (MEDIUM_HIGH_ALTITUDE_L[spectrum],) * 3
    sigma = _per_component(t, "sigma", sigma, "m/s")
    L = _per_component(t, "length_scale", L, "m")
    dx = t.real("dx", dx, positive=True, unit="m")
    period = t.real("period", 10 * max(L), positive=True, unit="m")
    n_x = max(4, 2 ** int(np.ceil(np.log2(period / dx))))
    lo, hi = lattice_G.min(axis=0), lattice_G.max(axis=0)
    margin = 0.1 * (hi[1] - lo[1])
    dy = t.real("dy", (hi[1] - lo[1]) / 16 if hi[1] > lo[1] else 1.0, positive=True, unit="m")
    dz = t.real("dz", dy, positive=True, unit="m")
    grid = {}
    for k, name, step in ((1, "y", dy), (2, "z", dz)):
        rng = tuple(float(v) for v in t.array(f"{name}_range", (2,), [lo[k] - margin, hi[k] + margin]))
        if rng[1] < rng[0]:
            raise t.error(f"{name}_range", f"must be [min, max], got {list(rng)}")
        n = int(np.ceil((rng[1] - rng[0]) / step - 1e-9)) + 1
        grid[f"{name}_range"], grid[f"n_{name}"] = (rng if n > 1 else (rng[0], rng[0])), n
    turbulence = Turbulence(spectrum=spectrum, sigma=sigma, length_scale=L,
                            seed=t.integer("seed", 0, minimum=0), dx=dx, n_x=n_x, **grid)
    t.done()
    try:
        turbulence.validate()
    except ValueError as exc:
        raise CaseError(f"{t.path}: {exc}") from None
    return turbulence


def parse_aero(root, surfaces, R0_a=None):
    """``[aero]`` -> Aero (None when absent; required when the case has surfaces); ``R0_a``
    (n_nodes, 3) [m] the reference beam nodes (the turbulence grid spans the lattice on them)."""
    if not root.has("aero"):
        if surfaces:
            raise CaseError("aero: missing required table (the case has [[surfaces]])")
        return None
    t = root.table("aero")
    epsilon = t.real("epsilon", 1.0, nonnegative=True)
    if epsilon > 1:
        raise t.error("epsilon", f"must lie in [0, 1], got {epsilon}")
    aero = Aero(V_inf=t.real("V_inf", positive=True, unit="m/s"), rho=t.real("rho", 1.225, positive=True),
                alpha=t.real("alpha", 0.0, unit="rad"), beta=t.real("beta", 0.0, unit="rad"),
                wake_rows=t.integer("wake_rows", 100, minimum=1),
                steady_wake=t.string("steady_wake", "finite", choices=STEADY_WAKES),
                free_wake=t.boolean("free_wake", False),
                core_radius=t.real("core_radius", 1e-4, nonnegative=True, unit="m"), epsilon=epsilon,
                steady_start=t.boolean("steady_start", False),
                gust=parse_gust(t.table("gust")) if t.has("gust") else None,
                dt=t.real("dt", positive=True, unit="s") if t.has("dt") else None,
                load_form=t.string("load_form", "kutta_joukowski", choices=LOAD_FORMS),
                wake_summation=t.string("wake_summation", "auto", choices=WAKE_SUMMATIONS),
                symmetry=t.boolean("symmetry", False))
    if t.has("turbulence"):
        if not surfaces:
            raise t.error("turbulence", "needs [[surfaces]] (the field is laid across the lattice)")
        lattice = np.concatenate([(R0_a[s.node_indices][:, None, :] + s.xi_a).reshape(-1, 3) for s in surfaces])
        panel = aero.step_size(surfaces) * aero.V_inf  # the wake panel, V_inf dt
        aero = replace(aero, turbulence=parse_turbulence(t.table("turbulence"), lattice, 4 * panel))
    t.done()
    n_bound = sum((s.xi_a.shape[0] - 1) * (s.xi_a.shape[1] - 1) for s in surfaces)
    n_wake = aero.wake_rows * sum(s.xi_a.shape[0] - 1 for s in surfaces)
    check_size("surfaces" if n_bound >= n_wake else "aero.wake_rows",
               f"the lattice ({n_bound} bound, {n_wake} wake panels)", uvlm_bytes(n_bound, n_wake))
    return aero
