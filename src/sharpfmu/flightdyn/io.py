"""The flight-dynamics parameter document: a FlightParams as JSON, ``write(params, path)`` / ``read(path)``.

One JSON object with ``"format": FORMAT`` and one key per FlightParams field (channels as
objects with name, trim and schedule; the rigid body as mass, cg_a, J_cg_a, or null; arrays
as nested lists). Floats are written as their shortest repr, so the round trip is exact
to the bit. ``read`` refuses a missing or unknown key and a bad value with a ValueError
naming the file and the key (``controls[0].schedule: duration: must be > 0``).
"""
from dataclasses import fields, is_dataclass
import json
from pathlib import Path

import numpy as np

from sharpfmu.flightdyn.params import Channel, FlightParams, Schedule
from sharpfmu.flightdyn.rigid_body import RigidBodyParams

FORMAT = "sharpfmu.flightdyn/1"


def _plain(value):
    """JSON-ready copy: dataclasses -> objects, arrays and tuples -> lists, numpy scalars -> Python."""
    if is_dataclass(value):
        return {f.name: _plain(getattr(value, f.name)) for f in fields(value)}
    if isinstance(value, (tuple, list)):
        return [_plain(v) for v in value]
    if isinstance(value, (np.ndarray, np.generic)):
        return value.tolist()
    return value


def to_document(params: FlightParams) -> dict:
    """The JSON object of ``params``."""
    return {"format": FORMAT, **_plain(params)}


def _keys(cls, doc, where):
    """``doc`` (a JSON object of the fields of dataclass ``cls``) checked for missing and unknown keys."""
    if not isinstance(doc, dict):
        raise ValueError(f"{where}: expected an object, got {doc!r}")
    names = [f.name for f in fields(cls)]
    unknown = [k for k in doc if k not in names]
    if unknown:
        raise ValueError(f"{where}: unknown key {unknown[0]!r} (known: {', '.join(names)})")
    missing = [k for k in names if k not in doc]
    if missing:
        raise ValueError(f"{where}.{missing[0]}: missing")
    return dict(doc)


def _build(cls, values, where):
    """``cls(**values)``, a ValueError prefixed with ``where``."""
    try:
        return cls(**values)
    except ValueError as exc:
        raise ValueError(f"{where}: {exc}") from None


def _channels(doc, where):
    if not isinstance(doc, list):
        raise ValueError(f"{where}: expected a list of channels, got {doc!r}")
    channels = []
    for k, c in enumerate(doc):
        c = _keys(Channel, c, f"{where}[{k}]")
        c["schedule"] = _build(Schedule, _keys(Schedule, c["schedule"], f"{where}[{k}].schedule"),
                               f"{where}[{k}].schedule")
        channels.append(_build(Channel, c, f"{where}[{k}]"))
    return tuple(channels)


def from_document(doc) -> FlightParams:
    """FlightParams of a JSON object written by ``to_document``; ValueError naming the bad key."""
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        got = doc.get("format") if isinstance(doc, dict) else doc
        raise ValueError(f"format: expected {FORMAT!r}, got {got!r}")
    values = _keys(FlightParams, {k: v for k, v in doc.items() if k != "format"}, "flightdyn")
    for group in ("controls", "propulsion"):
        values[group] = _channels(values[group], group)
    if values["rigid_body"] is not None:
        values["rigid_body"] = _build(RigidBodyParams, _keys(RigidBodyParams, values["rigid_body"], "rigid_body"),
                                      "rigid_body")
    return FlightParams(**values)


def write(params: FlightParams, path) -> Path:
    """Write the document of ``params`` to ``path`` (JSON); returns the path."""
    path = Path(path)
    path.write_text(json.dumps(to_document(params), indent=1, allow_nan=False) + "\n")
    return path


def read(path) -> FlightParams:
    """FlightParams of the document at ``path``; ValueError naming the file and the bad key."""
    try:
        return from_document(json.loads(Path(path).read_text()))
    except ValueError as exc:  # json.JSONDecodeError included
        raise ValueError(f"flightdyn document {path}: {exc}") from None
