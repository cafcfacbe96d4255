"""The uvlm unit's document (``UVLMDocument``) as JSON: ``write(document, path)``, ``read(path)``.

The generic layout of sharpfmu.common.document (every key required, arrays as nested lists,
floats bit-exact, errors naming the file and the dotted field path, e.g.
``params.surfaces[1].xi_a: ...``); ``read`` then validates the document
(UVLMDocument.validate), ``write`` validates it first.
"""
import numpy as np
from numpy.typing import NDArray

from sharpfmu.common import document
from sharpfmu.uvlm.params import Gust, Surface, Turbulence, UVLMDocument, UVLMParams

FORMAT = "sharpfmu.uvlm/5"  # the document's "format": kind and version of this layout (4: surfaces[].control_kind,
# hinge_fraction; params.steady_wake, params.turbulence; 5: params.wake_summation, tree_summation_pairs)

# what the bare tuple / ndarray annotations of the dataclasses hold
TYPES = {(UVLMDocument, "controls"): tuple[str, ...], (UVLMDocument, "delta_trim"): tuple[float, ...],
         (UVLMParams, "surfaces"): tuple[Surface, ...],
         (UVLMParams, "R0_a"): NDArray[np.float64], (UVLMParams, "ref_point_a"): NDArray[np.float64],
         (UVLMParams, "gust"): Gust | None, (Surface, "node_indices"): NDArray[np.int64],
         (Surface, "xi_a"): NDArray[np.float64], (Gust, "direction_G"): tuple[float, ...],
         (UVLMParams, "turbulence"): Turbulence | None, (Turbulence, "sigma"): tuple[float, ...],
         (Turbulence, "length_scale"): tuple[float, ...], (Turbulence, "y_range"): tuple[float, ...],
         (Turbulence, "z_range"): tuple[float, ...]}


def write(doc: UVLMDocument, path) -> None:
    """Write ``doc`` (validated first) to ``path`` as JSON."""
    doc.validate()
    document.write(doc, path, FORMAT, types=TYPES)


def read(path) -> UVLMDocument:
    """The UVLMDocument in the JSON file ``path``, or ValueError naming the file and the bad field."""
    doc = document.read(UVLMDocument, path, FORMAT, types=TYPES)
    try:
        doc.validate()
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None
    return doc
