"""The beam unit's parameter document: ``write(params, path)``, ``read(path) -> BeamParams`` (JSON).

The generic layout of sharpfmu.common.document (every key required, arrays as nested lists,
floats bit-exact, errors naming the dotted field path, e.g. ``loads[0].frame: must be one
of 'a', 'G', 'B'``); histories as ``{"kind": ..., fields}``.
"""
from sharpfmu.beam.histories import HISTORY_KINDS
from sharpfmu.beam.loads import Engine, NodalLoad
from sharpfmu.beam.model import BeamModel, LumpedMass
from sharpfmu.beam.params import BeamParams
from sharpfmu.common import document
from sharpfmu.common.document import Tagged

FORMAT = "sharpfmu.beam.BeamParams/2"

# what the bare tuple / dict annotations of the dataclasses hold
TYPES = {(BeamModel, "lumped"): tuple[LumpedMass, ...], (BeamModel, "clamped"): tuple[int, ...],
         (BeamParams, "loads"): tuple[NodalLoad, ...], (BeamParams, "engines"): tuple[Engine, ...],
         (BeamParams, "histories"): dict[str, Tagged(HISTORY_KINDS)]}


def write(params, path):
    """Write BeamParams ``params`` to ``path`` (JSON)."""
    document.write(params, path, FORMAT, types=TYPES)


def read(path):
    """BeamParams from the document at ``path``; ValueError naming the file and the bad field."""
    return document.read(BeamParams, path, FORMAT, types=TYPES)


def to_document(params):
    """The JSON-ready dict of BeamParams ``params``."""
    return document.to_document(params, FORMAT, types=TYPES)


def from_document(data):
    """BeamParams from a dict that ``to_document`` made."""
    return document.from_document(BeamParams, data, FORMAT, types=TYPES)
