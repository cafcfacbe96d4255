"""Parameters, inputs and outputs of the beam unit (OpenFAST-like explicit p / u / y, as sharpfmu.uvlm).

``BeamParams`` is everything the unit needs (written and read by sharpfmu.beam.io);
``BeamInputs`` what changes from step to step; ``BeamOutputs`` what a step gives back.
Frames: G inertial, a body frame, B node triad. SI units. Bad values raise ValueError
naming the field.
"""
from dataclasses import dataclass, field

import numpy as np

from sharpfmu.beam.dynamic import NewmarkSettings
from sharpfmu.beam.histories import Constant, HISTORY_KINDS
from sharpfmu.beam.loads import Engine, Gravity, NodalLoad
from sharpfmu.beam.model import BeamModel
from sharpfmu.beam.newton import NewtonSettings
from sharpfmu.common.validation import finite_array, finite_number, flag, index


@dataclass(frozen=True)
class StaticStart:
    """Start a clamped structure from its static equilibrium under the loads at t = 0 (``enabled``):
    the full load in ``load_steps`` increments, Newton to ``newton`` (solve_static)."""
    enabled: bool = False
    load_steps: int = 10
    newton: NewtonSettings = NewtonSettings(tol=1e-6, max_iter=50)

    def __post_init__(self):
        flag("enabled", self.enabled)
        index("load_steps", self.load_steps, minimum=1)


@dataclass(frozen=True)
class BeamParams:
    """Model data and settings of one beam unit.

    model        : BeamModel, unscaled (lumped masses, clamped nodes, sigma_scaled mask; its
                   ``name`` is the case name)
    sigma        : stiffness scale applied with BeamModel.scaled (Table 4)
    free_flight  : frame a attached to the reference node ``model.clamped[0]``, v_a and omega_a
                   unknowns (Eqs. 27-29); else the structure is clamped in a prescribed frame a
    loads        : NodalLoads, each times its history in ``histories`` {name: history}, applied
                   at the end of every step when ``case_loads``
    engines      : Engines, follower thrust (``BeamInputs.thrust`` per engine)
    gravity      : Gravity (g_G applied when enabled)
    newmark      : NewmarkSettings of every step (Eqs. 31-32)
    static_start : StaticStart (clamped structures)
    tip_node     : node reported as the tip (R_tip_a, R_tip_G); None: the last node
    step_size    : s, the communication step the unit is built for
    stop_time    : s, the end time of the case's run (the FMU's DefaultExperiment stopTime), or None
    """
    model: BeamModel
    sigma: float = 1.0
    free_flight: bool = False
    loads: tuple = ()
    histories: dict = field(default_factory=lambda: {"constant": Constant()})
    engines: tuple = ()
    gravity: Gravity = Gravity()
    case_loads: bool = True
    newmark: NewmarkSettings = NewmarkSettings()
    static_start: StaticStart = StaticStart()
    tip_node: int | None = None
    step_size: float = 0.01
    stop_time: float | None = None

    def __post_init__(self):
        if not isinstance(self.model, BeamModel):
            raise ValueError(f"model: expected a BeamModel, got {type(self.model).__name__}")
        n = self.model.n_nodes
        finite_number("sigma", self.sigma, positive=True)
        flag("free_flight", self.free_flight)
        flag("case_loads", self.case_loads)
        if self.free_flight and not self.model.clamped:
            raise ValueError("free_flight: needs a reference node in model.clamped to attach frame a to")
        for name, value in self.histories.items():
            if not isinstance(name, str) or type(value) not in HISTORY_KINDS.values():
                raise ValueError(f"histories.{name}: expected a load history, got {type(value).__name__}")
        for k, load in enumerate(self.loads):
            if not isinstance(load, NodalLoad):
                raise ValueError(f"loads[{k}]: expected a NodalLoad, got {type(load).__name__}")
            if load.node >= n:
                raise ValueError(f"loads[{k}].node: no node {load.node} (the model has {n})")
            if load.history not in self.histories:
                raise ValueError(f"loads[{k}].history: unknown history {load.history!r} "
                                 f"(histories: {sorted(self.histories)})")
        for k, engine in enumerate(self.engines):
            if not isinstance(engine, Engine):
                raise ValueError(f"engines[{k}]: expected an Engine, got {type(engine).__name__}")
            if engine.node >= n:
                raise ValueError(f"engines[{k}].node: no node {engine.node} (the model has {n})")
        for name, cls in (("gravity", Gravity), ("newmark", NewmarkSettings), ("static_start", StaticStart)):
            if not isinstance(getattr(self, name), cls):
                raise ValueError(f"{name}: expected a {cls.__name__}, got {type(getattr(self, name)).__name__}")
        if self.tip_node is None:
            object.__setattr__(self, "tip_node", n - 1)
        object.__setattr__(self, "tip_node", index("tip_node", self.tip_node, n))
        finite_number("step_size", self.step_size, positive=True)
        if self.stop_time is not None:
            finite_number("stop_time", self.stop_time, positive=True)

    @property
    def name(self):
        """The case name (``model.name``)."""
        return self.model.name

    @property
    def n_nodes(self):
        return self.model.n_nodes

    @property
    def reference_node(self):
        """The node frame a is attached to (free flight) or the first clamped node."""
        return self.model.clamped[0]


@dataclass
class BeamInputs:
    """Inputs of a step, held over it.

    F_a, M_a        : (n_nodes, 3) nodal force [N] and moment [N m], dead in a (aerodynamics)
    thrust          : (n_engines,) N per engine, follower force along the engine axis
    quat            : (4,) orientation of a in G, scalar-first a -> G (normalised here), clamped
                      structures only: orients gravity and the dead loads fixed in G
    v_a, omega_a    : (3,) prescribed velocity of the origin of a and angular velocity of a, in a
    v_a_dot, omega_a_dot : (3,) their time derivatives
    The prescribed frame motion is that at the end of the step; in free flight it is ignored
    (v_a, omega_a, quat are the unit's own states).
    """
    F_a: np.ndarray
    M_a: np.ndarray
    thrust: np.ndarray
    quat: np.ndarray
    v_a: np.ndarray
    omega_a: np.ndarray
    v_a_dot: np.ndarray
    omega_a_dot: np.ndarray

    @classmethod
    def at_rest(cls, params, **overrides):
        """No input loads, the engines at their nominal thrust, frame a at rest aligned with G;
        fields overridable by keyword."""
        n = params.n_nodes
        values = dict(F_a=np.zeros((n, 3)), M_a=np.zeros((n, 3)), thrust=np.array([e.thrust for e in params.engines]),
                      quat=np.array([1.0, 0.0, 0.0, 0.0]), v_a=np.zeros(3), omega_a=np.zeros(3),
                      v_a_dot=np.zeros(3), omega_a_dot=np.zeros(3))
        values.update(overrides)
        return cls(**values)

    def validated(self, params):
        """Copy with float arrays of the right shapes and ``quat`` normalised, or ValueError naming
        the bad input."""
        n = params.n_nodes
        shapes = dict(F_a=(n, 3), M_a=(n, 3), thrust=(len(params.engines),), quat=(4,), v_a=(3,), omega_a=(3,),
                      v_a_dot=(3,), omega_a_dot=(3,))
        out = BeamInputs(**{k: finite_array(k, getattr(self, k), s).copy() for k, s in shapes.items()})
        norm = np.linalg.norm(out.quat)
        if norm == 0.0:
            raise ValueError("quat is zero: not an orientation")
        out.quat = out.quat / norm
        return out


@dataclass
class BeamOutputs:
    """State of the unit at the end of a step.

    R_a, Psi          : (n_nodes, 3) nodal position in a [m], CRV of the node triad from its reference
    R_a_dot, Psi_dot  : (n_nodes, 3) their time derivatives
    v_a, omega_a      : (3,) motion of frame a, in a (free flight: solved; clamped: the inputs)
    quat              : (4,) orientation of a, scalar-first a -> G;  p_G : (3,) origin of a in G (Eq. 29)
    F_support_a, M_support_a : (n_clamped, 3) force and moment each clamped node receives from
                      its support, in a (clamped structures; (0, 3) in free flight)
    R_tip_a, R_tip_G  : (3,) position of the tip node in a and in G
    newton_iterations, newton_residual : Newton iterations and final relative residual of the step
    """
    R_a: np.ndarray
    Psi: np.ndarray
    R_a_dot: np.ndarray
    Psi_dot: np.ndarray
    v_a: np.ndarray
    omega_a: np.ndarray
    quat: np.ndarray
    p_G: np.ndarray
    F_support_a: np.ndarray
    M_support_a: np.ndarray
    R_tip_a: np.ndarray
    R_tip_G: np.ndarray
    newton_iterations: int
    newton_residual: float
