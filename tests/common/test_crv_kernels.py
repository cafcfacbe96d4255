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


@njit
def _section_velocities(Psi, R_a, R_a_dot, Psi_dot, v_a, omega_a, out):
    """The numba twin at every point into out (n, 4, 3): V_B, Omega_B, T Psi_dot, C^{Ba} omega_a."""
    for i in range(Psi.shape[0]):
        psi = (Psi[i, 0], Psi[i, 1], Psi[i, 2])
        got = k.section_velocities(k.coefficients(psi), psi, (R_a[i, 0], R_a[i, 1], R_a[i, 2]),
                                   (R_a_dot[i, 0], R_a_dot[i, 1], R_a_dot[i, 2]),
                                   (Psi_dot[i, 0], Psi_dot[i, 1], Psi_dot[i, 2]),
                                   (v_a[0], v_a[1], v_a[2]), (omega_a[0], omega_a[1], omega_a[2]))
        for m in range(4):
            for c in range(3):
                out[i, m, c] = got[m][c]


def test_section_velocities_twin_matches_numpy():
    """crv_kernels.section_velocities against rotations.section_velocities (Eq. 14) at nodes with
    |Psi| across the series switch up to pi, real and complex (complex-step-like and O(1) imaginary parts)."""
    rng = np.random.default_rng(5)
    mags = np.array([0.0, 1e-7, 0.05, 0.0999, 0.1001, 0.5, 2.0, 3.1])
    axes = rng.normal(size=(mags.size, 3))
    for imag in (0.0, 1e-20, 0.3):
        cplx = lambda *shape: rng.normal(size=shape) + 1j * imag * rng.normal(size=shape)  # noqa: E731
        Psi = axes / np.linalg.norm(axes, axis=1)[:, None] * mags[:, None] + 1j * imag * rng.normal(size=axes.shape)
        R_a, R_a_dot, Psi_dot = cplx(mags.size, 3), cplx(mags.size, 3), cplx(mags.size, 3)
        v_a, omega_a = cplx(3), cplx(3)
        C_aB, V_a, V_B, Omega_B = rot.section_velocities(Psi, R_a, R_a_dot, Psi_dot, v_a, omega_a)
        out = np.zeros((mags.size, 4, 3), dtype=complex)
        _section_velocities(Psi, R_a, R_a_dot, Psi_dot, v_a, omega_a, out)
        T_Psi_dot = np.einsum("nij,nj->ni", rot.crv_tangent(Psi), Psi_dot)
        omega_B = np.einsum("nji,j->ni", C_aB, omega_a)
        for got, want in zip(np.moveaxis(out, 1, 0), (V_B, Omega_B, T_Psi_dot, omega_B)):
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-14 * (1 + np.abs(want).max()))
            if imag == 1e-20:  # the complex-step derivatives agree too
                np.testing.assert_allclose(got.imag / imag, want.imag / imag, rtol=0, atol=1e-13)
