"""The complex-step tangent matrices (Eq. 32) are the derivatives of the residual (Eq. 31):
checked against central finite differences at a random deformed, moving, loaded state."""
import numpy as np
import pytest

from sharpfmu.beam.assembly import BeamSystem
from sharpfmu.beam.loads import BeamLoads
from sharpfmu.beam.model import BeamModel, LumpedMass, section_mass_matrix, section_stiffness_matrix, straight_beam
from sharpfmu.beam.state import FrameState


def _random_state(nn, free_flight):
    """A 3-element beam with a lumped mass at a random deformed, moving, loaded state:
    (system, q, qd, qdd, frame, loads)."""
    rng = np.random.default_rng(nn + 2 * free_flight)
    S = section_stiffness_matrix(1e3, 1e3, 1.5e3, 10, 20, 40)
    M = section_mass_matrix(0.75, [0, 0.1, 0.05], np.diag([0.1, 0.05, 0.05]))
    R0, conn, y, S_e, M_e = straight_beam([0, 0, 0], [4, 1, 0.5], 3, nn, S, M)
    model = BeamModel(R0, conn, y, S_e, M_e, clamped=(0,),
                      lumped=(LumpedMass(2, 3.0, np.array([0.1, 0.2, 0.3]), np.diag([1.0, 2.0, 3.0])),))
    system = BeamSystem(model, free_flight=free_flight)
    q = np.concatenate([R0, np.zeros_like(R0)], axis=1) + 0.1 * rng.normal(size=(model.n_nodes, 6))
    q[-1, 3:] = [2.5, 2.0, 0.0]  # |Psi| > pi at the tip: the element unwraps it
    qd, qdd = rng.normal(size=(2,) + q.shape)
    quat = np.array([0.9, 0.1, 0.3, 0.2]) / np.linalg.norm([0.9, 0.1, 0.3, 0.2])
    frame = FrameState(*rng.normal(size=(4, 3)), quat)
    F = rng.normal(size=(model.n_nodes, 6))
    loads = BeamLoads(dead_a=F, follower_B=rng.normal(size=F.shape), dead_G=F, gravity_G=np.array([0, 0, -9.8]))
    return system, q, qd, qdd, frame, loads


@pytest.mark.parametrize("nn", [2, 3])
@pytest.mark.parametrize("free_flight", [False, True])
def test_jacobians_match_finite_differences(nn, free_flight):
    system, q, qd, qdd, frame, loads = _random_state(nn, free_flight)
    for c_q, c_qd, c_qdd in [(1, 0, 0), (0, 1, 0), (0, 0, 1), (0.3, 0.5, 1)]:
        J = system.jacobian(q, qd, qdd, frame, loads, c_q, c_qd, c_qdd).toarray()

        def residual(x):
            dq, drb = system.unpack(np.zeros_like(q), x)
            f = FrameState(frame.v_a + c_qd * drb[:3], frame.omega_a + c_qd * drb[3:],
                           frame.v_a_dot + c_qdd * drb[:3], frame.omega_a_dot + c_qdd * drb[3:], frame.quat)
            return system.reduced_residual(q + c_q * dq, qd + c_qd * dq, qdd + c_qdd * dq, f, loads)

        h = 1e-6
        J_fd = np.stack([(residual(h * e) - residual(-h * e)) / (2 * h) for e in np.eye(system.n_dof)], axis=1)
        assert np.abs(J - J_fd).max() <= 1e-7 * np.abs(J_fd).max(), (c_q, c_qd, c_qdd)


@pytest.mark.parametrize("nn", [2, 3])
@pytest.mark.parametrize("free_flight", [False, True])
def test_linearise_gives_the_residual_and_solves_with_the_jacobian(nn, free_flight):
    """linearise: the residual of reduced_residual (the same kernel evaluation, bit for bit) and
    LU factors of jacobian (band + border, sharpfmu.beam.banded) that solve it to round-off."""
    system, q, qd, qdd, frame, loads = _random_state(nn, free_flight)
    args = (q, qd, qdd, frame, loads, 0.3, 0.5, 1.0)
    r, lu = system.linearise(*args)
    np.testing.assert_array_equal(r, system.reduced_residual(q, qd, qdd, frame, loads))
    J = system.jacobian(*args).toarray()
    b = np.random.default_rng(7).normal(size=system.n_dof)
    x = lu.solve(b)
    assert np.linalg.norm(J @ x - b) <= 1e-12 * np.linalg.norm(J, 1) * np.linalg.norm(x)
    assert system._band.n_border == (6 if free_flight else 0)


def test_load_residuals_are_the_residual_with_minus_without_the_loads():
    """The load part of Eq. (31) at rest (one evaluation without internal forces) is the
    difference of the residuals with and without the loads, to their round-off."""
    system, q, _, _, frame, loads = _random_state(3, True)
    zero, at_rest = np.zeros_like(q), FrameState(quat=frame.quat)
    full = system.reduced_residual(q, zero, zero, at_rest, loads)
    base = system.reduced_residual(q, zero, zero, at_rest, BeamLoads())
    dQ = system.load_residuals(q, frame.quat, [loads, loads.scaled(2.0)])
    np.testing.assert_allclose(dQ[:, 0], full - base, rtol=0, atol=1e-12 * np.abs(full).max())
    np.testing.assert_allclose(dQ[:, 1], 2 * dQ[:, 0], rtol=1e-14, atol=0)


def test_mass_matrix_symmetric_positive_definite():
    S = section_stiffness_matrix(1e3, 1e3, 1.5e3, 10, 20, 40)
    M = section_mass_matrix(0.75, [0, 0.1, 0.05], np.diag([0.1, 0.05, 0.05]))
    R0, conn, y, S_e, M_e = straight_beam([0, 0, 0], [4, 0, 0], 4, 3, S, M)
    model = BeamModel(R0, conn, y, S_e, M_e, clamped=(0,))
    system = BeamSystem(model)
    q = np.concatenate([R0, np.zeros_like(R0)], axis=1)
    Mt, _, K = system.tangent_matrices(q, 0 * q, 0 * q, FrameState(), BeamLoads())
    Mt, K = Mt.toarray(), K.toarray()
    np.testing.assert_allclose(Mt, Mt.T, atol=1e-12)
    np.testing.assert_allclose(K, K.T, atol=1e-9 * abs(K).max())
    assert np.linalg.eigvalsh(Mt).min() > 0
