"""Allocation-free numba versions of the CRV operators of ``rotations.py``, for kernels.

Vectors are 3-tuples and the operators are applied to a vector instead of being formed
as matrices, using ``Psi~Psi~ = Psi Psi^T - phi^2 I``:

* ``C^{aB} x = (1 - c2 phi^2) x + s1 Psi~x + c2 Psi (Psi.x)`` (Rodrigues), ``C^{Ba} x``
  with ``-s1``;
* ``T x = (1 - s3 phi^2) x - c2 Psi~x + s3 Psi (Psi.x)`` (Eq. 13), ``T^T x`` with ``+c2``;
* ``A(Psi, v) y = d(T v)/dPsi y`` and ``A^T y`` (see ``rotations.crv_tangent_derivative``);
* the section velocities of Eq. (14) (``rotations.section_velocities``).

with ``s1 = sin/phi``, ``c2 = (1-cos)/phi^2``, ``s3 = (phi-sin)/phi^3``. Arithmetic is
complex128 so that the beam's tangents can be complex-step derivatives. Tested against
``rotations.py``.
"""
import numpy as np
from numba import njit

_SMALL = 1e-2
_J = dict(cache=True, error_model="numpy")  # see beam.kernels._J


@njit(**_J)
def add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


@njit(**_J)
def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


@njit(**_J)
def scale(s, a):
    return (s * a[0], s * a[1], s * a[2])


@njit(**_J)
def axpy(s, a, b):
    """``s a + b``."""
    return (s * a[0] + b[0], s * a[1] + b[1], s * a[2] + b[2])


@njit(**_J)
def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(**_J)
def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@njit(**_J)
def coefficients(psi):
    """``(phi^2, s1, c2, s3, da, db)`` with da = (2-2cos-phi sin)/phi^4 and
    db = (3 sin - 2 phi - phi cos)/phi^5; Taylor series below phi = 0.1."""
    p2 = dot(psi, psi)
    if p2.real < _SMALL:
        s1 = 1.0 + p2 * (-1 / 6 + p2 * (1 / 120 + p2 * (-1 / 5040 + p2 / 362880)))
        c2 = 0.5 + p2 * (-1 / 24 + p2 * (1 / 720 + p2 * (-1 / 40320 + p2 / 3628800)))
        s3 = 1 / 6 + p2 * (-1 / 120 + p2 * (1 / 5040 + p2 * (-1 / 362880 + p2 / 39916800)))
        da = 1 / 12 + p2 * (-1 / 180 + p2 * (1 / 6720 - p2 / 453600))
        db = -1 / 60 + p2 * (1 / 1260 + p2 * (-1 / 60480 + p2 / 4989600))
    else:
        p = np.sqrt(p2)
        s, c = np.sin(p), np.cos(p)
        s1 = s / p
        c2 = (1 - c) / p2
        s3 = (p - s) / (p2 * p)
        da = (2 - 2 * c - p * s) / (p2 * p2)
        db = (3 * s - 2 * p - p * c) / (p2 * p2 * p)
    return p2, s1, c2, s3, da, db


@njit(**_J)
def _combine(psi, x, k_eye, k_cross, k_outer):
    """``k_eye x + k_cross Psi~x + k_outer Psi (Psi.x)``."""
    cx = cross(psi, x)
    px = dot(psi, x)
    return (k_eye * x[0] + k_cross * cx[0] + k_outer * psi[0] * px,
            k_eye * x[1] + k_cross * cx[1] + k_outer * psi[1] * px,
            k_eye * x[2] + k_cross * cx[2] + k_outer * psi[2] * px)


@njit(**_J)
def rot(co, psi, x):
    """``C^{aB}(Psi) x`` with ``co = coefficients(Psi)``."""
    return _combine(psi, x, 1 - co[2] * co[0], co[1], co[2])


@njit(**_J)
def rot_t(co, psi, x):
    """``C^{Ba}(Psi) x``."""
    return _combine(psi, x, 1 - co[2] * co[0], -co[1], co[2])


@njit(**_J)
def tan(co, psi, x):
    """``T(Psi) x`` (Eq. 13)."""
    return _combine(psi, x, 1 - co[3] * co[0], -co[2], co[3])


@njit(**_J)
def tan_t(co, psi, x):
    """``T(Psi)^T x``."""
    return _combine(psi, x, 1 - co[3] * co[0], co[2], co[3])


@njit(**_J)
def dtan(co, psi, v, y):
    """``A(Psi, v) y`` with ``A = d(T(Psi) v)/dPsi``."""
    c2, s3, da, db = co[2], co[3], co[4], co[5]
    pv = cross(psi, v)
    ppv = cross(psi, pv)
    py = dot(psi, y)
    out = scale(c2, cross(v, y))
    out = axpy(da * py, pv, out)
    out = axpy(s3 * dot(psi, v), y, out)
    out = axpy(s3 * dot(v, y), psi, out)
    out = axpy(-2 * s3 * py, v, out)
    return axpy(db * py, ppv, out)


@njit(**_J)
def dtan_t(co, psi, v, y):
    """``A(Psi, v)^T y``."""
    c2, s3, da, db = co[2], co[3], co[4], co[5]
    pv = cross(psi, v)
    ppv = cross(psi, pv)
    out = scale(-c2, cross(v, y))
    out = axpy(da * dot(pv, y) + db * dot(ppv, y) - 2 * s3 * dot(v, y), psi, out)
    out = axpy(s3 * dot(psi, v), y, out)
    return axpy(s3 * dot(psi, y), v, out)


@njit(**_J)
def section_velocities(co, psi, R_a, R_a_dot, psi_dot, v_a, omega_a):
    """Eq. (14) at one point, the allocation-free twin of ``rotations.section_velocities``:
    ``(V_B, Omega_B, T Psi_dot, C^{Ba} omega_a)`` (the last two, the parts of Omega_B, for
    its time derivative) with ``co = coefficients(Psi)``."""
    omega_rel = tan(co, psi, psi_dot)
    V_B = rot_t(co, psi, add(add(R_a_dot, cross(omega_a, R_a)), v_a))
    omega_B = rot_t(co, psi, omega_a)
    return V_B, add(omega_rel, omega_B), omega_rel, omega_B


@njit(**_J)
def equivalent_near(psi, ref):
    """Equivalent CRV ``Psi (1 + 2 pi k/|Psi|)`` closest to ``ref`` (branch from real parts)."""
    phi = np.sqrt(psi[0].real ** 2 + psi[1].real ** 2 + psi[2].real ** 2)
    if phi < 1e-12:
        return psi
    proj = (ref[0].real * psi[0].real + ref[1].real * psi[1].real + ref[2].real * psi[2].real) / phi
    k = round((proj - phi) / (2 * np.pi))  # the builtin (half to even, as np.round): np.round compiles 0.5 s
    if k == 0:
        return psi
    return scale(1 + 2 * np.pi * k / np.sqrt(dot(psi, psi)), psi)
