"""The strains of Eqs. (10)-(12) once: element.strains_B against closed forms, its numba twin
kernels.strains_B, and the kernel's internal forces as the gradient of the strain energy."""
import numpy as np
import pytest
from numba import njit

from sharpfmu.beam import diagnostics as dg
from sharpfmu.beam.assembly import BeamSystem
from sharpfmu.beam.element import strains_B
from sharpfmu.beam.kernels import strains_B as strains_B_kernel
from sharpfmu.beam.loads import BeamLoads
from sharpfmu.beam.state import BeamState, FrameState
from sharpfmu.common.crv_kernels import coefficients
from sharpfmu.common.rotations import crv_to_rotation


@njit
def _twin(Psi, Psi_p, Rp_a, R0p_a, out):
    """kernels.strains_B at every point into out (n, 3, 3): C^{Ba} R_a', gamma, kappa."""
    for i in range(Psi.shape[0]):
        psi = (Psi[i, 0], Psi[i, 1], Psi[i, 2])
        got = strains_B_kernel(coefficients(psi), psi, (Psi_p[i, 0], Psi_p[i, 1], Psi_p[i, 2]),
                               (Rp_a[i, 0], Rp_a[i, 1], Rp_a[i, 2]), (R0p_a[i, 0], R0p_a[i, 1], R0p_a[i, 2]))
        for m in range(3):
            for c in range(3):
                out[i, m, c] = got[m][c]


@pytest.mark.parametrize("imag", [0.0, 1e-20, 0.3])
def test_strains_twin_matches_numpy(imag):
    """Random points, |Psi| across the series switch up to pi, real and complex inputs."""
    rng = np.random.default_rng(11)
    mags = np.array([0.0, 1e-7, 0.05, 0.0999, 0.1001, 0.5, 2.0, 3.1])
    axes = rng.normal(size=(mags.size, 3))
    cplx = lambda: rng.normal(size=(mags.size, 3)) + 1j * imag * rng.normal(size=(mags.size, 3))  # noqa: E731
    Psi = axes / np.linalg.norm(axes, axis=1)[:, None] * mags[:, None] + 1j * imag * rng.normal(size=axes.shape)
    Psi_p, Rp_a, R0p_a = cplx(), cplx(), cplx()
    gamma, kappa = strains_B(Psi, Psi_p, Rp_a, R0p_a)
    out = np.zeros((mags.size, 3, 3), dtype=complex)
    _twin(Psi, Psi_p, Rp_a, R0p_a, out)
    for got, want in zip(np.moveaxis(out, 1, 0), (gamma + R0p_a, gamma, kappa)):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-14 * (1 + np.abs(want).max()))
        if imag == 1e-20:  # the complex-step derivatives agree too
            np.testing.assert_allclose(got.imag / imag, want.imag / imag, rtol=0, atol=1e-13)


def test_strains_of_rigid_rotation_stretch_and_circle():
    """Eqs. (10)-(12): a rigid rotation of a straight line has no strain; a line stretched by e
    has gamma = (e, 0, 0); a line bent into a circle of curvature k about z, its sections
    following (Psi = (0, 0, k s)), has gamma = 0 and kappa = (0, 0, k)."""
    s, k, e = np.linspace(0.0, 2.0, 7), 0.8, 0.01
    R0p_a = np.broadcast_to([1.0, 0.0, 0.0], (s.size, 3))
    Psi = np.broadcast_to([0.3, -0.5, 0.9], (s.size, 3))
    gamma, kappa = strains_B(Psi, np.zeros_like(Psi), R0p_a @ crv_to_rotation(Psi[0]).T, R0p_a)
    np.testing.assert_allclose(np.concatenate([gamma, kappa]), 0.0, atol=1e-15)
    gamma, _ = strains_B(np.zeros_like(Psi), np.zeros_like(Psi), (1 + e) * R0p_a, R0p_a)
    np.testing.assert_allclose(gamma, np.broadcast_to([e, 0.0, 0.0], gamma.shape), atol=1e-15)
    Psi = np.outer(k * s, [0.0, 0.0, 1.0])
    Rp_a = np.stack([np.cos(k * s), np.sin(k * s), 0 * s], axis=1)
    gamma, kappa = strains_B(Psi, np.broadcast_to([0.0, 0.0, k], Psi.shape), Rp_a, R0p_a)
    np.testing.assert_allclose(gamma, 0.0, atol=1e-15)
    np.testing.assert_allclose(kappa, np.broadcast_to([0.0, 0.0, k], kappa.shape), atol=1e-15)


@pytest.mark.parametrize("nn", [2, 3])
def test_kernel_internal_forces_are_gradient_of_strain_energy(make_beam, nn):
    """At rest without gravity or loads the kernel's residual (its strains, kernels.strains_B)
    is dU/dq of the strain energy of diagnostics (element.strains_B), by complex step."""
    model = make_beam(L=4.0, n_elem=3, nn=nn, EA=50.0, GA=30.0, GJ=2.0, EI_y=3.0, EI_z=5.0)
    system = BeamSystem(model)
    rng = np.random.default_rng(2)
    q = np.zeros((model.n_nodes, 6))
    q[:, :3] = model.R0_a + 0.2 * rng.normal(size=(model.n_nodes, 3))
    q[:, 3:] = 0.6 * rng.normal(size=(model.n_nodes, 3))
    zero = np.zeros_like(q)
    r = system.residual(q, zero, zero, FrameState(), BeamLoads())[:6 * model.n_nodes]

    def U(qc):
        strain = dg.element_strains(system.stiff, qc[None, model.connectivity])[0]
        return 0.5 * np.sum(system.stiff.wJ * np.einsum("egi,egij,egj->eg", strain, system.S_B, strain))

    h = 1e-30
    grad = np.array([U(q + 1j * h * np.eye(q.size)[i].reshape(q.shape)).imag / h for i in range(q.size)])
    np.testing.assert_allclose(r, grad, rtol=0, atol=1e-12 * np.abs(grad).max())
    assert U(q) == pytest.approx(dg.strain_energy(system, BeamState(q=q, qd=zero, qdd=zero)), rel=1e-15)
