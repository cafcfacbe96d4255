"""The allocation-free numba CRV operators agree with the vectorised numpy ones."""
import numpy as np
from numba import njit

from sharpfmu.common import crv_kernels as k
from sharpfmu.common import rotations as rot


@njit
def _apply_all(psi, v, x):
    co = k.coefficients(psi)
    return (k.rot(co, psi, x), k.rot_t(co, psi, x), k.tan(co, psi, x), k.tan_t(co, psi, x),
            k.dtan(co, psi, v, x), k.dtan_t(co, psi, v, x))


def test_operators_match_numpy_matrices():
    rng = np.random.default_rng(3)
    for mag in (0.0, 1e-7, 0.05, 0.1, 0.5, 2.0, 3.1):
        axis = rng.normal(size=3)
        Psi = axis / np.linalg.norm(axis) * mag
        v, x = rng.normal(size=(2, 3))
        C, T, A = rot.crv_to_rotation(Psi), rot.crv_tangent(Psi), rot.crv_tangent_derivative(Psi, v)
        want = (C @ x, C.T @ x, T @ x, T.T @ x, A @ x, A.T @ x)
        got = _apply_all(tuple(Psi + 0j), tuple(v + 0j), tuple(x + 0j))
        for g, w in zip(got, want):
            np.testing.assert_allclose(np.real(g), w, atol=1e-14)


def test_equivalent_crv_matches_numpy():
    axis = np.array([0.0, 0.6, 0.8])
    a, b = axis * (np.pi - 0.2), -axis * (np.pi - 0.3)
    got = k.equivalent_near(tuple(b + 0j), tuple(a + 0j))
    np.testing.assert_allclose(np.real(got), rot.crv_equivalent_near(b, a), atol=1e-14)
