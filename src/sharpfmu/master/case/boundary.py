"""Boundary condition ``[boundary]``: clamped nodes, or free flight about a reference node (none
in an aero-only case: ``NO_BOUNDARY``)."""
from dataclasses import dataclass


@dataclass(frozen=True)
class Boundary:
    """``kind`` = "clamped" (``nodes`` fixed to frame a) or "free" (``nodes`` = the one
    reference node that frame a is attached to; v_a, omega_a are then unknowns) or "none"
    (no ``[boundary]``: an aero-only case, whose beam is never solved)."""
    kind: str
    nodes: tuple

    @property
    def free_flight(self):
        return self.kind == "free"

    @property
    def reference_node(self):
        """The node frame a is attached to (free flight) or the first clamped node."""
        return self.nodes[0]


def _clamped(t, structure):
    refs = t.raw("nodes")
    if not isinstance(refs, list) or not refs:
        raise t.error("nodes", "expected a non-empty list of node references")
    nodes = [structure.node(r, f"{t.key('nodes')}[{i}]") for i, r in enumerate(refs)]
    if len(set(nodes)) != len(nodes):
        raise t.error("nodes", "a node is listed twice")
    return tuple(nodes)


def _free(t, structure):
    return (structure.node(t.raw("reference_node"), t.key("reference_node")),)


BOUNDARY_KINDS = {"clamped": _clamped, "free": _free}
NO_BOUNDARY = Boundary(kind="none", nodes=())  # a case without [boundary]


def parse_boundary(t, structure):
    """``[boundary]`` Table -> Boundary."""
    kind = t.string("kind", choices=tuple(BOUNDARY_KINDS))
    nodes = BOUNDARY_KINDS[kind](t, structure)
    t.done()
    return Boundary(kind=kind, nodes=nodes)
