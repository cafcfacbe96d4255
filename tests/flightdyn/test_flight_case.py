"""sharpfmu.master.case.flight: the flight sections parsed into a Flight, errors naming the key."""
import numpy as np
import pytest

from cases import CASES, write_case
from sharpfmu.master.case import CaseError
from sharpfmu.master.case import load_case
from sharpfmu.master.case.flight import flight_params


def test_flight_sections_of_a_case(tmp_path):
    case = load_case(write_case(tmp_path))
    flight = case.flight
    assert flight.dynamics == "rigid" and flight.altitude == 20000.0 and flight.rho is None
    assert [c.name for c in flight.controls] == list(case.controls) == ["elevator"]
    elevator = flight.controls[0]
    assert (elevator.trim, elevator.schedule.kind, elevator.schedule.duration) == (0.02, "doublet", 0.02)
    assert [(c.name, c.trim, c.schedule.kind) for c in flight.propulsion] == [("left", 12.0, "none"),
                                                                              ("right", 12.0, "step")]
    assert flight.rigid_body.mass == 30.0 and flight.rigid_body.J_cg_a[0, 2] == -1.0
    prop = flight_params(case, 0.005).propulsion_model()
    np.testing.assert_allclose(prop.position_a[1], case.structure.R0_a[case.node("right_wing.4")] + [-0.5, 0, 0])
    F_a, M_a = prop.loads_a(prop.thrust_at(1.0))  # right engine stepped to 15 N: forward force, yaw moment
    np.testing.assert_allclose(F_a, [-27.0, 0.0, 0.0])
    y = prop.position_a[:, 1]
    assert M_a[2] == pytest.approx(-(y[0] * -12.0 + y[1] * -15.0)) and M_a[2] > 0  # M_z = x F_y - y F_x


def test_defaults_take_the_aero_density(tmp_path):
    case = load_case(CASES / "wing_tail.toml")
    flight = case.flight
    assert flight.rho == case.aero.rho and flight.dynamics == "flexible" and flight.rigid_body is None
    assert flight.controls[0].schedule.kind == "none"


@pytest.mark.parametrize("old, new, match", [
    ("[controls.elevator]", "[controls.aileron]", "controls.aileron: unknown name"),
    ("altitude = 20000.0", "altitude = 20000.0\nrho = 0.09", "give 'altitude'"),
    ('schedule = "doublet"', 'schedule = "sine"', "controls.elevator.schedule: must be one of"),
    ("duration = 0.02", "duration = 0.0", "controls.elevator.duration: must be > 0"),
    ("altitude = 20000.0", "altitude = 90000.0", "flight.altitude: altitude 90000.0 m is outside"),
    ("mass = 30.0", "mass = 30.0\nmas = 3", "rigid_body: unknown key 'mas'"),
    ("inertia = [[120.0", "inertia = [[-120.0", "rigid_body.inertia: must be symmetric positive"),
    ("[rigid_body]\nmass = 30.0", "[other]\nmass = 30.0", "unknown key 'other'"),
])
def test_bad_flight_sections_name_the_key(tmp_path, old, new, match):
    path = write_case(tmp_path)
    path.write_text(path.read_text().replace(old, new))
    with pytest.raises(CaseError, match=match):
        load_case(path)


def test_rigid_dynamics_needs_a_rigid_body(tmp_path):
    path = write_case(tmp_path)
    text = path.read_text()
    path.write_text(text[:text.index("[rigid_body]")])
    with pytest.raises(CaseError, match="flight.dynamics: 'rigid' needs a \\[rigid_body\\]"):
        load_case(path)
