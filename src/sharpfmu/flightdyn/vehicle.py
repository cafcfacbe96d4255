"""The vehicle around the structure: commands, propulsion, atmosphere and, in the rigid mode, the 6-DOF.

``FlightDynamics(params, inputs0)`` holds the motion of frame a (a RigidState) and the command
inputs in its ``state``; ``step(t, dt, inputs) -> FlightOutputs`` advances it to t + dt:

* flexible (``params.dynamics`` "flexible"): frame a moves as given, the beam's v_a,
  omega_a, quat, p_G at t + dt (``inputs``; the start: ``inputs0``);
* rigid: the RigidBody (rigid_body.py, Eqs. 27-29) advances from the initial state of
  ``params`` under the held aerodynamic resultants F_total_a, M_total_a plus the engines'
  thrust at t + dt/2 and gravity.

The command of every channel (control deflection, engine thrust) is trim + schedule(t) +
input: the ``delta_input`` / ``thrust_input`` of the step (of ``inputs0`` at the start), held
over it (a controller's zero-order hold). The control rate delta_dot is the schedule's
derivative at t plus the input's change over the last step divided by its dt (the rate that
moves the surface from one step's deflection to the next). ``outputs()`` gives everything at the current time:
commands, thrust, density at altitude and the inertial quantities. ``save()``/``restore(saved)``
copy the state whole.
"""
import copy
from dataclasses import dataclass, replace

import numpy as np

from sharpfmu.flightdyn.kinematics import euler_321_to_quat, inertial
from sharpfmu.flightdyn.params import FlightInputs, FlightOutputs, FlightParams, commands
from sharpfmu.flightdyn.rigid_body import RigidBody, RigidState


@dataclass
class FlightState:
    """Everything that evolves: the motion of frame a at its time ``frame.t``, the command
    inputs held since the last step (``delta_input`` [rad], ``thrust_input`` [N]), the rate of
    delta_input over the last step [rad/s] (zero before the first) and the midpoint iterations
    of the last rigid step (0 before the first and in the flexible mode)."""
    frame: RigidState
    delta_input: np.ndarray
    thrust_input: np.ndarray
    delta_input_rate: np.ndarray
    midpoint_iterations: int = 0


class FlightDynamics:
    """Flight-dynamics library object of one vehicle (``params``: FlightParams)."""

    def __init__(self, params: FlightParams, inputs0: FlightInputs | None = None, t0: float = 0.0):
        """Start at time t0 with the command inputs of ``inputs0`` (default none: zero): flexible,
        at the frame motion of ``inputs0`` (default at rest); rigid, at the initial state of ``params``."""
        self.params = params
        self.controls = commands(params.controls)
        self.propulsion = params.propulsion_model()
        self.atmosphere = params.atmosphere()
        u = (inputs0 or FlightInputs()).validated(params)
        if params.rigid:
            p = params
            frame = RigidState(p.v_a_0.copy(), p.omega_a_0.copy(), euler_321_to_quat(p.attitude_0), p.p_G_0.copy(),
                               float(t0))
            self.body = RigidBody(p.rigid_body, frame, p.g_G if p.gravity else np.zeros(3))
        else:
            frame, self.body = self._frame(u, t0), None
        self.state = FlightState(frame, u.delta_input, u.thrust_input, np.zeros_like(u.delta_input))

    @staticmethod
    def _frame(u: FlightInputs, t: float) -> RigidState:
        """The frame motion of validated flexible-mode inputs ``u``, at time t."""
        return RigidState(u.v_a, u.omega_a, u.quat, u.p_G, float(t))

    def step(self, t: float, dt: float, inputs: FlightInputs) -> FlightOutputs:
        """Advance from t to t + dt (flexible: to the frame of ``inputs``; rigid: under its loads)."""
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be positive and finite, got {dt}")
        u = inputs.validated(self.params)
        rate = (u.delta_input - self.state.delta_input) / dt
        if self.body is None:
            self.state = FlightState(self._frame(u, t + dt), u.delta_input, u.thrust_input, rate)
            return self.outputs()
        F_T, M_T = self.propulsion.loads_a(self.propulsion.thrust_at(t + 0.5 * dt) + u.thrust_input)
        self.body.state = replace(self.state.frame, t=t)
        frame = self.body.step(dt, u.F_total_a + F_T, u.M_total_a + M_T)
        self.state = FlightState(frame, u.delta_input, u.thrust_input, rate, self.body.last_iterations)
        return self.outputs()

    def outputs(self) -> FlightOutputs:
        """Outputs at the current time (the initial ones before the first step)."""
        f, s = self.state.frame, self.state
        altitude = self.atmosphere.altitude_0 + float(f.p_G[2])
        return FlightOutputs(frame=f, delta=self.controls.values(f.t) + s.delta_input,
                             delta_dot=self.controls.rates(f.t) + s.delta_input_rate,
                             thrust=self.propulsion.thrust_at(f.t) + s.thrust_input,
                             altitude=altitude, rho=self.atmosphere.density(altitude),
                             inertial=inertial(f.v_a, f.omega_a, f.quat),
                             midpoint_iterations=s.midpoint_iterations)

    def save(self) -> FlightState:
        """A deep copy of the state (for ``restore``)."""
        return copy.deepcopy(self.state)

    def restore(self, saved: FlightState):
        """Set the state to a deep copy of ``saved`` (a state may be restored again)."""
        self.state = copy.deepcopy(saved)
