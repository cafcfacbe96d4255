"""Lifting surfaces ``[[surfaces]]``: beam nodes carrying rigid chordwise sections (Eq. 33).

A surface runs along a path of beam nodes (its spanwise lattice lines, one per node).
Each section is a straight (or cambered) chord through its node: the leading edge lies
``elastic_axis * chord`` from the node along ``leading_edge`` (a axes, i.e. the node
triad in the reference configuration), the trailing edge ``(1 - elastic_axis) * chord``
behind it. Twist turns the section nose-up about the in-plane axis normal to the chord;
camber bends it along the surface normal (chord direction x span direction, up for a
wing laid from its left to its right tip with ``leading_edge = -x_a``). A ``control`` is a
flap (the aft chord_fraction, its hinge made a chordwise lattice line) or an all-moving
surface (the whole section about the line at x/c = hinge).
"""
import re
from types import SimpleNamespace

import numpy as np

from sharpfmu.common.rotations import crv_to_rotation
from sharpfmu.uvlm.params import CONTROL_KINDS, Surface
from sharpfmu.master.case.reader import CaseError

_IDENTIFIER = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def span_path(t, structure):
    """Global nodes of the surface's spanwise lines from ``beam`` or ``nodes`` (a node path)."""
    if t.has("beam") == t.has("nodes"):
        raise CaseError(f"{t.path}: give exactly one of 'beam' (all its nodes) or 'nodes' (a node path)")
    if t.has("beam"):
        beam = t.string("beam")
        if beam not in structure.beam_nodes:
            raise t.error("beam", f"unknown beam '{beam}' (beams: {sorted(structure.beam_nodes)})")
        return np.array(structure.beam_nodes[beam])
    refs = t.raw("nodes")
    if not isinstance(refs, list) or len(refs) < 2:
        raise t.error("nodes", f"expected a list of at least 2 node references, got {refs!r}")
    ends = [structure.node(r, f"{t.key('nodes')}[{i}]") for i, r in enumerate(refs)]
    path = [ends[0]]
    for i, (a, b) in enumerate(zip(ends[:-1], ends[1:])):
        path += _along_beam(structure, a, b, t, i)[1:]
    if len(set(path)) != len(path):
        raise t.error("nodes", "the node path passes a node twice")
    return np.array(path)


def _along_beam(structure, a, b, t, i):
    """Nodes from a to b along the beam holding both (in that order)."""
    for nodes in structure.beam_nodes.values():
        if a in nodes and b in nodes and a != b:
            ia, ib = nodes.index(a), nodes.index(b)
            return list(nodes[ia:ib + 1] if ia < ib else nodes[ib:ia + 1][::-1])
    raise t.error("nodes", f"{t.raw('nodes')[i]!r} and {t.raw('nodes')[i + 1]!r} are not distinct nodes "
                           "of one beam")


def path_fractions(R0_path):
    """Fraction of the node path's length (polyline through the nodes) at each node, (n,)."""
    d = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(R0_path, axis=0), axis=1))]
    return d / d[-1]


def per_node(t, name, default, fractions, *, positive=False, bounds=None):
    """A number, one number per spanwise line, or ``{ stations, values }``: linear in the fraction of
    the path length between stations from 0 to 1 (``fractions`` (n,) those of the lines), as an
    (n,) array (``default`` None: required)."""
    n = fractions.size
    value = t.raw(name) if default is None else t.raw(name, default)
    if isinstance(value, dict):
        arr = np.interp(fractions, *_stations(t.table(name)))
    elif isinstance(value, list):
        arr = t.as_array(name, value, (n,))
    else:
        arr = np.broadcast_to(t.as_array(name, value, ()), (n,)).astype(float)
    if positive and np.any(arr <= 0):
        raise t.error(name, f"must be > 0, got {value!r}")
    if bounds and np.any((arr < bounds[0]) | (arr > bounds[1])):
        raise t.error(name, f"must lie in [{bounds[0]}, {bounds[1]}], got {value!r}")
    return arr


def _stations(sub):
    """``{ stations = [0, ..., 1], values = [...] }``: (stations, values), stations strictly increasing."""
    raw = sub.raw("stations")
    k = len(raw) if isinstance(raw, list) else 0
    stations, values = sub.as_array("stations", raw, (k,)), sub.array("values", (k,))
    sub.done()
    if k < 2 or stations[0] != 0.0 or stations[-1] != 1.0 or np.any(np.diff(stations) <= 0):
        raise sub.error("stations", f"expected fractions of the path length from 0 to 1, strictly increasing, "
                                    f"got {raw!r}")
    return stations, values


def naca_camber(t, s):
    """z/c of the NACA 4-digit mean line ``camber = {max, position}`` at chord fractions s (0 if absent)."""
    if not t.has("camber"):
        return np.zeros_like(s)
    c = t.table("camber")
    m, p = c.real("max", nonnegative=True), c.real("position", 0.4)
    c.done()
    if not 0 < p < 1:
        raise c.error("position", f"must lie in (0, 1), got {p}")
    return np.where(s < p, m / p ** 2 * (2 * p * s - s ** 2), m / (1 - p) ** 2 * (1 - 2 * p + 2 * p * s - s ** 2))


def section_points(t, R0_path, chord, elastic_axis, twist, s, z):
    """xi_a (N+1, M+1, 3): chordwise points of every section relative to its node."""
    d = t.array("leading_edge", (3,), [-1.0, 0.0, 0.0])
    if np.linalg.norm(d) == 0:
        raise t.error("leading_edge", "must not be the zero vector")
    e_c = -d / np.linalg.norm(d)  # chord direction, leading to trailing edge
    e_s = np.gradient(R0_path, axis=0)
    e_s /= np.linalg.norm(e_s, axis=1, keepdims=True)
    n = np.cross(e_c, e_s)
    norm = np.linalg.norm(n, axis=1, keepdims=True)
    if np.any(norm < 1e-6):
        raise t.error("leading_edge", "must not be parallel to the span (the node path)")
    n /= norm
    axis = np.cross(n, e_c)  # in-plane, normal to the chord: nose-up twist axis
    xi = chord[:, None, None] * ((s[None, :, None] - elastic_axis[:, None, None]) * e_c
                                 + z[None, :, None] * n[:, None, :])
    return np.einsum("nij,nmj->nmi", crv_to_rotation(twist[:, None] * axis), xi)


def parse_control(t, s, controls):
    """The ``control`` table of a surface -> (stations s, Surface control fields); ``controls``: control
    names so far (appended). A flap's hinge becomes a chordwise lattice line (lattice.hinge_stations)."""
    from sharpfmu.uvlm import lattice
    if not t.has("control"):
        return s, {}
    c = t.table("control")
    label = c.string("name")
    if not _IDENTIFIER.match(label):
        raise c.error("name", f"must be an identifier (it names the FMU input delta_{label}), got {label!r}")
    kind = c.string("kind", "flap", choices=CONTROL_KINDS)
    fields = dict(control_kind=kind)
    if kind == "flap":
        if c.has("hinge"):
            raise c.error("hinge", "is for kind = 'all_moving'; a flap takes 'chord_fraction'")
        fraction = c.real("chord_fraction")
        if not 0 < fraction < 1:
            raise c.error("chord_fraction", f"must lie in (0, 1), got {fraction}")
        try:
            s, fields["hinge_index"] = lattice.hinge_stations(s, 1.0 - fraction)
        except ValueError as exc:
            raise c.error("chord_fraction", str(exc)) from None
    else:
        if c.has("chord_fraction"):
            raise c.error("chord_fraction", "is for kind = 'flap'; an all-moving surface takes 'hinge'")
        fields["hinge_fraction"] = c.real("hinge")
        if not 0 <= fields["hinge_fraction"] <= 1:
            raise c.error("hinge", f"must lie in [0, 1] (x/c from the leading edge), got {fields['hinge_fraction']}")
    c.done()
    if label not in controls:
        controls.append(label)
    fields["control_index"] = controls.index(label)
    return s, fields


def parse_surface(t, structure, controls):
    """One ``[[surfaces]]`` table -> sharpfmu.uvlm Surface; ``controls``: control names so far (appended)."""
    from sharpfmu.uvlm import lattice  # numba and the kernels: only for a case with surfaces
    name = t.string("name")
    nodes = span_path(t, structure)
    M = t.integer("M", minimum=1)
    s, control = parse_control(t, lattice.chord_distribution(M, t.string("spacing", "uniform", choices=("uniform", "cosine"))),
                               controls)
    fractions = path_fractions(structure.R0_a[nodes])
    chord = per_node(t, "chord", None, fractions, positive=True)
    xi = section_points(t, structure.R0_a[nodes], chord,
                        per_node(t, "elastic_axis", None, fractions, bounds=(0, 1)),
                        per_node(t, "twist", 0.0, fractions), s, naca_camber(t, s))
    surface = Surface(name=name, node_indices=nodes, xi_a=xi, **control,
                      ref_area=t.real("ref_area", 0.0, nonnegative=True),
                      ref_chord=t.real("ref_chord", 0.0, nonnegative=True))
    t.done()
    try:
        lattice.check_geometry(surface, SimpleNamespace(X_a=(structure.R0_a[nodes][:, None] + xi).transpose(1, 0, 2)))
    except ValueError as exc:
        raise CaseError(f"{t.path}: reference lattice refused: {exc}") from None
    return surface


def parse_surfaces(root, structure):
    """``[[surfaces]]`` -> (tuple of Surface, tuple of control names in input order)."""
    surfaces, controls = [], []
    for t in root.table_list("surfaces"):
        surface = parse_surface(t, structure, controls)
        if any(s.name == surface.name for s in surfaces):
            raise t.error("name", f"duplicate surface name {surface.name!r}")
        surfaces.append(surface)
    return tuple(surfaces), tuple(controls)
