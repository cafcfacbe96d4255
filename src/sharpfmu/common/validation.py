"""Input checks shared by the libraries: one place that names the bad parameter."""
import numbers

import numpy as np


def finite_array(name, value, shape):
    """``value`` as a float array of ``shape`` (None entries free), or ValueError naming ``name``."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim != len(shape) or any(s is not None and s != d for s, d in zip(shape, arr.shape)):
        raise ValueError(f"{name}: expected shape {tuple(shape)}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: contains NaN or inf")
    return arr


def finite_number(name, value, *, positive=False):
    """``value`` as a finite float (``positive``: also > 0), or ValueError naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not np.isfinite(value):
        raise ValueError(f"{name}: expected a finite number, got {value!r}")
    if positive and not value > 0:
        raise ValueError(f"{name}: must be > 0, got {value!r}")
    return float(value)


def flag(name, value):
    """``value`` as a bool (a Python or numpy bool only), or ValueError naming ``name``."""
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name}: expected true or false, got {value!r}")
    return bool(value)


def index(name, value, size=None, minimum=0):
    """``value`` as an int in ``minimum``..``size - 1`` (no upper bound without ``size``), or
    ValueError naming ``name``."""
    integer = isinstance(value, (int, np.integer)) and not isinstance(value, bool)
    if not integer or value < minimum or (size is not None and value >= size):
        bounds = f"{minimum}..{size - 1}" if size is not None else f">= {minimum}"
        raise ValueError(f"{name}: expected an integer {bounds}, got {value!r}")
    return int(value)
