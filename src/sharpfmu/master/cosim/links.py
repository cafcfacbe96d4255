"""Connections between units: outputs of one copied to inputs of another each step."""
from dataclasses import dataclass, field

import numpy as np


@dataclass(eq=False)
class Link:
    """``src.names -> dst.names`` (same order); value references resolved at construction."""
    src: object
    dst: object
    src_names: tuple
    dst_names: tuple
    src_vr: np.ndarray = field(init=False)
    dst_vr: np.ndarray = field(init=False)

    def __post_init__(self):
        if len(self.src_names) != len(self.dst_names):
            raise ValueError(f"link {self.src.name} -> {self.dst.name}: {len(self.src_names)} outputs "
                             f"for {len(self.dst_names)} inputs")
        self.src_vr = self.src.refs(self.src_names)
        self.dst_vr = self.dst.refs(self.dst_names)

    def read(self):
        """Current values of the source outputs."""
        return self.src.get(self.src_vr)

    def write(self, values):
        self.dst.set(self.dst_vr, values)

    def transfer(self):
        self.write(self.read())


def connections(units):
    """(src, dst, names) for every output of a unit that is an input of another unit with the
    same name (sharpfmu's FMUs name the quantities they exchange alike: R_a[3,2], F_a[5,3], ...);
    a unit is anything with ``name`` and ``names(causality)``."""
    found = []
    for src in units:
        outputs = set(src.names("output"))
        for dst in units:
            if dst is src:
                continue
            shared = tuple(n for n in dst.names("input") if n in outputs)
            if shared:
                found.append((src, dst, shared))
    return found


def links_by_name(units):
    """Links of ``connections(units)``."""
    return [Link(src, dst, names, names) for src, dst, names in connections(units)]
