"""Input checks shared by the libraries: one place that names the bad parameter."""
import numpy as np


def finite_array(name, value, shape):
    """``value`` as a float array of ``shape`` (None entries free), or ValueError naming ``name``."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim != len(shape) or any(s is not None and s != d for s, d in zip(shape, arr.shape)):
        raise ValueError(f"{name}: expected shape {tuple(shape)}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: contains NaN or inf")
    return arr
