"""sharpfmu.common.document: every supported annotation round-trips to the bit, bad documents
are refused naming the dotted field path, NaN and inf are refused on write."""
from dataclasses import dataclass, field
import json

import numpy as np
from numpy.typing import NDArray
import pytest

from sharpfmu.common import document
from sharpfmu.common.document import Tagged

FORMAT = "test.Thing/1"


@dataclass(frozen=True)
class Inner:
    x: float
    flag: bool = False

    def __post_init__(self):
        if self.x < 0:
            raise ValueError(f"x: must be >= 0, got {self.x}")


@dataclass(frozen=True)
class Circle:
    radius: float


@dataclass(frozen=True)
class Box:
    size: NDArray[np.float64]


@dataclass(frozen=True)
class Thing:
    name: str
    count: int
    scale: float
    on: bool
    values: np.ndarray
    indices: NDArray[np.int64]
    mask: np.ndarray
    inner: Inner
    maybe: float | None
    maybe_inner: Inner | None
    items: tuple = ()
    table: dict = field(default_factory=dict)
    shapes: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.count < 0:
            raise ValueError("a negative count")


TYPES = {(Thing, "items"): tuple[Inner, ...], (Thing, "table"): dict[str, float],
         (Thing, "shapes"): dict[str, Tagged({"circle": Circle, "box": Box})]}
AWKWARD = [0.1, 1e-300, -0.0, 5e-324, 1.0 / 3.0, 1e300, np.pi]


def thing(**overrides):
    values = dict(name="thé \"one\"", count=3, scale=0.1, on=True, values=np.array([AWKWARD, AWKWARD]),
                  indices=np.array([4, 0, 2]), mask=np.array([True, False]), inner=Inner(1e-300, True),
                  maybe=-0.0, maybe_inner=None, items=(Inner(0.1), Inner(2.0 / 3.0, True)),
                  table={"a": 0.1, "b": -0.0}, shapes={"c": Circle(1.0 / 7.0), "b": Box(np.array([0.1, 0.2]))})
    values.update(overrides)
    return Thing(**values)


def identical(a, b):
    """Same types and bits, recursively."""
    if type(a) is not type(b):
        return False
    if hasattr(a, "__dataclass_fields__"):
        return all(identical(getattr(a, n), getattr(b, n)) for n in a.__dataclass_fields__)
    if isinstance(a, np.ndarray):
        return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
    if isinstance(a, (tuple, list)):
        return len(a) == len(b) and all(map(identical, a, b))
    if isinstance(a, dict):
        return list(a) == list(b) and all(identical(a[k], b[k]) for k in a)
    if isinstance(a, float):
        return a.hex() == b.hex()
    return a == b


@pytest.mark.parametrize("obj", [thing(), thing(maybe=None, maybe_inner=Inner(0.0), items=(), table={}, shapes={},
                                                values=np.zeros((0, 3)), indices=np.zeros(0, np.int64))])
def test_round_trip_is_bit_exact(tmp_path, obj):
    path = document.write(obj, tmp_path / "thing.json", FORMAT, types=TYPES)
    back = document.read(Thing, path, FORMAT, types=TYPES)
    if obj.values.size:
        assert identical(obj, back)
        assert back.values[0, 2].hex() == (-0.0).hex() and back.values[0, 1] == 1e-300
    else:  # an empty array reads back as (0,): its shape is the library's to restore
        assert back.values.size == 0 and back.indices.dtype == np.int64
    assert document.write(back, tmp_path / "again.json", FORMAT, types=TYPES).read_text() == path.read_text()


def test_layout():
    doc = document.to_document(thing(), FORMAT, types=TYPES)
    assert list(doc) == ["format", "name", "count", "scale", "on", "values", "indices", "mask", "inner", "maybe",
                         "maybe_inner", "items", "table", "shapes"]
    assert doc["format"] == FORMAT and doc["maybe_inner"] is None and doc["mask"] == [True, False]
    assert doc["shapes"] == {"c": {"kind": "circle", "radius": 1.0 / 7.0}, "b": {"kind": "box", "size": [0.1, 0.2]}}
    assert doc["items"][1] == {"x": 2.0 / 3.0, "flag": True}
    assert json.loads(json.dumps(doc)) == doc


DELETE = object()


def edited(path, value):
    doc = document.to_document(thing(), FORMAT, types=TYPES)
    *parents, last = path
    target = doc
    for key in parents:
        target = target[key]
    if value is DELETE:
        del target[last]
    else:
        target[last] = value
    return doc


@pytest.mark.parametrize("path, value, message", [
    (("format",), DELETE, "format: missing"),
    (("format",), "test.Thing/0", "format: expected 'test.Thing/1', got 'test.Thing/0'"),
    (("count",), DELETE, "count: missing"),
    (("colour",), "red", "colour: unknown key (expected name, count"),
    (("inner", "y"), 1.0, "inner.y: unknown key (expected x, flag)"),
    (("items", 1, "x"), DELETE, "items[1].x: missing"),
    (("name",), 3, "name: expected a string, got 3"),
    (("count",), 3.0, "count: expected an integer, got 3.0"),
    (("count",), True, "count: expected an integer, got True"),
    (("scale",), "0.1", "scale: expected a number, got '0.1'"),
    (("scale",), False, "scale: expected a number, got False"),
    (("scale",), float("nan"), "scale: expected a finite number, got nan"),
    (("on",), 1, "on: expected true or false, got 1"),
    (("values",), [[1.0, 2.0], [3.0]], "values: expected a (nested) list of numbers"),
    (("values",), "x", "values: expected a (nested) list of numbers"),
    (("values",), [[1.0, float("inf")]], "values: contains NaN or inf"),
    (("indices",), [1.0, 2.0], "indices: expected a (nested) list of integers"),
    (("inner",), [], "inner: expected an object, got list"),
    (("maybe",), "none", "maybe: expected a number, got 'none'"),
    (("maybe_inner",), {"x": "1"}, "maybe_inner.flag: missing"),
    (("items",), {}, "items: expected a list, got dict"),
    (("items", 0), 1.0, "items[0]: expected an object, got float"),
    (("table", "a"), "x", "table.a: expected a number, got 'x'"),
    (("shapes", "c", "kind"), "square", "shapes.c.kind: must be one of 'circle', 'box', got 'square'"),
    (("shapes", "c", "kind"), DELETE, "shapes.c.kind: must be one of 'circle', 'box', got None"),
    (("shapes", "b", "size"), [True], "shapes.b.size: expected a (nested) list of numbers"),
    (("inner", "x"), -1.0, "inner.x: must be >= 0, got -1.0"),  # the library's own check, field-prefixed
    (("items", 1, "x"), -2.0, "items[1].x: must be >= 0"),
    (("count",), -1, "a negative count"),  # at the top: unchanged
])
def test_bad_document_names_the_field(tmp_path, path, value, message):
    file = tmp_path / "thing.json"
    file.write_text(json.dumps(edited(path, value)))
    with pytest.raises(ValueError) as err:
        document.read(Thing, file, FORMAT, types=TYPES)
    assert str(err.value).startswith(f"{file}: {message}"), str(err.value)


@dataclass(frozen=True)
class Lid:
    open: bool

    def __post_init__(self):
        if self.open:
            raise ValueError("the box is open")


@dataclass(frozen=True)
class Outer:
    lid: Lid


def test_a_library_error_without_a_field_name_gets_the_path_and_a_colon():
    with pytest.raises(ValueError, match="^lid: the box is open$"):
        document.from_document(Outer, {"format": "o/1", "lid": {"open": True}}, "o/1")


@pytest.mark.parametrize("overrides, where", [(dict(scale=float("nan")), "scale: expected a finite number"),
                                              (dict(maybe=float("inf")), "maybe: expected a finite number"),
                                              (dict(values=np.array([[0.0, np.nan]])), "values: contains NaN or inf"),
                                              (dict(items=(Inner(0.1), Inner(float("inf")))),
                                               r"items\[1\].x: expected a finite number"),
                                              (dict(table={"b": float("-inf")}), "table.b: expected a finite")])
def test_nan_and_inf_are_refused_on_write(tmp_path, overrides, where):
    with pytest.raises(ValueError, match=where):
        document.write(thing(**overrides), tmp_path / "thing.json", FORMAT, types=TYPES)
    assert not (tmp_path / "thing.json").exists()


def test_files_that_are_not_documents(tmp_path):
    with pytest.raises(ValueError, match="absent.json: cannot read the document"):
        document.read(Thing, tmp_path / "absent.json", FORMAT, types=TYPES)
    (tmp_path / "bad.json").write_text("{")
    with pytest.raises(ValueError, match="bad.json: not valid JSON"):
        document.read(Thing, tmp_path / "bad.json", FORMAT, types=TYPES)
    (tmp_path / "list.json").write_text("[1]")
    with pytest.raises(ValueError, match="list.json: document: expected an object, got list"):
        document.read(Thing, tmp_path / "list.json", FORMAT, types=TYPES)


def test_an_annotation_without_a_rule_is_a_type_error():
    @dataclass(frozen=True)
    class Bare:
        items: tuple

    with pytest.raises(TypeError, match="items: no document rule"):
        document.to_document(Bare(()), "b/1")
