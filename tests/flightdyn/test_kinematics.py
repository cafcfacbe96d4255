"""Inertial outputs vs scipy.spatial.transform: v_G, omega_G, 3-2-1 Euler angles, flight path."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from sharpfmu.flightdyn import euler_321, euler_321_to_quat, inertial


def scalar_first(r):
    xyzw = r.as_quat()
    return np.r_[xyzw[3], xyzw[:3]]


def test_euler_angles_and_inertial_vectors_match_scipy():
    rng = np.random.default_rng(4)
    for r in Rotation.random(50, random_state=5):
        v_a, omega_a = rng.normal(size=3), rng.normal(size=3)
        out = inertial(v_a, omega_a, scalar_first(r))
        np.testing.assert_allclose(out.euler, r.as_euler("ZYX")[::-1], atol=1e-12)
        np.testing.assert_allclose(out.v_G, r.apply(v_a), atol=1e-12)
        np.testing.assert_allclose(out.omega_G, r.apply(omega_a), atol=1e-12)
        np.testing.assert_allclose(out.gamma, np.arcsin(r.apply(v_a)[2] / np.linalg.norm(v_a)), atol=1e-12)


def test_euler_round_trip_and_nose_up_pitch():
    euler = np.array([0.3, -0.7, 2.0])
    quat = euler_321_to_quat(euler)
    np.testing.assert_allclose(euler_321(Rotation.from_quat(np.r_[quat[1:], quat[0]]).as_matrix()), euler,
                               atol=1e-12)
    pitched = inertial(np.array([-25.0, 0.0, 0.0]), np.zeros(3), euler_321_to_quat([0.0, 0.1, 0.0]))
    assert pitched.gamma == pytest.approx(0.1, abs=1e-14) and pitched.v_G[2] > 0  # flying along -x_a climbs
    assert inertial(np.zeros(3), np.zeros(3), [1.0, 0, 0, 0]).gamma == 0.0
    with pytest.raises(ValueError, match="quat is zero"):
        inertial(np.zeros(3), np.zeros(3), np.zeros(4))
