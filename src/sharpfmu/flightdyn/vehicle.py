"""The vehicle around the structure: commands, propulsion, atmosphere and, in the rigid mode, the 6-DOF.

``FlightDynamics(model, frame)`` holds the motion of frame a (a RigidState). Flexible mode
(``model.rigid`` None): ``follow(t, frame)`` takes the motion computed by the beam. Rigid
mode: ``integrate(t, dt, F_a, M_a)`` advances the RigidBody under the aerodynamic loads plus
the engines' thrust (at mid-step) and gravity. ``outputs()`` gives everything at the current
time: commands, thrust, density at altitude and the inertial quantities.
"""
from dataclasses import dataclass, field, replace

import numpy as np

from sharpfmu.flightdyn.atmosphere import Atmosphere
from sharpfmu.flightdyn.kinematics import Inertial, inertial
from sharpfmu.flightdyn.propulsion import Propulsion
from sharpfmu.flightdyn.rigid_body import RigidBody, RigidBodyParams, RigidState
from sharpfmu.flightdyn.schedules import Commands


@dataclass(frozen=True)
class FlightModel:
    """controls: Commands [rad] (one per control surface); propulsion: Propulsion; atmosphere;
    rigid: RigidBodyParams (None: flexible mode); g_G [m/s2] gravity of the rigid mode."""
    controls: Commands
    propulsion: Propulsion
    atmosphere: Atmosphere
    rigid: RigidBodyParams | None = None
    g_G: np.ndarray = field(default_factory=lambda: np.zeros(3))


@dataclass(frozen=True)
class FlightOutputs:
    """Frame motion (RigidState), delta [rad], thrust [N], altitude [m], rho [kg/m3], Inertial."""
    frame: RigidState
    delta: np.ndarray
    thrust: np.ndarray
    altitude: float
    rho: float
    inertial: Inertial


class FlightDynamics:
    """Flight-dynamics library object: copy it whole to save and restore its state."""

    def __init__(self, model: FlightModel, frame: RigidState):
        self.model = model
        self.body = None if model.rigid is None else RigidBody(model.rigid, replace(frame), model.g_G)
        self.frame = frame

    @property
    def t(self) -> float:
        return self.frame.t

    def follow(self, t: float, frame: RigidState):
        """Flexible mode: frame a moves as given (the beam's v_a, omega_a, quat, p_G at time t)."""
        self.frame = replace(frame, t=t)

    def integrate(self, t: float, dt: float, F_a, M_a):
        """Rigid mode: advance from t to t + dt under F_a, M_a (in a, about its origin, held) + thrust + gravity."""
        F_T, M_T = self.model.propulsion.loads_a(t + 0.5 * dt)
        self.body.state = replace(self.body.state, t=t)
        self.frame = self.body.step(dt, np.asarray(F_a) + F_T, np.asarray(M_a) + M_T)

    def outputs(self) -> FlightOutputs:
        f, m = self.frame, self.model
        altitude = m.atmosphere.altitude_0 + float(f.p_G[2])
        return FlightOutputs(frame=f, delta=m.controls.values(f.t), thrust=m.propulsion.thrust_at(f.t),
                             altitude=altitude, rho=m.atmosphere.density(altitude),
                             inertial=inertial(f.v_a, f.omega_a, f.quat))
