"""Parameters, inputs and outputs of the flight dynamics (OpenFAST-like explicit p / u / y).

``FlightParams`` is everything the unit needs (its parameter document, flightdyn/io.py):
the mode, atmosphere, command channels (``Channel``: name, trim, ``Schedule``), engine
geometry, rigid body, initial state and gravity. ``FlightInputs`` holds the inputs of one
step, ``FlightOutputs`` the outputs at its end. Frames: G inertial (z up), a body frame;
every array name carries its frame. SI units.
"""
from dataclasses import dataclass, field
import numpy as np

from sharpfmu.common.validation import finite_array, finite_number, flag
from sharpfmu.flightdyn.atmosphere import Atmosphere
from sharpfmu.flightdyn.kinematics import Inertial
from sharpfmu.flightdyn.propulsion import Propulsion
from sharpfmu.flightdyn.rigid_body import RigidBodyParams, RigidState
from sharpfmu.flightdyn.schedules import KINDS, Commands

DYNAMICS = ("flexible", "rigid")  # frame a from the beam / from the rigid 6-DOF


def _array(name, value, shape) -> np.ndarray:
    """``value`` as a finite float array of ``shape``, or ValueError naming ``name``."""
    try:
        return finite_array(name, value, shape)
    except (TypeError, ValueError) as exc:
        if str(exc).startswith(f"{name}:"):
            raise
        raise ValueError(f"{name}: expected numbers of shape {tuple(shape)}, got {value!r}") from None


@dataclass(frozen=True)
class Schedule:
    """``kind`` (one of schedules.KINDS), ``amplitude`` A (rad or N), ``start`` t0 [s], ``duration`` T [s] > 0."""
    kind: str = "none"
    amplitude: float = 0.0
    start: float = 0.0
    duration: float = 1.0

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"kind: {self.kind!r} is not one of {', '.join(KINDS)}")
        for name in ("amplitude", "start", "duration"):
            object.__setattr__(self, name, finite_number(name, getattr(self, name), positive=name == "duration"))


@dataclass(frozen=True)
class Channel:
    """One named command channel (a control surface [rad] or an engine [N]): trim value and schedule."""
    name: str
    trim: float = 0.0
    schedule: Schedule = Schedule()

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"name: expected a non-empty string, got {self.name!r}")
        object.__setattr__(self, "trim", finite_number("trim", self.trim))
        if not isinstance(self.schedule, Schedule):
            raise ValueError(f"schedule: expected a Schedule, got {type(self.schedule).__name__}")


def commands(channels) -> Commands:
    """Commands of a sequence of Channel, in that order."""
    return Commands(trim=[c.trim for c in channels], kind=[KINDS.index(c.schedule.kind) for c in channels],
                    amplitude=[c.schedule.amplitude for c in channels], t0=[c.schedule.start for c in channels],
                    duration=[c.schedule.duration for c in channels])


@dataclass(frozen=True)
class FlightParams:
    """The flight-dynamics unit's data.

    case              : name of the case the unit was built for
    dynamics          : "flexible" (frame a moves as the beam computes) or "rigid" (rigid 6-DOF)
    step_size         : s  communication step (the FMU's DefaultExperiment)
    altitude_0        : m  geometric altitude of the origin of G
    rho               : kg/m3  constant density, or None for the ISA at altitude_0 + p_G,z
    controls          : Channel per control surface [rad]
    propulsion        : Channel per engine [N]
    engine_position_a : (k, 3) m  engine positions in a (from the origin of a)
    engine_direction_a: (k, 3)  thrust directions in a (normalised by Propulsion)
    rigid_body        : RigidBodyParams (needed by the rigid mode) or None
    v_a_0, omega_a_0  : (3,) m/s, rad/s  initial motion of a, in a (rigid mode)
    attitude_0        : (3,) rad  initial Euler angles 3-2-1 (roll, pitch, yaw) of a in G (rigid mode)
    p_G_0             : (3,) m  initial position of the origin of a in G (rigid mode)
    gravity, g_G      : apply the gravitational acceleration g_G [m/s2] in G (rigid mode)
    stop_time         : s  end time of the case's run (the FMU's DefaultExperiment stopTime), or None
    """
    case: str
    dynamics: str
    step_size: float
    altitude_0: float = 0.0
    rho: float | None = None
    controls: tuple = ()
    propulsion: tuple = ()
    engine_position_a: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    engine_direction_a: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    rigid_body: RigidBodyParams | None = None
    v_a_0: np.ndarray = field(default_factory=lambda: np.zeros(3))
    omega_a_0: np.ndarray = field(default_factory=lambda: np.zeros(3))
    attitude_0: np.ndarray = field(default_factory=lambda: np.zeros(3))
    p_G_0: np.ndarray = field(default_factory=lambda: np.zeros(3))
    gravity: bool = False
    g_G: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, -9.80665]))
    stop_time: float | None = None

    def __post_init__(self):
        """Check every field; ValueError naming the first bad one."""
        if not isinstance(self.case, str):
            raise ValueError(f"case: expected a string, got {self.case!r}")
        if self.dynamics not in DYNAMICS:
            raise ValueError(f"dynamics: {self.dynamics!r} is not one of {', '.join(DYNAMICS)}")
        object.__setattr__(self, "step_size", finite_number("step_size", self.step_size, positive=True))
        if self.stop_time is not None:
            object.__setattr__(self, "stop_time", finite_number("stop_time", self.stop_time, positive=True))
        object.__setattr__(self, "altitude_0", finite_number("altitude_0", self.altitude_0))
        if self.rho is not None:
            object.__setattr__(self, "rho", finite_number("rho", self.rho, positive=True))
        for group in ("controls", "propulsion"):
            channels = tuple(getattr(self, group))
            for k, c in enumerate(channels):
                if not isinstance(c, Channel):
                    raise ValueError(f"{group}[{k}]: expected a Channel, got {type(c).__name__}")
            names = [c.name for c in channels]
            if len(set(names)) != len(names):
                raise ValueError(f"{group}: channel names repeat: {names}")
            object.__setattr__(self, group, channels)
        k = len(self.propulsion)
        for name in ("engine_position_a", "engine_direction_a"):
            value = getattr(self, name)
            value = np.zeros((0, 3)) if k == 0 and np.size(value) == 0 else value  # [] of a JSON document
            object.__setattr__(self, name, _array(name, value, (k, 3)))
        try:
            self.propulsion_model()  # the shapes are right: only a zero direction is left to refuse
        except ValueError as exc:
            raise ValueError(f"engine_direction_a: {exc}") from None
        if self.rigid_body is not None and not isinstance(self.rigid_body, RigidBodyParams):
            raise ValueError(f"rigid_body: expected RigidBodyParams or None, got {type(self.rigid_body).__name__}")
        if self.dynamics == "rigid" and self.rigid_body is None:
            raise ValueError("rigid_body: the rigid mode needs the mass, cg and inertia (got None)")
        for name in ("v_a_0", "omega_a_0", "attitude_0", "p_G_0", "g_G"):
            object.__setattr__(self, name, _array(name, getattr(self, name), (3,)))
        object.__setattr__(self, "gravity", flag("gravity", self.gravity))
        try:
            self.atmosphere().density(self.altitude_0 + self.p_G_0[2])
        except ValueError as exc:
            raise ValueError(f"altitude_0: {exc}") from None

    @property
    def rigid(self) -> bool:
        return self.dynamics == "rigid"

    def atmosphere(self) -> Atmosphere:
        """The ISA at altitude_0 + p_G,z, or the constant rho."""
        return Atmosphere(altitude_0=self.altitude_0, rho=self.rho)

    def propulsion_model(self) -> Propulsion:
        """Thrust commands of the engines' channels at their positions and directions in a."""
        return Propulsion(thrust=commands(self.propulsion), position_a=self.engine_position_a,
                          direction_a=self.engine_direction_a)


@dataclass
class FlightInputs:
    """Inputs of one step from t to t + dt (each mode reads its own frame or load inputs).

    flexible    : v_a [m/s], omega_a [rad/s] (3,) in a, quat (4,) a -> G scalar first, p_G (3,) [m]:
                  the motion of frame a at t + dt (the beam's)
    rigid       : F_total_a [N], M_total_a [N.m] (3,): aerodynamic resultants in a about the origin
                  of a, held over the step
    both        : delta_input (n_controls,) [rad], thrust_input (n_engines,) [N]: added to the
                  trim + schedule command of each channel (a controller's), held over the step;
                  None: zero
    """
    v_a: np.ndarray = field(default_factory=lambda: np.zeros(3))
    omega_a: np.ndarray = field(default_factory=lambda: np.zeros(3))
    quat: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0, 0.0]))
    p_G: np.ndarray = field(default_factory=lambda: np.zeros(3))
    F_total_a: np.ndarray = field(default_factory=lambda: np.zeros(3))
    M_total_a: np.ndarray = field(default_factory=lambda: np.zeros(3))
    delta_input: np.ndarray | None = None
    thrust_input: np.ndarray | None = None

    def validated(self, params: "FlightParams") -> "FlightInputs":
        """Copy with finite float arrays of the right shapes for the vehicle ``params`` (None
        command inputs as zeros), or ValueError naming the bad input."""
        shapes = dict(v_a=(3,), omega_a=(3,), quat=(4,), p_G=(3,), F_total_a=(3,), M_total_a=(3,),
                      delta_input=(len(params.controls),), thrust_input=(len(params.propulsion),))
        values = {k: np.zeros(s) if getattr(self, k) is None else getattr(self, k) for k, s in shapes.items()}
        return FlightInputs(**{k: np.array(_array(k, values[k], s)) for k, s in shapes.items()})


@dataclass(frozen=True)
class FlightOutputs:
    """Outputs at the end of a step: frame motion (RigidState at that time), the commands delta
    [rad] per control and thrust [N] per engine (trim + schedule + input), the control rates
    delta_dot [rad/s], altitude [m], rho [kg/m3], Inertial, midpoint_iterations (rigid mode:
    iterations of the step; 0 otherwise)."""
    frame: RigidState
    delta: np.ndarray
    delta_dot: np.ndarray
    thrust: np.ndarray
    altitude: float
    rho: float
    inertial: Inertial
    midpoint_iterations: int = 0
