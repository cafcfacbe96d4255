"""The master's settings, each default in one place: the dataclasses the case file's
``[study.*]`` tables parse into (sharpfmu.master.case.study), the analyses and the CLI use.

Nothing here imports an analysis, a study or the co-simulation, so sharpfmu.master.case
can hold these settings without loading the analyses.
"""
from dataclasses import dataclass

import numpy as np

# ---- coupled time-domain simulation (sharpfmu.master.cosim, studies.simulate) -----------------
SCHEME_NAMES = ("jacobi", "gauss-seidel", "strong")  # the keys of sharpfmu.master.cosim.SCHEMES
SIMULATE_STARTS = ("rest", "trim", "linear_trim")


@dataclass(frozen=True)
class SimulateSettings:
    """Coupled time-domain run of the case's FMUs (sharpfmu.master.studies.simulate): coupling
    ``scheme``, step ``dt`` and ``t_end`` [s] (None: those of [study.dynamic]; dt else
    sharpfmu.master.build.communication_step), strong coupling to a relative load residual ``tolerance`` within ``max_passes``, the
    structural ``predictor``, ParaView files every ``vtk_every`` steps (0: none); ``start``: from
    rest, or trimmed first (``"trim"``: nonlinear, ``"linear_trim"``: linear; [study.trim]
    settings) in level flight at the run's sigma; ``redo_strong``: a loose step that diverges
    (a unit rejects it, a non-finite value on a link, or a load jump above ``load_jump`` times
    the largest load so far: sharpfmu.master.cosim.redo) is redone strong from the states at t.
    The defaults of the coupled system, the schemes and ``sharpfmu simulate``."""
    scheme: str = "gauss-seidel"
    dt: float | None = None
    t_end: float | None = None
    tolerance: float = 1e-6
    max_passes: int = 20
    predictor: bool = True
    vtk_every: int = 0
    start: str = "rest"
    redo_strong: bool = True
    load_jump: float = 1.5

    @classmethod
    def from_table(cls, t):
        optional = {k: t.real(k, positive=True, unit="s") if t.has(k) else None for k in ("dt", "t_end")}
        return cls(scheme=t.string("scheme", cls.scheme, choices=SCHEME_NAMES), **optional,
                   tolerance=t.real("tolerance", cls.tolerance, positive=True),
                   max_passes=t.integer("max_passes", cls.max_passes, minimum=1),
                   predictor=t.boolean("predictor", cls.predictor),
                   vtk_every=t.integer("vtk_every", cls.vtk_every, minimum=0),
                   start=t.string("start", cls.start, choices=SIMULATE_STARTS),
                   redo_strong=t.boolean("redo_strong", cls.redo_strong),
                   load_jump=t.real("load_jump", cls.load_jump, positive=True))


def tip_node(case, tip=None) -> int:
    """Node recorded as R_tip (the beam FMU's output, the studies' tip): ``tip`` (a node
    reference of the case, or a node index already resolved), else the node of the case's
    first load, else the last node."""
    if isinstance(tip, (int, np.integer)):
        return int(tip) % case.structure.n_nodes
    if tip is not None:
        return case.node(tip)
    return case.loads[0].node if case.loads else case.structure.n_nodes - 1


# ---- static aeroelastic solution (sharpfmu.master.analyses.aeroelastic) -----------------------
AEROELASTIC_METHODS = ("fixed_point", "newton")


@dataclass(frozen=True)
class AeroelasticSettings:
    """``method`` "fixed_point" or "newton" to ``|L_aero(state) - L_applied| <= tolerance |L_aero|``
    within ``max_iterations`` (beam solves, resp. 1 + Newton steps); fixed point: first
    relaxation factor ``relaxation`` (then Aitken's when ``aitken``); the first beam solve in
    ``load_steps`` increments; beam Newton ``beam_tolerance``."""
    tolerance: float = 1e-6
    max_iterations: int = 50
    relaxation: float = 0.5
    aitken: bool = True
    load_steps: int = 1
    beam_tolerance: float = 1e-9
    method: str = "newton"

    def __post_init__(self):
        if self.method not in AEROELASTIC_METHODS:
            raise ValueError(f"method: expected one of {AEROELASTIC_METHODS}, got {self.method!r}")

    @classmethod
    def from_table(cls, t):
        relaxation = t.real("relaxation", cls.relaxation, positive=True)
        if relaxation > 1:
            raise t.error("relaxation", f"must lie in (0, 1], got {relaxation}")
        return cls(tolerance=t.real("tolerance", cls.tolerance, positive=True),
                   max_iterations=t.integer("max_iterations", cls.max_iterations, minimum=1),
                   relaxation=relaxation, aitken=t.boolean("aitken", cls.aitken),
                   load_steps=t.integer("load_steps", cls.load_steps, minimum=1),
                   beam_tolerance=t.real("beam_tolerance", cls.beam_tolerance, positive=True),
                   method=t.string("method", cls.method, choices=AEROELASTIC_METHODS))


# ---- trim (sharpfmu.master.analyses.trim) ---------------------------------------------------
@dataclass(frozen=True)
class TrimSettings:
    """Newton to ``|residual| <= tolerance`` (forces / W, moment / (W c)) within
    ``max_iterations``; forward-difference steps ``fd_step`` on (alpha [rad], delta [rad],
    T / W); no trim outside |alpha| <= ``alpha_max``, |delta| <= ``delta_max`` [rad];
    ``tip``: node reference of the wing tip (default: the node of the first surface
    farthest from the reference node); ``sigma``: stiffness scales of a sweep (empty: the
    run's); ``variants``: "linear" and/or "nonlinear"."""
    tolerance: float = 1e-5
    max_iterations: int = 20
    fd_step: float = 1e-4
    alpha_max: float = np.radians(20.0)
    delta_max: float = np.radians(30.0)
    tip: str | None = None
    sigma: tuple = ()
    variants: tuple = ("nonlinear",)

    @classmethod
    def from_table(cls, t):
        sigma = t.raw("sigma", [])
        if not isinstance(sigma, list) or not all(isinstance(s, (int, float)) and s > 0 for s in sigma):
            raise t.error("sigma", f"expected a list of stiffness scales > 0, got {sigma!r}")
        variants = t.raw("variants", list(cls.variants))
        if (not isinstance(variants, list) or not variants or len(set(variants)) != len(variants)
                or any(v not in ("linear", "nonlinear") for v in variants)):
            raise t.error("variants", f"expected a list of distinct 'linear', 'nonlinear', got {variants!r}")
        return cls(tolerance=t.real("tolerance", cls.tolerance, positive=True),
                   max_iterations=t.integer("max_iterations", cls.max_iterations, minimum=1),
                   fd_step=t.real("fd_step", cls.fd_step, positive=True),
                   alpha_max=t.real("alpha_max", cls.alpha_max, positive=True, unit="rad"),
                   delta_max=t.real("delta_max", cls.delta_max, positive=True, unit="rad"),
                   tip=t.string("tip") if t.has("tip") else None,
                   sigma=tuple(float(s) for s in sigma), variants=tuple(variants))


# ---- linear stability (sharpfmu.master.analyses.linear) -------------------------------------
VARIANTS = ("undeformed", "linear", "nonlinear")  # references of a free aircraft (analyses.linear.aircraft)
REFERENCES = ("undeformed", "static")  # clamped cases: sharpfmu.master.analyses.linear.build.clamped_reference
FLUTTER_METHODS = ("arpack", "track")  # flutter_search's eigenvalues at every speed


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
                   method=t.string("method", cls.method, choices=FLUTTER_METHODS),
                   mode_shape=t.boolean("mode_shape", cls.mode_shape))


