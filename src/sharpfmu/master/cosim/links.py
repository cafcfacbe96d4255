"""Links between units, port by port: the outputs of one copied to the inputs of another each step.

The exchanged quantities are the ports of ``sharpfmu.common.ports`` (``ports.EXCHANGED`` and a
``ports.control(name)`` and ``ports.control_rate(name)`` per control surface). A unit declares a port by declaring all of its
variables (``R_a[1,1]`` ... ``R_a[n,3]``); ``port_connections`` links each port that one unit
outputs and another inputs, and refuses a port declared only in part or with other sizes.
A unit is anything with ``name`` and ``names(causality)`` (a ``Unit``, an FMU's model description).
A unit whose variables are not ports (a controller FMU of another tool) is linked by explicit
``Connection``s, output name to input name (``connections``, ``port_links(units, explicit)``).
"""
from dataclasses import dataclass, field
import re

import numpy as np

from sharpfmu.common import ports

_CONTROL = re.compile(r"^delta_(?P<rate>dot_)?(?P<name>[A-Za-z_]\w*)$")  # ports.control(_rate)(name).name
_EXCHANGED = {p.name: p for p in ports.EXCHANGED}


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


def declared_ports(unit, causality) -> dict:
    """{port: its variable names} of the exchanged ports the unit declares with ``causality``
    ('input' or 'output'); ValueError naming the unit and the port when only some of a port's
    variables are there."""
    found = {}
    for n in unit.names(causality):
        base, index = ports.split_name(n)
        control = not index and _CONTROL.match(base)  # a scalar delta_NAME or delta_dot_NAME
        port = _EXCHANGED.get(base) or (_control_port(control) if control else None)
        if port is not None:
            found.setdefault(port, []).append((n, index))
    declared = {}
    for port, named in found.items():
        have, indices = [n for n, _ in named], [i for _, i in named]
        if any(len(i) != len(port.shape) for i in indices):
            raise ValueError(f"{unit.name}: {causality} port {port.name} of shape {port.shape} is declared with "
                             f"other than {len(port.shape)} indices per variable")
        sizes = {d: max(i[k] for i in indices) for k, d in enumerate(port.shape) if isinstance(d, str)}
        names = port.names(**sizes)
        missing, extra = [n for n in names if n not in have], [n for n in have if n not in names]
        if missing or extra:
            raise ValueError(f"{unit.name}: {causality} port {port.name} of shape {port.sized(**sizes)} declared in "
                             f"part ({_some('missing', missing)}{_some('not of the port', extra)}); a unit declares "
                             "every variable of a port or none")
        declared[port] = names
    return declared


def _control_port(match):
    """The control port (deflection or rate) of a ``_CONTROL`` match."""
    return (ports.control_rate if match["rate"] else ports.control)(match["name"])


def _some(label, names):
    return f"{label} {', '.join(names[:3])}{' ...' if len(names) > 3 else ''}; " if names else ""


def port_connections(units) -> list:
    """(src, dst, names) for every pair of units where ``src`` outputs and ``dst`` inputs the same
    ports, ``names`` the variables of those ports in the order ``dst`` declares its inputs;
    ValueError when the two declare a port with different sizes (e.g. other node counts) or
    when two units output the same input of a third (e.g. v_a from a rigid flightdyn and a beam)."""
    found, source = [], {}
    outputs = {u.name: declared_ports(u, "output") for u in units}
    inputs = {u.name: declared_ports(u, "input") for u in units}
    for src in units:
        for dst in units:
            if dst is src:
                continue
            shared = set()
            for port in outputs[src.name].keys() & inputs[dst.name].keys():
                if outputs[src.name][port] != inputs[dst.name][port]:
                    raise ValueError(f"port {port.name}: {src.name} outputs {len(outputs[src.name][port])} variables, "
                                     f"{dst.name} inputs {len(inputs[dst.name][port])} (built for different models?)")
                shared.update(outputs[src.name][port])
            names = tuple(n for n in dst.names("input") if n in shared)
            for name in names:
                other = source.setdefault((dst.name, name), src.name)
                if other != src.name:
                    raise ValueError(f"{dst.name} input {name!r} is an output of both {other} and {src.name}: "
                                     "a rigid case ([flight] dynamics = 'rigid') runs uvlm + flightdyn without a beam")
            if names:
                found.append((src, dst, names))
    return found


@dataclass(frozen=True)
class Connection:
    """The Real output ``src_name`` of the unit named ``src`` copied to the input ``dst_name`` of
    the unit named ``dst`` (FMI names, e.g. ``Connection("flightdyn", "altitude", "controller", "h")``)."""
    src: str
    src_name: str
    dst: str
    dst_name: str


def connections(units, explicit=()) -> list:
    """(src, dst, src_names, dst_names) for every pair of units linked: the ports of
    ``port_connections(units)`` (the same names on both sides) followed by the ``explicit``
    Connections of the pair; ValueError naming the connection when its unit or variable is
    not there (an output of ``src``, an input of ``dst``) or when its input is fed already."""
    by_name = {u.name: u for u in units}
    found = {(src.name, dst.name): (src, dst, list(names), list(names)) for src, dst, names in port_connections(units)}
    fed = {(dst, n): src for (src, dst), (_, _, _, names) in found.items() for n in names}
    for c in explicit:
        for unit, name, causality in ((c.src, c.src_name, "output"), (c.dst, c.dst_name, "input")):
            if unit not in by_name:
                raise ValueError(f"connection {_text(c)}: no unit {unit!r} (units: {', '.join(by_name)})")
            if name not in by_name[unit].names(causality):
                raise ValueError(f"connection {_text(c)}: {unit} has no Real {causality} {name!r}")
        if (c.dst, c.dst_name) in fed:
            raise ValueError(f"connection {_text(c)}: {c.dst} input {c.dst_name!r} is fed by "
                             f"{fed[c.dst, c.dst_name]} already")
        fed[c.dst, c.dst_name] = c.src
        pair = found.setdefault((c.src, c.dst), (by_name[c.src], by_name[c.dst], [], []))
        pair[2].append(c.src_name)
        pair[3].append(c.dst_name)
    return [(src, dst, tuple(a), tuple(b)) for src, dst, a, b in found.values()]


def _text(c):
    return f"{c.src}.{c.src_name} -> {c.dst}.{c.dst_name}"


def port_links(units, explicit=()) -> list:
    """Links of ``connections(units, explicit)``: port by port, and the explicit Connections."""
    return [Link(src, dst, a, b) for src, dst, a, b in connections(units, explicit)]
