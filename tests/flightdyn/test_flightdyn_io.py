"""The flightdyn parameter document (sharpfmu.flightdyn.io): every field round-trips to the bit in
both modes, and a bad document is refused with a message naming the file and the key."""
from dataclasses import fields, is_dataclass
import json

import numpy as np
import pytest

from cases import library_params
from sharpfmu.flightdyn import FlightParams, RigidBodyParams, io


def assert_identical(a, b, where="params"):
    """Same type and, recursively, the same bits in every field."""
    assert type(a) is type(b), where
    if is_dataclass(a):
        for f in fields(a):
            assert_identical(getattr(a, f.name), getattr(b, f.name), f"{where}.{f.name}")
    elif isinstance(a, tuple):
        assert len(a) == len(b), where
        for k, (x, y) in enumerate(zip(a, b)):
            assert_identical(x, y, f"{where}[{k}]")
    elif isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes(), where
    elif isinstance(a, float):
        assert a.hex() == b.hex(), where
    else:
        assert a == b, where


def awkward(dynamics):
    """Params whose every number needs all 17 digits (or is -0.0, tiny or huge)."""
    third = 1.0 / 3.0
    body = RigidBodyParams(30.0 + third, np.array([0.1 + 0.2, -0.0, 5e-324]),
                           np.array([[120.0 + third, 0.0, -1.0 / 7], [0.0, 40.0, 1e-300], [-1.0 / 7, 1e-300, 150.1]]))
    return library_params(dynamics, case="flight \"quoted\" é", step_size=0.1 * 3, altitude_0=-123.456789012345678,
                          rho=None if dynamics == "rigid" else 0.08891 + 1e-17,
                          engine_position_a=np.array([[-0.5, -4.0 / 3, 1e-200], [np.pi, 4.0, -0.0]]),
                          engine_direction_a=np.array([[-1.0, 1e-9, 0.0], [-np.e, 0.0, 0.1]]), rigid_body=body,
                          v_a_0=np.array([-1.0, third, 0.2]), omega_a_0=np.array([0.0, 0.1, -2 ** -40]),
                          attitude_0=np.array([0.0, 0.05 + 1e-17, np.pi / 7]), p_G_0=np.array([1e10, -0.0, 0.3]),
                          gravity=dynamics == "rigid", g_G=np.array([0.0, 1e-3, -9.80665]))


@pytest.mark.parametrize("dynamics", ["rigid", "flexible"])
def test_round_trip_is_bit_exact(tmp_path, dynamics):
    params = awkward(dynamics)
    path = io.write(params, tmp_path / "flightdyn.json")
    back = io.read(path)
    assert_identical(params, back)
    assert io.write(back, tmp_path / "again.json").read_text() == path.read_text()
    doc = json.loads(path.read_text())
    assert set(doc) == {"format"} | {f.name for f in fields(FlightParams)}  # every field written
    assert doc["format"] == io.FORMAT and doc["controls"][0]["schedule"]["kind"] == "doublet"


def test_flexible_without_rigid_body_round_trips(tmp_path):
    params = library_params("flexible", rigid_body=None, controls=(), propulsion=(),
                            engine_position_a=np.zeros((0, 3)), engine_direction_a=np.zeros((0, 3)))
    back = io.read(io.write(params, tmp_path / "flightdyn.json"))
    assert_identical(params, back)
    assert back.rigid_body is None and back.engine_position_a.shape == (0, 3)


def edit(doc, key, value):
    """Set ``doc`` at the dotted/indexed ``key`` (``controls.0.schedule.kind``); value DELETE removes it."""
    *path, last = key.split(".")
    for k in path:
        doc = doc[int(k)] if k.isdigit() else doc[k]
    if value is DELETE:
        del doc[last]
    else:
        doc[int(last) if last.isdigit() else last] = value


DELETE = object()


@pytest.mark.parametrize("key, value, match", [
    ("format", "sharpfmu.beam/1", "format: expected 'sharpfmu.flightdyn/2'"),
    ("step_size", DELETE, "step_size: missing"),
    ("stepsize", 0.01, "stepsize: unknown key"),
    ("dynamics", "elastic", "dynamics: 'elastic' is not one of flexible, rigid"),
    ("step_size", -0.01, "step_size: must be > 0"),
    ("rho", "dense", "rho: expected a number"),
    ("gravity", 1, "gravity: expected true or false"),
    ("controls", {"elevator": 0.0}, "controls: expected a list"),
    ("controls.0.trim", "0.1", r"controls\[0\].trim: expected a number"),
    ("controls.0.flap", 1.0, r"controls\[0\].flap: unknown key"),
    ("controls.0.schedule.kind", "sine", r"controls\[0\].schedule.kind: 'sine' is not one of"),
    ("controls.0.schedule.duration", 0.0, r"controls\[0\].schedule.duration: must be > 0"),
    ("propulsion.1.schedule.start", DELETE, r"propulsion\[1\].schedule.start: missing"),
    ("propulsion.1.name", "left", "propulsion: channel names repeat"),
    ("engine_position_a", [[0.0, 0.0, 0.0]], r"engine_position_a: expected shape \(2, 3\)"),
    ("engine_direction_a.1", [0.0, 0.0, 0.0], "engine_direction_a: .*engine 1 has a zero direction"),
    ("rigid_body.mass", -30.0, "rigid_body: RigidBodyParams.mass must be > 0"),
    ("rigid_body.J", [[1.0]], "rigid_body.J: unknown key"),
    ("rigid_body", None, "rigid_body: the rigid mode needs"),
    ("v_a_0", [0.0, 0.0], r"v_a_0: expected shape \(3,\)"),
    ("altitude_0", 90000.0, "altitude_0: altitude 90000.0 m is outside"),
])
def test_bad_document_names_the_key(tmp_path, key, value, match):
    path = io.write(library_params("rigid"), tmp_path / "flightdyn.json")
    doc = json.loads(path.read_text())
    edit(doc, key, value)
    path.write_text(json.dumps(doc))
    with pytest.raises(ValueError, match=match) as error:
        io.read(path)
    assert str(path) in str(error.value)


def test_non_finite_and_non_json_are_refused(tmp_path):
    path = io.write(library_params("rigid"), tmp_path / "flightdyn.json")
    path.write_text(path.read_text().replace('"altitude_0": 20000.0', '"altitude_0": NaN'))
    with pytest.raises(ValueError, match="altitude_0: expected a finite number, got nan"):
        io.read(path)
    path.write_text("{not json")
    with pytest.raises(ValueError, match="flightdyn.json: not valid JSON: Expecting property name"):
        io.read(path)
