"""The flight-dynamics parameter document: a FlightParams as JSON, ``write(params, path)`` / ``read(path)``.

The generic layout of sharpfmu.common.document (every key required, arrays as nested lists,
floats bit-exact, errors naming the file and the dotted field path, e.g.
``controls[0].schedule.duration: must be > 0``): channels as objects with name, trim and
schedule; the rigid body as mass, cg_a, J_cg_a, or null.
"""
from pathlib import Path

from sharpfmu.common import document
from sharpfmu.flightdyn.params import Channel, FlightParams

FORMAT = "sharpfmu.flightdyn/2"

# what the bare tuple annotations of FlightParams hold
TYPES = {(FlightParams, "controls"): tuple[Channel, ...], (FlightParams, "propulsion"): tuple[Channel, ...]}


def to_document(params: FlightParams) -> dict:
    """The JSON object of ``params``."""
    return document.to_document(params, FORMAT, types=TYPES)


def from_document(doc) -> FlightParams:
    """FlightParams of a JSON object written by ``to_document``; ValueError naming the bad key."""
    return document.from_document(FlightParams, doc, FORMAT, types=TYPES)


def write(params: FlightParams, path) -> Path:
    """Write the document of ``params`` to ``path`` (JSON); returns the path."""
    return document.write(params, path, FORMAT, types=TYPES)


def read(path) -> FlightParams:
    """FlightParams of the document at ``path``; ValueError naming the file and the bad key."""
    return document.read(FlightParams, path, FORMAT, types=TYPES)
