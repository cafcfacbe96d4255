"""Data of the flightdyn tests: cases/wing_tail.toml with engines and the flight sections, and
the same vehicle as FlightParams given directly."""
from pathlib import Path

import numpy as np

from sharpfmu.flightdyn import Channel, FlightParams, RigidBodyParams, Schedule

CASES = Path(__file__).resolve().parents[2] / "cases"

FLIGHT = '''
[[engines]]
name = "left"
node = "left_wing.4"
direction = [-1.0, 0.0, 0.0]
offset = [-0.5, 0.0, 0.0]
thrust = 12.0

[[engines]]
name = "right"
node = "right_wing.4"
direction = [-1.0, 0.0, 0.0]
offset = [-0.5, 0.0, 0.0]
thrust = 12.0

[flight]
altitude = 20000.0
dynamics = "{dynamics}"
attitude = [0.0, 0.05, 0.0]
v_a = [-1.0, 0.0, 0.2]
omega_a = [0.0, 0.1, 0.0]

[controls.elevator]
trim = 0.02
schedule = "doublet"
amplitude = 0.08726646259971647   # 5 deg
start = 0.01
duration = 0.02

[propulsion.right]
schedule = "step"
amplitude = 3.0
start = 0.02

[rigid_body]
mass = 30.0
cg = [0.3, 0.0, 0.05]
inertia = [[120.0, 0.0, -1.0], [0.0, 40.0, 0.0], [-1.0, 0.0, 150.0]]
'''


def write_case(tmp_path, dynamics="rigid", gravity=True):
    """Path of wing_tail.toml + FLIGHT (gravity on or off) written under tmp_path."""
    text = (CASES / "wing_tail.toml").read_text()
    text = text.replace("[gravity]\nenabled = false", f"[gravity]\nenabled = {str(gravity).lower()}")
    path = Path(tmp_path) / f"flight_{dynamics}.toml"
    path.write_text(text + FLIGHT.replace("{dynamics}", dynamics))
    return path


def library_params(dynamics="rigid", **overrides):
    """FlightParams of the FLIGHT vehicle given directly (no case file): the elevator doublet,
    the right engine stepped, the rigid body; ``overrides`` replace fields."""
    values = dict(case="flight_test", dynamics=dynamics, step_size=0.005, altitude_0=20000.0, rho=None,
                  controls=(Channel("elevator", 0.02, Schedule("doublet", 0.08726646259971647, 0.01, 0.02)),),
                  propulsion=(Channel("left", 12.0), Channel("right", 12.0, Schedule("step", 3.0, 0.02))),
                  engine_position_a=np.array([[-0.5, -4.0, 0.0], [-0.5, 4.0, 0.0]]),
                  engine_direction_a=np.array([[-1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]]),
                  rigid_body=RigidBodyParams(30.0, np.array([0.3, 0.0, 0.05]),
                                             np.array([[120.0, 0.0, -1.0], [0.0, 40.0, 0.0], [-1.0, 0.0, 150.0]])),
                  v_a_0=np.array([-1.0, 0.0, 0.2]), omega_a_0=np.array([0.0, 0.1, 0.0]),
                  attitude_0=np.array([0.0, 0.05, 0.0]), p_G_0=np.zeros(3), gravity=True,
                  g_G=np.array([0.0, 0.0, -9.80665]))
    values.update(overrides)
    return FlightParams(**values)
