"""Parameters, inputs and outputs of the UVLM (OpenFAST-like explicit p / u / y).

Frames: G inertial (x downstream for alpha = beta = 0, z up), a body frame, B section
frame. Every array name carries its frame. SI units.
"""
from dataclasses import dataclass, field

import numpy as np

from sharpfmu.common.validation import finite_array, finite_number
from sharpfmu.uvlm.symmetry import check_params as check_symmetry

LOAD_FORMS = ("kutta_joukowski", "pressure")  # UVLMParams.load_form
WAKE_SUMMATIONS = ("auto", "direct", "tree")  # UVLMParams.wake_summation (uvlm.treecode)
TREE_SUMMATION_PAIRS = 200_000_000  # measured crossover, 1.5e8-2.8e8 pairs (8 500-11 600 wake panels) in two runs
CONTROL_KINDS = ("flap", "all_moving")  # Surface.control_kind
STEADY_WAKES = ("finite", "semi_infinite")  # UVLMParams.steady_wake
SPECTRA = ("von_karman", "dryden")  # Turbulence.spectrum


@dataclass(frozen=True)
class Surface:
    """One lifting surface: M x N vortex rings on rigid chordwise sections (Eq. 33).

    node_indices : (N+1,) int   beam nodes carrying the N+1 spanwise lattice lines
    xi_a         : (N+1, M+1, 3) m  chordwise lattice points relative to their beam node,
                   in a components of the reference configuration (reference Psi = 0,
                   so xi_B = xi_a); point 0 is the leading edge, M the trailing edge.
    control_index: index into ``UVLMInputs.delta`` of the control of this surface, -1 none
    control_kind : 'flap': the points aft of the chordwise point ``hinge_index`` rotate by
                   delta about the local spanwise hinge line through it; 'all_moving': every
                   point rotates by delta about the hinge line through the chord-line points
                   at ``hinge_fraction`` (positive: trailing edge down for a surface whose
                   lines run along +y_a)
    hinge_index  : flap: chordwise point of the hinge line
    hinge_fraction : all_moving: hinge at this fraction of the chord (leading to trailing edge)
    ref_area, ref_chord : m^2, m for CL, CDi, CM (default: planform area, mean chord)
    """
    name: str
    node_indices: np.ndarray
    xi_a: np.ndarray
    control_index: int = -1
    control_kind: str = "flap"
    hinge_index: int = 0
    hinge_fraction: float = 0.25
    ref_area: float = 0.0
    ref_chord: float = 0.0

    @property
    def M(self):
        return self.xi_a.shape[1] - 1

    @property
    def N(self):
        return self.xi_a.shape[0] - 1


@dataclass(frozen=True)
class Gust:
    """Discrete gust frozen in the air (moves with the free stream).

    Penetration depth of point x_G at time t: d = x0 - e_x . (x_G - u_inf_G t).
    '1-cos': w = amplitude/2 (1 - cos(2 pi d/length)) for 0 <= d <= length;
    'sharp': w = amplitude for d >= 0. Velocity w * direction_G [m/s].
    """
    kind: str = "1-cos"
    length: float = 10.0
    amplitude: float = 1.0
    x0: float = 0.0
    direction_G: tuple = (0.0, 0.0, 1.0)


@dataclass(frozen=True)
class Turbulence:
    """Continuous turbulence frozen in the air (Taylor's hypothesis), uvlm.turbulence.

    A Gaussian field with the spectra of MIL-F-8785C, components u, v, w along the axes
    x_T (the free stream), y_T, z_T of the field frame T (= G at alpha = beta = 0),
    tabulated on a grid that moves with the air and generated from ``seed``.
    spectrum     : 'von_karman' or 'dryden'
    sigma        : (sigma_u, sigma_v, sigma_w) m/s, the intensities
    length_scale : (L_u, L_v, L_w) m, the L of each component's MIL-F-8785C formula
    seed         : numpy Generator seed, 0 <= seed < 2**31
    dx, n_x      : m grid step along x_T and number of points (even); the field is periodic
                   in x_T with period n_x dx
    y_range, n_y : (y_min, y_max) m of the points across (y_T), their number (1: one line)
    z_range, n_z : likewise along z_T; outside the ranges the field is held at the edge
    """
    spectrum: str = "von_karman"
    sigma: tuple = (1.0, 1.0, 1.0)
    length_scale: tuple = (762.0, 762.0, 762.0)
    seed: int = 0
    dx: float = 0.5
    n_x: int = 16384
    y_range: tuple = (-1.0, 1.0)
    n_y: int = 3
    z_range: tuple = (0.0, 0.0)
    n_z: int = 1

    def validate(self):
        """Raise ValueError naming the first bad field."""
        if self.spectrum not in SPECTRA:
            raise ValueError(f"turbulence spectrum must be one of {', '.join(map(repr, SPECTRA))}, "
                             f"got {self.spectrum!r}")
        sigma = finite_array("turbulence sigma", self.sigma, (3,))
        if np.any(sigma < 0):
            raise ValueError(f"turbulence sigma must be >= 0, got {tuple(sigma)}")
        L = finite_array("turbulence length_scale", self.length_scale, (3,))
        if np.any(L <= 0):
            raise ValueError(f"turbulence length_scale must be > 0, got {tuple(L)}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or not 0 <= self.seed < 2**31:
            raise ValueError(f"turbulence seed must be an integer in [0, 2**31), got {self.seed!r}")
        finite_number("turbulence dx", self.dx, positive=True)
        for name in ("n_x", "n_y", "n_z"):
            n = getattr(self, name)
            if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
                raise ValueError(f"turbulence {name} must be an integer >= 1, got {n!r}")
        if self.n_x % 2 or self.n_x < 4:
            raise ValueError(f"turbulence n_x must be even and >= 4, got {self.n_x}")
        if self.n_x * self.dx < 4 * L.max():
            raise ValueError(f"turbulence period n_x dx = {self.n_x * self.dx:g} m must be >= 4 x the largest "
                             f"length_scale ({L.max():g} m): raise n_x")
        for name in ("y_range", "z_range"):
            lo, hi = finite_array(f"turbulence {name}", getattr(self, name), (2,))
            if hi < lo or (hi == lo) != (getattr(self, "n_" + name[0]) == 1):
                raise ValueError(f"turbulence {name} must be increasing, and a single value exactly when "
                                 f"n_{name[0]} = 1, got {getattr(self, name)}")
        if self.n_x * self.n_y * self.n_z > 2**24:
            raise ValueError(f"turbulence grid of {self.n_x} x {self.n_y} x {self.n_z} points is too large "
                             f"(limit 2**24): coarsen dx or the lateral spacing")


@dataclass(frozen=True)
class UVLMParams:
    """Model data and settings.

    R0_a        : (n_nodes, 3) m  reference beam node positions (default inputs)
    rho         : kg/m^3  reference density: the linear model's (uvlm.linear) and the start of
                  UVLMInputs.rho (``at_rest``, the FMU's input); the loads use UVLMInputs.rho
    V_inf, alpha, beta : free stream in G, u_inf_G = V_inf (cos a cos b, -sin b, sin a cos b)
    wake_rows   : rows kept per surface (truncation, preallocated)
    steady_wake : the wake of the steady solution (UVLM.solve_steady): 'finite', the wake_rows rows of
                  |V| dt that ``step`` keeps (the steady solution is the fixed point of ``step``), or
                  'semi_infinite' (the last line far downstream: a wake of infinite length)
    free_wake   : convect wake corners with induced velocities (Eq. 5) or free stream
    core_radius : m, Vatistas core of every segment
    epsilon     : time-integration point of Eq. (2), geometry X_b^(n+eps) in A_b, A_w, W_b
    second_order_Gamma_dot : dGamma_b/dt by BDF2 (True) or first-order backward difference
    load_form   : 'kutta_joukowski' (Kutta-Joukowski force on every bound segment plus the
                  dGamma/dt term, Simpson, Palacios & Murua 2013) or 'pressure' (panel pressure
                  jump, Eqs. 7-9); loads.py
    wake_summation : the free wake's corner velocities (Eq. 5) by 'direct' Biot-Savart summation,
                  'tree' (uvlm.treecode) or 'auto': the tree when (corners) x (segments) >=
                  tree_summation_pairs
    tree_summation_pairs : target-segment pairs from which 'auto' uses the tree (the measured crossover)
    gust        : Gust or None
    turbulence  : Turbulence or None (continuous turbulence, added to the gust)
    ref_point_a : (3,) m  moment reference of CM (the total moments are about the a origin)
    symmetry    : a half model: the surfaces lie in y_a >= 0 and the plane y = 0 mirrors them
                  (uvlm.symmetry); resultants and coefficients are the whole vehicle's, ref_area the
                  whole surface's (surface and image)
    """
    surfaces: tuple
    R0_a: np.ndarray
    rho: float = 1.225
    V_inf: float = 10.0
    alpha: float = 0.0
    beta: float = 0.0
    wake_rows: int = 100
    steady_wake: str = "finite"
    free_wake: bool = False
    core_radius: float = 1e-4
    epsilon: float = 1.0
    second_order_Gamma_dot: bool = True
    load_form: str = "kutta_joukowski"
    wake_summation: str = "auto"
    tree_summation_pairs: int = TREE_SUMMATION_PAIRS
    gust: Gust = None
    turbulence: Turbulence = None
    ref_point_a: np.ndarray = field(default_factory=lambda: np.zeros(3))
    symmetry: bool = False

    @property
    def n_nodes(self):
        return self.R0_a.shape[0]

    @property
    def n_controls(self):
        return 1 + max([s.control_index for s in self.surfaces] + [-1])

    @property
    def gusts(self):
        """The air's disturbances (gust, turbulence) that are set: what uvlm.gust evaluates."""
        return tuple(g for g in (self.gust, self.turbulence) if g is not None)

    @property
    def u_inf_G(self):
        ca, sa, cb, sb = np.cos(self.alpha), np.sin(self.alpha), np.cos(self.beta), np.sin(self.beta)
        return self.V_inf * np.array([ca * cb, -sb, sa * cb])

    def validate(self):
        """Raise ValueError naming the first bad parameter."""
        finite_array("R0_a", self.R0_a, (None, 3))
        for name in ("rho", "V_inf", "alpha", "beta", "core_radius", "epsilon"):
            if not np.isfinite(getattr(self, name)):
                raise ValueError(f"{name} is not finite")
        if self.rho <= 0:
            raise ValueError("rho must be positive")
        if int(self.wake_rows) < 1:
            raise ValueError("wake_rows must be >= 1")
        if not 0.0 <= self.epsilon <= 1.0:
            raise ValueError("epsilon must lie in [0, 1]")
        if self.core_radius < 0:
            raise ValueError("core_radius must be >= 0")
        if self.steady_wake not in STEADY_WAKES:
            raise ValueError(f"steady_wake must be one of {', '.join(map(repr, STEADY_WAKES))}, "
                             f"got {self.steady_wake!r}")
        if self.load_form not in LOAD_FORMS:
            raise ValueError(f"load_form must be one of {', '.join(map(repr, LOAD_FORMS))}, got {self.load_form!r}")
        if self.wake_summation not in WAKE_SUMMATIONS:
            raise ValueError(f"wake_summation must be one of {', '.join(map(repr, WAKE_SUMMATIONS))}, "
                             f"got {self.wake_summation!r}")
        if not int(self.tree_summation_pairs) >= 0:
            raise ValueError(f"tree_summation_pairs must be >= 0, got {self.tree_summation_pairs}")
        if not self.surfaces:
            raise ValueError("at least one surface is needed")
        for s in self.surfaces:
            xi = finite_array(f"surface {s.name!r} xi_a", s.xi_a, (None, None, 3))
            if xi.shape[0] < 2 or xi.shape[1] < 2:
                raise ValueError(f"surface {s.name!r} needs M >= 1 and N >= 1")
            nodes = np.asarray(s.node_indices)
            if nodes.shape != (xi.shape[0],) or nodes.min() < 0 or nodes.max() >= self.n_nodes:
                raise ValueError(f"surface {s.name!r} node_indices must be {xi.shape[0]} valid node numbers")
            chord = np.linalg.norm(xi[:, -1] - xi[:, 0], axis=-1)
            if np.any(chord <= 0):
                raise ValueError(f"surface {s.name!r} has zero chord at section(s) {np.flatnonzero(chord <= 0)}")
            if s.control_kind not in CONTROL_KINDS:
                raise ValueError(f"surface {s.name!r} control_kind must be one of "
                                 f"{', '.join(map(repr, CONTROL_KINDS))}, got {s.control_kind!r}")
            if not 0 <= s.hinge_index <= s.M:
                raise ValueError(f"surface {s.name!r} hinge_index out of range")
            if not np.isfinite(s.hinge_fraction):
                raise ValueError(f"surface {s.name!r} hinge_fraction is not finite")
            if not (np.isfinite(s.ref_area) and s.ref_area >= 0 and np.isfinite(s.ref_chord) and s.ref_chord >= 0):
                raise ValueError(f"surface {s.name!r} ref_area and ref_chord must be finite and >= 0 (0: default)")
            if s.control_index < -1:
                raise ValueError(f"surface {s.name!r} control_index must be >= -1 (-1: no control), "
                                 f"got {s.control_index}")
        finite_array("ref_point_a", self.ref_point_a, (3,))
        if self.gust is not None:
            for name in ("length", "amplitude", "x0"):
                if not np.isfinite(getattr(self.gust, name)):
                    raise ValueError(f"gust {name} is not finite")
            if self.gust.kind not in ("1-cos", "sharp"):
                raise ValueError(f"gust kind must be '1-cos' or 'sharp', got {self.gust.kind!r}")
            if self.gust.kind == "1-cos" and not self.gust.length > 0:
                raise ValueError("gust length must be positive")
            finite_array("gust direction_G", self.gust.direction_G, (3,))
        if self.turbulence is not None:
            self.turbulence.validate()
        if self.symmetry:
            check_symmetry(self)


@dataclass(frozen=True)
class UVLMDocument:
    """The uvlm unit's model data, all its FMU carries (JSON by ``sharpfmu.uvlm.io``).

    name         : model name (the case's)
    params       : UVLMParams: surfaces on the reference beam nodes R0_a, the defaults of the
                   flight condition, wake and gust (its direction; None: no gust)
    step_size    : s  communication step: the FMU's DefaultExperiment stepSize and the wake
                   panel step of its steady start (dt ~ c/(M V_inf))
    controls     : control-surface names, in the order of ``UVLMInputs.delta`` (Surface.control_index)
    delta_trim   : rad  trim deflection per control (the start values of the FMU's inputs delta_NAME)
    steady_start : start from the steady solution of the initial inputs (else from rest, no wake)
    stop_time    : s  the end time of the case's run (the FMU's DefaultExperiment stopTime), or None
    """
    name: str
    params: UVLMParams
    step_size: float
    controls: tuple = ()
    delta_trim: tuple = ()
    steady_start: bool = False
    stop_time: float | None = None

    def validate(self):
        """Raise ValueError naming the first bad field."""
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"name must be a non-empty string, got {self.name!r}")
        if not (np.isfinite(self.step_size) and self.step_size > 0):
            raise ValueError(f"step_size must be positive and finite, got {self.step_size}")
        if self.stop_time is not None and not (np.isfinite(self.stop_time) and self.stop_time > 0):
            raise ValueError(f"stop_time must be positive and finite, got {self.stop_time}")
        self.params.validate()
        for c in self.controls:
            if not (isinstance(c, str) and c.isidentifier()):
                raise ValueError(f"controls: {c!r} is not an identifier (it names the input delta_{c})")
        if len(set(self.controls)) != len(self.controls):
            raise ValueError(f"controls: duplicate names in {list(self.controls)}")
        if len(self.controls) != self.params.n_controls:
            raise ValueError(f"controls: {len(self.controls)} names for the {self.params.n_controls} "
                             "control indices of the surfaces")
        if len(self.delta_trim) != len(self.controls) or not np.all(np.isfinite(self.delta_trim)):
            raise ValueError(f"delta_trim: expected {len(self.controls)} finite deflections (one per control), "
                             f"got {list(self.delta_trim)}")


@dataclass
class UVLMInputs:
    """Inputs at the end of a step.

    R_a, Psi       : (n_nodes, 3) beam node positions [m] and CRVs (a -> B)
    R_a_dot, Psi_dot : (n_nodes, 3) their time derivatives [m/s, 1/s]
    v_a, omega_a   : (3,) body-frame origin velocity [m/s] and angular velocity [rad/s], in a
    quat           : (4,) a-frame orientation in G (scalar first, C^{Ga} of Eq. 29)
    p_G            : (3,) m  a-frame origin in G
    delta          : (n_controls,) rad  control-surface deflections
    delta_dot      : (n_controls,) rad/s  their rates (the control's surface velocity,
                     lattice.control_rate_velocity); None: zero (deflections held)
    rho            : kg/m^3  air density (the loads, Eqs. 7-8, scale with it; the circulation does not)
    v_gust_G       : (3,) m/s  gust velocity in G, uniform in space: added to the free stream at
                     the lattice and at the wake corners (the air mass moves with it), on top of
                     the prescribed gust field; held over the step
    """
    R_a: np.ndarray
    Psi: np.ndarray
    R_a_dot: np.ndarray
    Psi_dot: np.ndarray
    v_a: np.ndarray
    omega_a: np.ndarray
    quat: np.ndarray
    p_G: np.ndarray
    delta: np.ndarray
    rho: float
    v_gust_G: np.ndarray
    delta_dot: np.ndarray | None = None

    @classmethod
    def at_rest(cls, params, **overrides):
        """Undeformed, non-moving structure at the origin in still air (no uniform gust) of
        density params.rho; fields overridable by keyword."""
        n = params.n_nodes
        values = dict(R_a=params.R0_a.copy(), Psi=np.zeros((n, 3)), R_a_dot=np.zeros((n, 3)),
                      Psi_dot=np.zeros((n, 3)), v_a=np.zeros(3), omega_a=np.zeros(3),
                      quat=np.array([1.0, 0, 0, 0]), p_G=np.zeros(3), delta=np.zeros(params.n_controls),
                      delta_dot=np.zeros(params.n_controls), rho=params.rho, v_gust_G=np.zeros(3))
        values.update(overrides)
        return cls(**values)

    def validated(self, params):
        """Copy with float arrays of the right shapes, or ValueError naming the bad input."""
        n = params.n_nodes
        shapes = dict(R_a=(n, 3), Psi=(n, 3), R_a_dot=(n, 3), Psi_dot=(n, 3), v_a=(3,),
                      omega_a=(3,), quat=(4,), p_G=(3,), delta=(params.n_controls,), v_gust_G=(3,),
                      delta_dot=(params.n_controls,))
        given = {k: getattr(self, k) for k in shapes}
        if given["delta_dot"] is None:
            given["delta_dot"] = np.zeros(params.n_controls)
        out = UVLMInputs(**{k: finite_array(k, v, shapes[k]) for k, v in given.items()},
                         rho=finite_number("rho", self.rho, positive=True))
        norm = np.linalg.norm(out.quat)
        if abs(norm - 1.0) > 1e-6:
            raise ValueError(f"quat must be a unit quaternion, |quat| = {norm}")
        return out


@dataclass
class UVLMOutputs:
    """Outputs at the end of a step.

    F_a, M_a             : (n_nodes, 3) nodal forces [N] and moments about the node [N m], a (Eq. 36)
    F_total_a, M_total_a : (3,) resultant force and moment about the a origin, a
    F_total_G, M_total_G : (3,) the same in G components
    CL, CDi, CY, CM      : (n_surfaces,) per-surface coefficients in wind axes (CM about ref_point_a)
    F_panel_G            : (n_panels, 3) N  panel forces (Eq. 35), surfaces concatenated, (M, N) C-order;
                           Kutta-Joukowski: the spanwise segment's and the unsteady term plus half of
                           each chordwise segment beside the panel (all of a tip's; loads.panel_share)
    Gamma_b              : (n_panels,) m^2/s  bound ring circulations
    Gamma_w_total        : m^2/s  sum of wake ring circulations (all surfaces)
    """
    F_a: np.ndarray
    M_a: np.ndarray
    F_total_a: np.ndarray
    M_total_a: np.ndarray
    F_total_G: np.ndarray
    M_total_G: np.ndarray
    CL: np.ndarray
    CDi: np.ndarray
    CY: np.ndarray
    CM: np.ndarray
    F_panel_G: np.ndarray
    Gamma_b: np.ndarray
    Gamma_w_total: float
