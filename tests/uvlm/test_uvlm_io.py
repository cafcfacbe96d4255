"""sharpfmu.uvlm.io: the unit's document round trip (every field, bit for bit) and bad
documents refused with a message naming the file and the field."""
from dataclasses import fields, is_dataclass, replace
import json

import numpy as np
import pytest

from sharpfmu.uvlm import Gust, UVLMDocument, UVLMParams, rectangular_surface
from sharpfmu.uvlm import io


def document():
    """Wing (cambered, twisted) and tail (elevator, reference area) on one beam, a sharp gust
    off the z axis, every setting away from its default."""
    R0_a = np.zeros((9, 3))
    R0_a[:5, 1] = np.linspace(-2.0, 2.0, 5) / 3.0  # 1/3 steps: floats that need all 17 digits
    R0_a[5:, 0], R0_a[5:, 1] = 3.1, np.linspace(-0.7, 0.7, 4)
    wing = rectangular_surface("wing", np.arange(5), 1.0, 4, spacing="cosine",
                               camber=lambda s: 0.04 * s * (1 - s), twist=np.linspace(0.01, -0.02, 5))
    tail = rectangular_surface("tail", np.arange(5, 9), 0.45, 3, control_index=0, flap_chord_fraction=0.3)
    tail = replace(tail, ref_area=0.7, ref_chord=0.45)
    gust = Gust(kind="sharp", length=7.0, amplitude=0.3, x0=-1.25, direction_G=(0.0, 0.6, 0.8))
    params = UVLMParams(surfaces=(wing, tail), R0_a=R0_a, rho=0.0889, V_inf=25.0, alpha=0.07, beta=-0.01,
                        wake_rows=17, steady_wake="semi_infinite", free_wake=True, core_radius=0.02, epsilon=0.5, second_order_Gamma_dot=False,
                        load_form="pressure", gust=gust, ref_point_a=np.array([0.1, 0.0, -0.05]))
    return UVLMDocument(name="two_surfaces", params=params, step_size=0.1 / 3, controls=("elevator",),
                        delta_trim=(0.1 / 3,), steady_start=True, stop_time=2.0 / 3)


def assert_identical(a, b, where="document"):
    """Same type, value and bits (arrays: dtype, shape, bytes) field by field."""
    if is_dataclass(a):
        assert type(a) is type(b), where
        for f in fields(a):
            assert_identical(getattr(a, f.name), getattr(b, f.name), f"{where}.{f.name}")
    elif isinstance(a, np.ndarray):
        assert isinstance(b, np.ndarray) and a.dtype == b.dtype and a.shape == b.shape, where
        assert a.tobytes() == b.tobytes(), where
    elif isinstance(a, tuple):
        assert isinstance(b, tuple) and len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b)):
            assert_identical(x, y, f"{where}[{i}]")
    elif isinstance(a, float):
        assert isinstance(b, float) and a.hex() == b.hex(), where
    else:
        assert type(a) is type(b) and a == b, where


def test_round_trip_is_exact_in_every_field(tmp_path):
    doc = document()
    io.write(doc, tmp_path / "uvlm.json")
    back = io.read(tmp_path / "uvlm.json")
    assert_identical(doc, back)
    assert back.params.surfaces[0].xi_a[1, 2, 2] != 0.0 and back.params.gust.direction_G[1] == 0.6  # camber, gust
    io.write(back, tmp_path / "again.json")
    assert (tmp_path / "again.json").read_text() == (tmp_path / "uvlm.json").read_text()


def test_round_trip_without_gust_or_controls(tmp_path):
    doc = document()
    p = doc.params
    doc = replace(doc, controls=(), delta_trim=(), params=replace(p, gust=None, surfaces=(p.surfaces[0],)))
    io.write(doc, tmp_path / "uvlm.json")
    assert_identical(doc, io.read(tmp_path / "uvlm.json"))


def test_write_refuses_an_invalid_document(tmp_path):
    with pytest.raises(ValueError, match="step_size must be positive and finite, got -1"):
        io.write(replace(document(), step_size=-1.0), tmp_path / "uvlm.json")
    assert not (tmp_path / "uvlm.json").exists()


_DELETE = object()  # a _set value: remove the key


def _set(data, path, value):
    """Set the entry at a dotted path with [i] indices to ``value`` (_DELETE: remove it)."""
    *parents, last = path.replace("[", ".").replace("]", "").split(".")
    for key in parents:
        data = data[int(key)] if isinstance(data, list) else data[key]
    if value is _DELETE:
        del data[last]
    elif isinstance(data, list):
        data[int(last)] = value
    else:
        data[last] = value


@pytest.mark.parametrize("path, value, message", [
    ("format", _DELETE, "format: missing"),
    ("format", "sharpfmu.beam/1", "format: expected 'sharpfmu.uvlm/5', got 'sharpfmu.beam/1'"),
    ("params.V_inf", _DELETE, "params.V_inf: missing"),
    ("params.sigma", 1.0, "params.sigma: unknown key"),
    ("params.rho", "1.2", "params.rho: expected a number, got '1.2'"),
    ("params.rho", True, "params.rho: expected a number, got True"),
    ("params.rho", -1.0, "rho must be positive"),
    ("params.wake_rows", 10.5, "params.wake_rows: expected an integer, got 10.5"),
    ("params.free_wake", 1, "params.free_wake: expected true or false, got 1"),
    ("params.load_form", "vortex", "load_form must be one of 'kutta_joukowski', 'pressure', got 'vortex'"),
    ("params.wake_summation", "fmm", "wake_summation must be one of 'auto', 'direct', 'tree', got 'fmm'"),
    ("params.tree_summation_pairs", -1, "tree_summation_pairs must be >= 0, got -1"),
    ("params.gust", [], "params.gust: expected an object, got list"),
    ("params.gust.kind", "ramp", "gust kind must be '1-cos' or 'sharp', got 'ramp'"),
    ("params.gust.direction_G", [0.0, 1.0], r"gust direction_G: expected shape \(3,\), got \(2,\)"),
    ("params.R0_a[2][1]", float("nan"), "R0_a: contains NaN or inf"),
    ("params.ref_point_a", [[0.0, 0.0, 0.0]], r"ref_point_a: expected shape \(3,\), got \(1, 3\)"),
    ("params.surfaces[0].xi_a[1]", [[0.0, 0.0]], r"params.surfaces\[0\].xi_a: expected a \(nested\) list of numbers"),
    ("params.surfaces[1].node_indices", [5.0, 6.0, 7.0, 8.0],
     r"params.surfaces\[1\].node_indices: expected a \(nested\) list of integers"),
    ("params.surfaces[1].node_indices", [5, 6, 7, 9], "surface 'tail' node_indices must be 4 valid node numbers"),
    ("params.surfaces[1].control_index", -2, "surface 'tail' control_index must be >= -1"),
    ("params.surfaces[0].ref_area", -1.0, "surface 'wing' ref_area and ref_chord must be finite and >= 0"),
    ("params.surfaces[1].name", None, r"params.surfaces\[1\].name: expected a string, got None"),
    ("params.surfaces", {}, "params.surfaces: expected a list"),
    ("controls", [], "controls: 0 names for the 1 control indices of the surfaces"),
    ("controls[0]", "1elevator", "controls: '1elevator' is not an identifier"),
    ("controls[0]", 3, r"controls\[0\]: expected a string, got 3"),
    ("delta_trim", [], r"delta_trim: expected 1 finite deflections \(one per control\), got \[\]"),
    ("step_size", 0.0, "step_size must be positive and finite, got 0.0"),
    ("stop_time", 0.0, "stop_time must be positive and finite, got 0.0"),
    ("steady_start", "yes", "steady_start: expected true or false, got 'yes'"),
    ("params.steady_wake", "infinite", "steady_wake must be one of 'finite', 'semi_infinite', got 'infinite'"),
    ("name", "", "name must be a non-empty string"),
])
def test_bad_document_is_refused_naming_the_field(tmp_path, path, value, message):
    file = tmp_path / "uvlm.json"
    io.write(document(), file)
    data = json.loads(file.read_text())
    _set(data, path, value)
    file.write_text(json.dumps(data))
    with pytest.raises(ValueError, match=message) as info:
        io.read(file)
    assert str(info.value).startswith(f"{file}: ")


def test_unreadable_or_foreign_files_are_refused(tmp_path):
    with pytest.raises(ValueError, match="absent.json: cannot read the document"):
        io.read(tmp_path / "absent.json")
    (tmp_path / "text.json").write_text("[aero]\nV_inf = 10\n")
    with pytest.raises(ValueError, match="not valid JSON"):
        io.read(tmp_path / "text.json")
    (tmp_path / "list.json").write_text("[1, 2]")
    with pytest.raises(ValueError, match="document: expected an object, got list"):
        io.read(tmp_path / "list.json")
