"""Parameter documents: a frozen dataclass <-> one JSON object, driven by its fields' annotations.

The rules every unit's document follows (beam.json, uvlm.json, flightdyn.json):

* one JSON object: ``"format": "<kind>/<version>"`` first, then one key per dataclass field,
  in field order; nested dataclasses are objects of their fields in the same way;
* every key is required and no other is accepted;
* ``np.ndarray`` fields are nested lists (``NDArray[np.float64]`` etc. fix the dtype, a bare
  ``np.ndarray`` keeps the one the JSON numbers give), ``tuple[X, ...]`` lists,
  ``dict[str, X]`` objects, ``X | None`` X or null, a ``Tagged`` union
  ``{"kind": <name>, <the fields of that kind>}``;
* floats are written by repr (the shortest text that reads back to the same double), so a
  round trip is exact to the bit; NaN and inf are refused (JSON has neither);
* a bad document raises ValueError naming the file and the dotted field path
  (``params.surfaces[1].xi_a: expected a (nested) list of numbers``); the dataclasses' own
  validation errors are prefixed with the path of the object they come from
  (``loads[0]`` + ``frame: ...`` -> ``loads[0].frame: ...``).

``types`` maps ``(dataclass, field name)`` to the annotation a field's own (a bare ``tuple``,
``dict``, ``np.ndarray``) does not spell out, e.g. ``{(Params, "loads"): tuple[Load, ...]}``.
"""
import dataclasses
import json
from pathlib import Path
import re
import types as _types
import typing

import numpy as np


@dataclasses.dataclass(frozen=True)
class Tagged:
    """Annotation of a union of dataclasses told apart by the document key ``"kind"``: {name: class}."""
    kinds: dict


def to_document(obj, format, *, types=None):
    """The JSON-ready dict of dataclass ``obj``; ValueError naming the field of a NaN or inf."""
    return {"format": format, **_encode(type(obj), obj, "", types or {})}


def from_document(cls, data, format, *, types=None):
    """Instance of dataclass ``cls`` from a dict ``to_document`` made; ValueError naming the field."""
    if not isinstance(data, dict):
        raise ValueError(f"document: expected an object, got {type(data).__name__}")
    if "format" not in data:
        raise ValueError("format: missing")
    if data["format"] != format:
        raise ValueError(f"format: expected {format!r}, got {data['format']!r}")
    return _decode(cls, {k: v for k, v in data.items() if k != "format"}, "", types or {})


def write(obj, path, format, *, types=None):
    """Write dataclass ``obj`` to ``path`` as its JSON document; returns the path."""
    path = Path(path)
    path.write_text(json.dumps(to_document(obj, format, types=types), indent=1, allow_nan=False) + "\n")
    return path


def read(cls, path, format, *, types=None):
    """Instance of ``cls`` from the document at ``path``; ValueError naming the file and the bad field."""
    try:
        text = Path(path).read_text()
    except OSError as exc:
        raise ValueError(f"{path}: cannot read the document: {exc.strerror}") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: not valid JSON: {exc}") from None
    try:
        return from_document(cls, data, format, types=types)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None


def _key(path, name):
    return f"{path}.{name}" if path else name


def _fields(cls, types):
    """{field name: annotation} of dataclass ``cls``, ``types`` overriding."""
    return {f.name: types.get((cls, f.name), f.type) for f in dataclasses.fields(cls)}


def _optional(kind):
    """X of an annotation ``X | None``, else None."""
    if isinstance(kind, _types.UnionType) or typing.get_origin(kind) is typing.Union:
        args = [a for a in typing.get_args(kind) if a is not type(None)]
        if len(args) == 1 and len(typing.get_args(kind)) == 2:
            return args[0]
    return None


def _dtype(kind):
    """The dtype an array annotation fixes (``NDArray[np.float64]``), None for a bare ``np.ndarray``."""
    args = typing.get_args(kind)
    return np.dtype(typing.get_args(args[1])[0]) if len(args) == 2 else None


def _encode(kind, value, path, types):
    """``value`` of annotation ``kind`` as JSON-ready data."""
    if _optional(kind) is not None:
        return None if value is None else _encode(_optional(kind), value, path, types)
    if isinstance(kind, Tagged):
        name = next((n for n, cls in kind.kinds.items() if type(value) is cls), None)
        if name is None:
            raise ValueError(f"{path}: {type(value).__name__} is none of {', '.join(kind.kinds)}")
        return {"kind": name, **_encode(type(value), value, path, types)}
    if dataclasses.is_dataclass(kind):
        return {name: _encode(k, getattr(value, name), _key(path, name), types)
                for name, k in _fields(kind, types).items()}
    origin, args = typing.get_origin(kind), typing.get_args(kind)
    if origin is tuple:
        return [_encode(args[0], v, f"{path}[{i}]", types) for i, v in enumerate(value)]
    if origin is dict:
        return {k: _encode(args[1], v, _key(path, k), types) for k, v in value.items()}
    if kind is np.ndarray or origin is np.ndarray:
        array = np.asarray(value)
        if array.dtype.kind in "fc" and not np.all(np.isfinite(array)):
            raise ValueError(f"{path}: contains NaN or inf")
        return array.tolist()
    if kind is float:
        if not np.isfinite(value):
            raise ValueError(f"{path}: expected a finite number, got {value!r}")
        return float(value)
    if kind in (int, bool):
        return kind(value)
    if kind is str:
        if not isinstance(value, str):
            raise ValueError(f"{path}: expected a string, got {value!r}")
        return value
    raise TypeError(f"{path}: no document rule for the annotation {kind!r}")


_WHAT = {float: "a number", int: "an integer", bool: "true or false", str: "a string"}
_NUMBERS = {"f": ("iuf", "numbers"), "i": ("iu", "integers"), "u": ("iu", "integers"), "b": ("b", "true or false")}


def _decode(kind, data, path, types):
    """The value of annotation ``kind`` that JSON ``data`` at ``path`` holds."""
    if _optional(kind) is not None:
        return None if data is None else _decode(_optional(kind), data, path, types)
    if isinstance(kind, Tagged):
        name = _object(data, path).get("kind")
        if name not in kind.kinds:
            raise ValueError(f"{_key(path, 'kind')}: must be one of {', '.join(map(repr, kind.kinds))}, got {name!r}")
        return _decode(kind.kinds[name], {k: v for k, v in data.items() if k != "kind"}, path, types)
    if dataclasses.is_dataclass(kind):
        return _dataclass(kind, data, path, types)
    origin, args = typing.get_origin(kind), typing.get_args(kind)
    if origin is tuple:
        if not isinstance(data, list):
            raise ValueError(f"{path}: expected a list, got {type(data).__name__}")
        return tuple(_decode(args[0], v, f"{path}[{i}]", types) for i, v in enumerate(data))
    if origin is dict:
        return {k: _decode(args[1], v, _key(path, k), types) for k, v in _object(data, path).items()}
    if kind is np.ndarray or origin is np.ndarray:
        return _array(_dtype(kind), data, path)
    if kind not in _WHAT:
        raise TypeError(f"{path}: no document rule for the annotation {kind!r}")
    number = kind in (int, float) and not isinstance(data, bool) and isinstance(data, int if kind is int else (int, float))
    if not (number or kind in (bool, str) and isinstance(data, kind)):
        raise ValueError(f"{path}: expected {_WHAT[kind]}, got {data!r}")
    if kind is float and not np.isfinite(data):
        raise ValueError(f"{path}: expected a finite number, got {data!r}")
    return float(data) if kind is float else data


def _object(data, path):
    if not isinstance(data, dict):
        raise ValueError(f"{path or 'document'}: expected an object, got {type(data).__name__}")
    return data


def _dataclass(cls, data, path, types):
    """``cls(**fields)`` from JSON object ``data``: every field required, no unknown key."""
    fields = _fields(cls, types)
    for name in _object(data, path):
        if name not in fields:
            raise ValueError(f"{_key(path, name)}: unknown key (expected {', '.join(fields)})")
    for name in fields:
        if name not in data:
            raise ValueError(f"{_key(path, name)}: missing")
    values = {name: _decode(k, data[name], _key(path, name), types) for name, k in fields.items()}
    try:
        return cls(**values)
    except ValueError as exc:  # the library's own check: "field: ..." becomes "path.field: ..."
        if not path:
            raise
        names_field = re.match(r"\w+(\[\d+\])*: ", str(exc))
        raise ValueError(f"{path}{'.' if names_field else ': '}{exc}") from None


def _array(dtype, data, path):
    """A numpy array from nested lists, of ``dtype`` (None: the one the numbers give)."""
    kinds, what = _NUMBERS[dtype.kind] if dtype is not None else ("biuf", "numbers")
    try:
        array = np.array(data) if isinstance(data, list) else None
    except ValueError:  # ragged
        array = None
    if array is None or (array.size and array.dtype.kind not in kinds):
        raise ValueError(f"{path}: expected a (nested) list of {what}")
    if array.dtype.kind == "f" and not np.all(np.isfinite(array)):
        raise ValueError(f"{path}: contains NaN or inf")
    return array if dtype is None else array.astype(dtype)
