"""Beams, named points and joints: ``[structure]``, ``[points]``, ``[beams.NAME]`` -> node arrays.

Joints are shared nodes. A beam's ``start``/``end`` is either coordinates in frame a
or a node reference: ``"P"`` (a point of ``[points]``; every beam using it shares one
node) or ``"beam.start"``, ``"beam.end"``, ``"beam.NAME"`` (a named point of that beam)
or ``"beam.K"`` (its K-th node, 0 at its start). A beam's reference line is straight or a
circular ``arc``; its element ends sit at a ``spacing`` law or at explicit ``stations``
(sharpfmu.beam.geometry). A beam without a ``section`` is only a reference line carrying
lattice lines (the rigid lattice of the aero-only studies): no stiffness, no mass.
"""
from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np

from sharpfmu.beam.geometry import SPACINGS, CircularArc, StraightLine, spaced_fractions, station_fractions
from sharpfmu.beam.element import node_section_frame
from sharpfmu.beam.model import BeamModel, line_beam
from sharpfmu.master.case.reader import CaseError
from sharpfmu.master.case.sections import parse_section
from sharpfmu.master.case.size import beam_bytes, check_size


@dataclass(frozen=True)
class BeamSpec:
    """One ``[beams.NAME]`` table, validated but not yet numbered."""
    name: str
    path: str
    start: object  # (3,) array or reference string
    end: object
    n_elem: int
    n_points: int  # nodes along the beam
    section: object  # None: a reference line only (no stiffness, no mass)
    y_ref: np.ndarray
    points: dict  # point name -> local node index
    fractions: np.ndarray  # of the length, at every node
    arc: tuple | None  # ("centre" or "through", (3,) point in a), None: straight


@dataclass(frozen=True)
class Structure:
    """Numbered nodes and elements of all beams, with the name of every addressable node.

    ``beam_nodes[name]``: global node indices along that beam; ``beam_elements[name]``:
    its element indices; ``points``: global ``[points]`` name -> node; ``lines_only``: the beams
    without a section (reference lines of the aero-only studies; their S, M_cs are zero).
    """
    R0_a: np.ndarray
    connectivity: np.ndarray
    y_ref_a: np.ndarray
    S: np.ndarray
    M_cs: np.ndarray
    sigma_scaled: np.ndarray
    element_nodes: int
    stiffness_scale: float
    beam_specs: dict
    beam_nodes: dict
    beam_elements: dict
    points: dict
    lines_only: tuple = ()

    @property
    def n_nodes(self):
        return self.R0_a.shape[0]

    def node(self, ref, key="node"):
        """Global index of node reference ``ref``; ``key`` names the field in errors."""
        return resolve_node(ref, key, self.beam_specs, self.beam_nodes, self.points)

    def section_frame(self, ref, key="node"):
        """C_sec (3, 3), the cross-section frame (columns x, y, z in a) at the node ``ref`` of a beam
        (``"beam.end"``, ``"beam.K"``, ...; the beam decides at a joint), sharpfmu.beam.element."""
        node = self.node(ref, key)
        if "." not in ref:
            raise CaseError(f"{key}: '{ref}' is a joint of {len(self._beams_at(node))} beam(s): name the beam "
                            f"whose section frame counts ('beam.start', 'beam.end', 'beam.K')")
        model = BeamModel(self.R0_a, self.connectivity, self.y_ref_a, self.S, self.M_cs)
        return node_section_frame(model, node, self.beam_elements[ref.split(".", 1)[0]])

    def _beams_at(self, node):
        return [name for name, nodes in self.beam_nodes.items() if node in nodes]


def resolve_node(ref, key, specs, beam_nodes, points):
    """Global node of reference ``ref`` among the beams numbered so far."""
    if not isinstance(ref, str):
        raise CaseError(f"{key}: expected a node reference string such as 'wing.end', got {ref!r}")
    if "." not in ref:
        if ref not in points:
            raise CaseError(f"{key}: unknown point '{ref}' (points: {sorted(points)})")
        return points[ref]
    beam, local = ref.split(".", 1)
    if beam not in beam_nodes:
        raise CaseError(f"{key}: unknown beam '{beam}' in '{ref}' (beams: {sorted(beam_nodes)})")
    return beam_nodes[beam][_local_index(specs[beam], local, ref, key)]


def _local_index(spec, local, ref, key):
    if local == "start":
        return 0
    if local == "end":
        return spec.n_points - 1
    if local in spec.points:
        return spec.points[local]
    if local.isdigit() and int(local) < spec.n_points:
        return int(local)
    raise CaseError(f"{key}: beam '{spec.name}' has no node '{local}' (in '{ref}'; use start, end, "
                    f"0..{spec.n_points - 1} or one of {sorted(spec.points)})")


def _end(t, name):
    value = t.raw(name)
    return value if isinstance(value, str) else t.as_array(name, value, (3,))


def _beam_points(t, fractions):
    """``points = {name = fraction}``: named nodes at a fraction of the beam length;
    ``fractions`` those of the beam's nodes."""
    sub = t.table("points", {})
    out = {}
    for name in sub.names():
        if name in ("start", "end") or name.isdigit():
            raise sub.error(name, "reserved point name (start, end and numbers are predefined)")
        frac = sub.real(name)
        k = int(np.argmin(np.abs(fractions - frac)))
        if abs(fractions[k] - frac) > 1e-9:
            raise sub.error(name, f"fraction {frac} of the length is not at a node "
                                  f"(the nearest node is at {fractions[k]:g})")
        out[name] = k
    sub.done()
    return out


def _fractions(t, element_nodes):
    """Node fractions of the length: element ends at ``stations``, or ``n_elem`` at a ``spacing`` law."""
    if t.has("stations"):
        for key in ("n_elem", "spacing"):
            if t.has(key):
                raise t.error(key, "not with 'stations' (they give the elements)")
        value = t.raw("stations")
        try:
            return station_fractions(t.as_array("stations", value, (len(value) if isinstance(value, list) else 0,)),
                                     element_nodes)
        except ValueError as exc:
            raise CaseError(f"{t.path}.{exc}") from None
    n_elem = t.integer("n_elem", minimum=1)
    check_size(t.key("n_elem"), f"the beam model ({n_elem} elements)", beam_bytes(n_elem, element_nodes))  # before its nodes
    return spaced_fractions(n_elem, element_nodes, t.string("spacing", "uniform", choices=tuple(SPACINGS)))


def _arc(t):
    """``arc = { centre = [x, y, z] }`` or ``arc = { through = [x, y, z] }``, or None (straight)."""
    if not t.has("arc"):
        return None
    sub = t.table("arc")
    given = [k for k in ("centre", "through") if sub.has(k)]
    if len(given) != 1:
        raise CaseError(f"{sub.path}: give exactly one of 'centre' or 'through' (got {given or 'none'})")
    arc = (given[0], sub.array(given[0], (3,)))
    sub.done()
    return arc


def parse_beam(name, t, sections, element_nodes):
    """Validate ``[beams.NAME]``; ``sections`` maps names to parsed sections."""
    fractions = _fractions(t, element_nodes)
    n_elem = (fractions.size - 1) // (element_nodes - 1)
    sec = t.raw("section", None)
    if sec is None:
        section = None
    elif isinstance(sec, str):
        if sec not in sections:
            raise t.error("section", f"unknown section '{sec}' (sections: {sorted(sections)})")
        section = sections[sec]
    else:
        section = parse_section(t.table("section"))
    y_ref = t.array("y_ref", (3,))
    spec = BeamSpec(name=name, path=t.path, start=_end(t, "start"), end=_end(t, "end"), n_elem=n_elem,
                    n_points=fractions.size, section=section, y_ref=y_ref, points=_beam_points(t, fractions),
                    fractions=fractions, arc=_arc(t))
    t.done()
    return spec


def _order(specs):
    """Beam names so that every beam comes after the beams its start/end refer to."""
    order, state = [], {}

    def visit(name, key):
        if state.get(name) == "done":
            return
        if state.get(name) == "visiting":
            raise CaseError(f"{key}: circular beam references")
        state[name] = "visiting"
        spec = specs[name]
        for which in ("start", "end"):
            ref = getattr(spec, which)
            if isinstance(ref, str) and "." in ref:
                other = ref.split(".", 1)[0]
                if other not in specs:
                    raise CaseError(f"{spec.path}.{which}: unknown beam '{other}' in '{ref}' "
                                    f"(beams: {sorted(specs)})")
                visit(other, f"{spec.path}.{which}")
        state[name] = "done"
        order.append(name)

    for name in specs:
        visit(name, f"beams.{name}")
    return order


_NO_SECTION = SimpleNamespace(S=np.zeros((6, 6)), M_cs=np.zeros((6, 6)), sigma_scaled=False)  # a reference line


class _Numbering:
    """Accumulates nodes and elements beam by beam."""

    def __init__(self, points, element_nodes):
        self.point_xyz, self.nn = points, element_nodes
        self.coords, self.points, self.beam_nodes, self.beam_elements = [], {}, {}, {}
        self.conn, self.y_ref, self.S, self.M, self.sigma_scaled = [], [], [], [], []
        self.specs = {}

    def _new(self, x):
        self.coords.append(np.asarray(x, float))
        return len(self.coords) - 1

    def _resolve(self, spec, which):
        """(node index or None, coordinates) of a beam end."""
        value, key = getattr(spec, which), f"{spec.path}.{which}"
        if not isinstance(value, str):
            return None, value
        if "." not in value and value in self.point_xyz and value not in self.points:
            self.points[value] = self._new(self.point_xyz[value])
        idx = resolve_node(value, key, self.specs, self.beam_nodes, self.points)
        return idx, self.coords[idx]

    def add(self, spec):
        i0, x0 = self._resolve(spec, "start")
        i1, x1 = self._resolve(spec, "end")
        if np.linalg.norm(x1 - x0) <= 1e-12 or (i0 is not None and i0 == i1):
            raise CaseError(f"{spec.path}.end: zero-length beam (start and end coincide)")
        line = _line(spec, x0, x1)
        tangents = line.tangent(spec.fractions)
        if np.linalg.norm(np.cross(tangents, spec.y_ref), axis=1).min() <= 1e-6 * np.linalg.norm(spec.y_ref):
            raise CaseError(f"{spec.path}.y_ref: must not be zero or parallel to the beam")
        section = spec.section or _NO_SECTION
        R0, conn, y, S, M = line_beam(line, spec.fractions, self.nn, section.S, section.M_cs, spec.y_ref)
        nodes = [i0 if i0 is not None else self._new(R0[0])]
        nodes += [self._new(x) for x in R0[1:-1]]
        nodes.append(i1 if i1 is not None else self._new(R0[-1]))
        e0 = len(self.conn)
        self.conn.extend(np.asarray(nodes)[conn])
        self.y_ref.extend(y)
        self.S.extend(S)
        self.M.extend(M)
        self.sigma_scaled.extend([section.sigma_scaled] * len(S))
        self.specs[spec.name] = spec
        self.beam_nodes[spec.name] = tuple(nodes)
        self.beam_elements[spec.name] = range(e0, len(self.conn))


def _line(spec, x0, x1):
    """The beam's reference line from its resolved ends: straight, or the arc of ``spec.arc``."""
    if spec.arc is None:
        return StraightLine(x0, x1)
    kind, point = spec.arc
    try:
        return CircularArc.about(x0, x1, point) if kind == "centre" else CircularArc.through(x0, point, x1)
    except ValueError as exc:
        raise CaseError(f"{spec.path}.arc.{exc}") from None


def parse_points(t):
    """``[points]``: name -> (3,) coordinates in a [m]."""
    sub = t.table("points", {})
    out = {}
    for name in sub.names():
        if "." in name:
            raise sub.error(name, "point names must not contain '.'")
        out[name] = sub.array(name, (3,))
    sub.done()
    return out


def build_structure(root, sections):
    """Structure from the file's root Table (reads [structure], [points], [beams])."""
    st = root.table("structure", {})
    nn = st.integer("element_nodes", 2, choices=(2, 3))
    scale = st.real("stiffness_scale", 1.0, positive=True)
    st.done()
    points = parse_points(root)
    specs = {name: parse_beam(name, t, sections, nn) for name, t in root.tables("beams").items()}
    if not specs:
        raise CaseError("beams: a case needs at least one beam")
    n_elem, largest = sum(s.n_elem for s in specs.values()), max(specs.values(), key=lambda s: s.n_elem)
    check_size(f"{largest.path}.n_elem", f"the beam model ({n_elem} elements)", beam_bytes(n_elem, nn))  # all beams
    numbering = _Numbering(points, nn)
    for name in _order(specs):
        numbering.add(specs[name])
    for name in points:
        if name not in numbering.points:
            raise CaseError(f"points.{name}: not used by any beam")
    return Structure(R0_a=np.array(numbering.coords), connectivity=np.array(numbering.conn, dtype=np.int64),
                     y_ref_a=np.array(numbering.y_ref), S=np.array(numbering.S), M_cs=np.array(numbering.M),
                     sigma_scaled=np.array(numbering.sigma_scaled, dtype=bool),
                     element_nodes=nn, stiffness_scale=scale, beam_specs=specs,
                     beam_nodes=numbering.beam_nodes, beam_elements=numbering.beam_elements,
                     points=numbering.points,
                     lines_only=tuple(name for name, spec in specs.items() if spec.section is None))
