"""CRV and quaternion kinematics vs scipy.spatial.transform and finite differences."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from sharpfmu.common import rotations as rot

RNG = np.random.default_rng(0)
# random directions at magnitudes spanning 0, tiny, the series switch, moderate and near pi
MAGNITUDES = [0.0, 1e-9, 1e-4, 0.0999, 0.1001, 0.7, 2.0, np.pi - 1e-6, np.pi]


def _vectors():
    axes = RNG.normal(size=(len(MAGNITUDES), 3))
    axes /= np.linalg.norm(axes, axis=1)[:, None]
    return axes * np.array(MAGNITUDES)[:, None]


def test_skew_is_cross_product():
    a, b = RNG.normal(size=(2, 5, 3))
    np.testing.assert_allclose(np.einsum("nij,nj->ni", rot.skew(a), b), np.cross(a, b), atol=1e-15)


def test_rotation_matches_scipy_rotvec():
    Psi = _vectors()
    np.testing.assert_allclose(rot.crv_to_rotation(Psi), Rotation.from_rotvec(Psi).as_matrix(), atol=1e-14)


def test_tangent_gives_body_angular_velocity():
    """omega_B = skew^-1(C^T dC/dt) equals T(Psi) Psi_dot (Eq. 14), checked by central differences."""
    h = 1e-6
    for Psi in _vectors():
        Psi_dot = RNG.normal(size=3)
        dC = (rot.crv_to_rotation(Psi + h * Psi_dot) - rot.crv_to_rotation(Psi - h * Psi_dot)) / (2 * h)
        W = rot.crv_to_rotation(Psi).T @ dC
        omega_B = np.array([W[2, 1], W[0, 2], W[1, 0]])
        np.testing.assert_allclose(rot.crv_tangent(Psi) @ Psi_dot, omega_B, atol=2e-9)


def test_tangent_derivative_by_complex_step_and_fd():
    for Psi in _vectors():
        v = RNG.normal(size=3)
        A = rot.crv_tangent_derivative(Psi, v)
        h = 1e-30
        A_cs = np.stack([np.imag(rot.crv_tangent(Psi + 1j * h * e) @ v) / h for e in np.eye(3)], axis=1)
        np.testing.assert_allclose(A, A_cs, atol=1e-13)
        hf = 1e-6
        A_fd = np.stack([(rot.crv_tangent(Psi + hf * e) - rot.crv_tangent(Psi - hf * e)) @ v / (2 * hf)
                         for e in np.eye(3)], axis=1)
        np.testing.assert_allclose(A, A_fd, atol=1e-8)


def test_series_branch_is_continuous():
    axis = np.array([0.3, -0.5, 0.81])
    axis /= np.linalg.norm(axis)
    lo, hi = axis * np.sqrt(rot._SMALL_PHI2) * (1 - 1e-12), axis * np.sqrt(rot._SMALL_PHI2) * (1 + 1e-12)
    for f in (rot.crv_to_rotation, rot.crv_tangent):
        np.testing.assert_allclose(f(lo), f(hi), atol=1e-13)
    np.testing.assert_allclose(rot.crv_tangent_derivative(lo, axis), rot.crv_tangent_derivative(hi, axis), atol=1e-13)


def test_rotation_to_crv_roundtrip_near_pi():
    Psi = _vectors()
    back = rot.rotation_to_crv(rot.crv_to_rotation(Psi))
    np.testing.assert_allclose(rot.crv_to_rotation(back), rot.crv_to_rotation(Psi), atol=1e-12)
    assert np.all(np.linalg.norm(back, axis=1) <= np.pi + 1e-12)


def test_equivalent_crv_same_rotation_and_continuous_across_pi():
    axis = np.array([0.0, 1.0, 0.0])
    a, b = axis * (np.pi - 0.1), -axis * (np.pi - 0.1)  # b is the rotation by pi + 0.1
    b_near = rot.crv_equivalent_near(b, a)
    np.testing.assert_allclose(b_near, axis * (np.pi + 0.1), atol=1e-14)
    np.testing.assert_allclose(rot.crv_to_rotation(b_near), rot.crv_to_rotation(b), atol=1e-13)
    np.testing.assert_allclose(rot.crv_rescale(axis * (2 * np.pi - 0.2)), -axis * 0.2, atol=1e-13)


def test_quaternion_matches_scipy():
    R = Rotation.random(20, random_state=1)
    quat = rot.rotation_to_quat(R.as_matrix())
    np.testing.assert_allclose(rot.quat_to_rotation(quat), R.as_matrix(), atol=1e-14)
    assert np.all(quat[:, 0] >= 0)


def test_quat_step_integrates_eq28():
    """Exact step vs RK4 integration of Eq. (28); the result is C^{Ga} C(omega dt)."""
    quat = rot.rotation_to_quat(Rotation.random(random_state=2).as_matrix())
    omega = np.array([0.3, -1.2, 0.7])
    dt = 0.5
    q = quat.copy()
    n = 2000
    h = dt / n
    for _ in range(n):
        k1 = rot.quat_rate(q, omega)
        k2 = rot.quat_rate(q + h / 2 * k1, omega)
        k3 = rot.quat_rate(q + h / 2 * k2, omega)
        k4 = rot.quat_rate(q + h * k3, omega)
        q = q + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    np.testing.assert_allclose(rot.quat_step(quat, omega, dt), q, atol=1e-12)
    np.testing.assert_allclose(rot.quat_to_rotation(rot.quat_step(quat, omega, dt)),
                               rot.quat_to_rotation(quat) @ rot.crv_to_rotation(omega * dt), atol=1e-13)


@pytest.mark.parametrize("Psi", [np.zeros(3), np.array([1e-8, 0, 0])])
def test_complex_step_through_zero(Psi):
    """Complex-step derivative of C(Psi) v at Psi = 0 equals -v~ (dC v = dPsi x v)."""
    v = np.array([0.2, 0.5, -1.0])
    J = np.stack([np.imag(rot.crv_to_rotation(Psi + 1e-30j * e) @ v) / 1e-30 for e in np.eye(3)], axis=1)
    np.testing.assert_allclose(J, -rot.skew(v), atol=1e-7)


def test_section_velocities_are_inertial_velocities():
    """Eq. (14) by central differences of the inertial motion: with C^{Ga}(t) = C(t omega_a)
    (body rate omega_a at t = 0), p_G = t v_a, R_a + t R_a_dot and Psi + t Psi_dot, the point
    X_G = p_G + C^{Ga} R_a moves at C^{Ga} V_a = C^{Ga} C^{aB} V_B, and
    Omega_B~ = C^{BG} dC^{GB}/dt with C^{GB} = C^{Ga} C^{aB}; several nodes, broadcast frame rates."""
    h = 1e-6
    Psi = _vectors()
    R_a, R_a_dot, Psi_dot = RNG.normal(size=(3,) + Psi.shape)
    v_a, omega_a = RNG.normal(size=(2, 3))
    C_aB, V_a, V_B, Omega_B = rot.section_velocities(Psi, R_a, R_a_dot, Psi_dot, v_a, omega_a)

    def motion(t):
        C_Ga = rot.crv_to_rotation(t * omega_a)
        return t * v_a + (R_a + t * R_a_dot) @ C_Ga.T, C_Ga @ rot.crv_to_rotation(Psi + t * Psi_dot)

    (X1, C1), (X0, C0) = motion(h), motion(-h)
    np.testing.assert_allclose(V_a, (X1 - X0) / (2 * h), atol=1e-8)
    np.testing.assert_allclose(V_B, np.einsum("nji,nj->ni", C_aB, V_a), atol=1e-14)
    W = np.einsum("nji,njk->nik", rot.crv_to_rotation(Psi), (C1 - C0) / (2 * h))
    np.testing.assert_allclose(Omega_B, np.stack([W[:, 2, 1], W[:, 0, 2], W[:, 1, 0]], axis=1), atol=1e-8)


def test_single_quaternion_paths_match_the_stacked_ones():
    """quat_to_rotation and quat_step of one real quaternion (scalar arithmetic) give the values
    of the stacked (vectorised) evaluation bit for bit (the flight dynamics' bit-exact tests
    rest on them)."""
    quat = rot.rotation_to_quat(Rotation.random(4, random_state=5).as_matrix())
    omega = np.array([[0.3, -1.2, 0.7], [0.0, 0.0, 0.0], [1e-9, 0.0, 2e-9], [5.0, 4.0, -3.0]])
    omega = np.vstack([omega, np.random.default_rng(6).normal(size=(200, 3))])
    quat = np.vstack([quat, rot.rotation_to_quat(Rotation.random(200, random_state=7).as_matrix())])
    for q, w in zip(quat, omega):
        np.testing.assert_array_equal(rot.quat_to_rotation(q), rot.quat_to_rotation(q[None])[0])
        np.testing.assert_array_equal(rot.quat_step(q, w, 0.02), rot.quat_step(q[None], w[None], 0.02)[0])
