"""SI units: parse a unit string such as "N.m", "m/s2" or "kg.m2" into FMI 2.0 BaseUnit exponents."""
import re

BASE_UNITS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")

# Each symbol as exponents of the FMI base units (all with factor 1: SI only).
_SYMBOLS = {
    "kg": {"kg": 1}, "m": {"m": 1}, "s": {"s": 1}, "A": {"A": 1}, "K": {"K": 1},
    "mol": {"mol": 1}, "cd": {"cd": 1}, "rad": {"rad": 1},
    "N": {"kg": 1, "m": 1, "s": -2},
    "Pa": {"kg": 1, "m": -1, "s": -2},
    "J": {"kg": 1, "m": 2, "s": -2},
    "W": {"kg": 1, "m": 2, "s": -3},
    "Hz": {"s": -1},
}
_FACTOR = re.compile(r"^([A-Za-z]+)(-?\d+)?$")


def base_exponents(unit: str) -> dict[str, int]:
    """Exponents of the base units in `unit` ("1" is dimensionless); ValueError if not parsable.

    Grammar: factors joined by "." with an optional integer power, one or more "/" dividing,
    e.g. "N.m", "m/s2", "kg/m3", "N.s/m", "kg.m2".
    """
    if unit == "1":
        return {}
    exps: dict[str, int] = {}
    for k, part in enumerate(unit.split("/")):
        sign = 1 if k == 0 else -1
        for factor in part.split("."):
            match = _FACTOR.match(factor)
            if not match or match.group(1) not in _SYMBOLS:
                raise ValueError(f"unit {unit!r}: unknown factor {factor!r} (known: {', '.join(_SYMBOLS)})")
            power = sign * int(match.group(2) or 1)
            for base, e in _SYMBOLS[match.group(1)].items():
                exps[base] = exps.get(base, 0) + e * power
    return {b: exps[b] for b in BASE_UNITS if exps.get(b)}
