"""The beam unit's parameter document: ``write(params, path)``, ``read(path) -> BeamParams`` (JSON).

The document mirrors the dataclasses field by field (``to_document`` / ``from_document``):
arrays as nested lists, histories as ``{"kind": ..., fields}``. Floats are written by
repr, so a round trip is exact to the bit. Reading checks every key (missing, unknown,
wrong type) and the library's own validation; a ValueError names the dotted field path,
e.g. ``loads[0].frame: must be one of 'a', 'G', 'B'``.
"""
import dataclasses
import json
from pathlib import Path

import numpy as np

from sharpfmu.beam.histories import HISTORY_KINDS, kind_of
from sharpfmu.beam.loads import Engine, NodalLoad
from sharpfmu.beam.model import BeamModel, LumpedMass
from sharpfmu.beam.params import BeamParams

FORMAT = "sharpfmu.beam.BeamParams/1"

# (dataclass, field) -> the dataclass of the items of that tuple field
ITEMS = {(BeamModel, "lumped"): LumpedMass, (BeamParams, "loads"): NodalLoad, (BeamParams, "engines"): Engine}


def write(params, path):
    """Write BeamParams ``params`` to ``path`` (JSON)."""
    Path(path).write_text(json.dumps(to_document(params), indent=1))


def read(path):
    """BeamParams from the document at ``path``; ValueError naming the file and the bad field."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: not valid JSON: {exc}") from None
    try:
        return from_document(data)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None


def to_document(params):
    """The JSON-ready dict of BeamParams ``params``."""
    return {"format": FORMAT, **_plain(params)}


def from_document(data):
    """BeamParams from a dict that ``to_document`` made."""
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        got = data.get("format") if isinstance(data, dict) else type(data).__name__
        raise ValueError(f"format: expected {FORMAT!r}, got {got!r}")
    return _build(BeamParams, {k: v for k, v in data.items() if k != "format"}, "")


def _plain(value):
    if isinstance(value, tuple(HISTORY_KINDS.values())):
        return {"kind": kind_of(value), **{f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}}
    if dataclasses.is_dataclass(value):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (tuple, list)):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, np.generic):
        return value.item()
    return value


def _key(path, name):
    return f"{path}.{name}" if path else name


def _object(data, path):
    if not isinstance(data, dict):
        raise ValueError(f"{path or 'document'}: expected an object, got {type(data).__name__}")
    return data


def _build(cls, data, path):
    """Instance of dataclass ``cls`` from ``data``: every field required, no unknown keys."""
    fields = {f.name: f for f in dataclasses.fields(cls)}
    _object(data, path)
    for name in data:
        if name not in fields:
            raise ValueError(f"{_key(path, name)}: unknown key (expected {', '.join(fields)})")
    kwargs = {}
    for name, f in fields.items():
        key = _key(path, name)
        if name not in data:
            raise ValueError(f"{key}: missing")
        value = data[name]
        if (cls, name) in ITEMS:
            if not isinstance(value, list):
                raise ValueError(f"{key}: expected a list, got {type(value).__name__}")
            kwargs[name] = tuple(_build(ITEMS[cls, name], v, f"{key}[{i}]") for i, v in enumerate(value))
        elif cls is BeamParams and name == "histories":
            kwargs[name] = {h: _history(v, _key(key, h)) for h, v in _object(value, key).items()}
        else:
            kwargs[name] = _value(f.type, value, key)
    try:
        return cls(**kwargs)
    except ValueError as exc:  # the library's own check, naming its field
        raise ValueError(f"{path}.{exc}" if path else str(exc)) from None


def _history(data, path):
    kind = _object(data, path).get("kind")
    if kind not in HISTORY_KINDS:
        raise ValueError(f"{path}.kind: must be one of {', '.join(map(repr, HISTORY_KINDS))}, got {kind!r}")
    return _build(HISTORY_KINDS[kind], {k: v for k, v in data.items() if k != "kind"}, path)


# scalar field annotation -> test of a JSON value
CHECKS = {float: lambda v: isinstance(v, (int, float)) and not isinstance(v, bool),
          int: lambda v: isinstance(v, int) and not isinstance(v, bool),
          bool: lambda v: isinstance(v, bool), str: lambda v: isinstance(v, str), tuple: lambda v: isinstance(v, list)}


def _value(kind, value, key):
    """``value`` read as a field annotated ``kind``."""
    if dataclasses.is_dataclass(kind):
        return _build(kind, value, key)
    if kind is np.ndarray:
        try:
            arr = np.array(value)
        except ValueError:
            arr = None
        if not isinstance(value, list) or arr is None or arr.dtype.kind not in "biuf":
            raise ValueError(f"{key}: expected a (nested) list of numbers")
        return arr
    if kind == int | None:
        if value is None:
            return None
        kind = int
    if not CHECKS[kind](value):
        raise ValueError(f"{key}: expected {kind.__name__ if kind is not tuple else 'a list'}, got {value!r}")
    return float(value) if kind is float else tuple(value) if kind is tuple else value
