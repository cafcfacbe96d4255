"""The uvlm unit's document (``UVLMDocument``) as JSON: ``write(document, path)``, ``read(path)``.

Arrays are nested lists and floats are written by repr (the shortest text that reads back
to the same double), so ``read`` returns the written document bit for bit. Every key is
required and no other is accepted; ``read`` raises ValueError naming the file and the bad
field (``params.surfaces[1].xi_a: ...``), then validates the document (UVLMDocument.validate).
"""
import json
from pathlib import Path

import numpy as np

from sharpfmu.uvlm.params import Gust, Surface, UVLMDocument, UVLMParams

FORMAT = "sharpfmu.uvlm/1"  # the document's "format": kind and version of this layout

_GUST = ("kind", "length", "amplitude", "x0", "direction_G")
_SURFACE = ("name", "node_indices", "xi_a", "control_index", "hinge_index", "ref_area", "ref_chord")
_PARAMS = ("surfaces", "R0_a", "rho", "V_inf", "alpha", "beta", "wake_rows", "free_wake", "core_radius",
           "epsilon", "second_order_Gamma_dot", "gust", "ref_point_a")
_DOCUMENT = ("format", "name", "params", "step_size", "controls", "steady_start")


def write(document: UVLMDocument, path) -> None:
    """Write ``document`` (validated first) to ``path`` as JSON."""
    document.validate()
    p = document.params
    gust = None if p.gust is None else {
        "kind": p.gust.kind, "length": float(p.gust.length), "amplitude": float(p.gust.amplitude),
        "x0": float(p.gust.x0), "direction_G": [float(x) for x in p.gust.direction_G]}
    surfaces = [{"name": s.name, "node_indices": np.asarray(s.node_indices).tolist(),
                 "xi_a": np.asarray(s.xi_a, dtype=float).tolist(), "control_index": int(s.control_index),
                 "hinge_index": int(s.hinge_index), "ref_area": float(s.ref_area), "ref_chord": float(s.ref_chord)}
                for s in p.surfaces]
    params = {"surfaces": surfaces, "R0_a": np.asarray(p.R0_a, dtype=float).tolist(), "rho": float(p.rho),
              "V_inf": float(p.V_inf), "alpha": float(p.alpha), "beta": float(p.beta),
              "wake_rows": int(p.wake_rows), "free_wake": bool(p.free_wake), "core_radius": float(p.core_radius),
              "epsilon": float(p.epsilon), "second_order_Gamma_dot": bool(p.second_order_Gamma_dot), "gust": gust,
              "ref_point_a": np.asarray(p.ref_point_a, dtype=float).tolist()}
    data = {"format": FORMAT, "name": document.name, "params": params, "step_size": float(document.step_size),
            "controls": list(document.controls), "steady_start": bool(document.steady_start)}
    Path(path).write_text(json.dumps(data, allow_nan=False))


def read(path) -> UVLMDocument:
    """The UVLMDocument in the JSON file ``path``, or ValueError naming the file and the bad field."""
    try:
        data = json.loads(Path(path).read_text())
    except OSError as exc:
        raise ValueError(f"{path}: cannot read the uvlm document: {exc.strerror}") from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: not valid JSON: {exc}") from None
    try:
        document = _document(_Object(data, "", _DOCUMENT))
        document.validate()
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None
    return document


def _document(d):
    if d.data["format"] != FORMAT:
        raise d.error("format", f"expected {FORMAT!r}, got {d.data['format']!r}")
    controls = d.list("controls")
    for i, c in enumerate(controls):
        if not isinstance(c, str):
            raise d.error(f"controls[{i}]", f"expected a string, got {c!r}")
    return UVLMDocument(name=d.string("name"), params=_params(d.object("params", _PARAMS)),
                        step_size=d.real("step_size"), controls=tuple(controls), steady_start=d.boolean("steady_start"))


def _params(d):
    surfaces = tuple(_surface(_Object(s, f"{d.key('surfaces')}[{i}]", _SURFACE))
                     for i, s in enumerate(d.list("surfaces")))
    gust = None if d.data["gust"] is None else _gust(d.object("gust", _GUST))
    return UVLMParams(surfaces=surfaces, R0_a=d.array("R0_a", 2), rho=d.real("rho"), V_inf=d.real("V_inf"),
                      alpha=d.real("alpha"), beta=d.real("beta"), wake_rows=d.integer("wake_rows"),
                      free_wake=d.boolean("free_wake"), core_radius=d.real("core_radius"),
                      epsilon=d.real("epsilon"), second_order_Gamma_dot=d.boolean("second_order_Gamma_dot"),
                      gust=gust, ref_point_a=d.array("ref_point_a", 1))


def _surface(d):
    return Surface(name=d.string("name"), node_indices=d.array("node_indices", 1, int), xi_a=d.array("xi_a", 3),
                   control_index=d.integer("control_index"), hinge_index=d.integer("hinge_index"),
                   ref_area=d.real("ref_area"), ref_chord=d.real("ref_chord"))


def _gust(d):
    return Gust(kind=d.string("kind"), length=d.real("length"), amplitude=d.real("amplitude"), x0=d.real("x0"),
                direction_G=tuple(d.array("direction_G", 1).tolist()))


class _Object:
    """One JSON object of the document with exactly the keys ``keys``; typed getters whose
    errors name the field by its path in the document."""

    def __init__(self, data, path, keys):
        self.data, self.path = data, path
        if not isinstance(data, dict):
            raise ValueError(f"{path or 'document'}: expected an object, got {type(data).__name__}")
        missing = [k for k in keys if k not in data]
        if missing:
            raise self.error(missing[0], "missing")
        unknown = sorted(set(data) - set(keys))
        if unknown:
            raise self.error(unknown[0], "unknown key")

    def key(self, key):
        return f"{self.path}.{key}" if self.path else key

    def error(self, key, text):
        return ValueError(f"{self.key(key)}: {text}")

    def _typed(self, key, types, what):
        value = self.data[key]
        if isinstance(value, bool) != (bool in types) or not isinstance(value, types):
            raise self.error(key, f"expected {what}, got {value!r}")
        return value

    def real(self, key):
        return float(self._typed(key, (int, float), "a number"))

    def integer(self, key):
        return self._typed(key, (int,), "an integer")

    def boolean(self, key):
        return self._typed(key, (bool,), "true or false")

    def string(self, key):
        return self._typed(key, (str,), "a string")

    def list(self, key):
        return self._typed(key, (list,), "a list")

    def object(self, key, keys):
        return _Object(self.data[key], self.key(key), keys)

    def array(self, key, ndim, dtype=float):
        """A ``ndim``-dimensional array of numbers (``dtype`` int: of integers)."""
        what = f"a {ndim}-d array of {'integers' if dtype is int else 'numbers'}"
        try:
            a = np.array(self.data[key])
        except ValueError:  # ragged nesting
            raise self.error(key, f"expected {what}") from None
        kinds = "iu" if dtype is int else "iuf"
        if a.ndim != ndim or (a.size and a.dtype.kind not in kinds):
            raise self.error(key, f"expected {what}, got {self.data[key]!r:.80}")
        return a.astype(dtype)
