"""Inertial outputs of the motion of frame a: v_G, omega_G (Eq. 29), Euler angles, flight path.

G is the inertial frame with z up (x downstream at alpha = 0, docs/uvlm.md); C^{Ga} is Eq. 29
of the scalar-first quaternion a -> G. Euler angles are the 3-2-1 (yaw psi, pitch theta,
roll phi) sequence with ``C^{Ga} = R_z(psi) R_y(theta) R_x(phi)``, returned as (phi, theta, psi);
theta > 0 rotates the nose (-x_a, the default leading edge) up. The flight-path angle is
``gamma = asin(v_G,z / |v_G|)`` (0 at rest).
"""
from dataclasses import dataclass

import numpy as np

from sharpfmu.common.rotations import quat_to_rotation, rotation_to_quat


def euler_321(C_Ga) -> np.ndarray:
    """(phi, theta, psi) [rad] of ``C^{Ga} = R_z(psi) R_y(theta) R_x(phi)``; theta in [-pi/2, pi/2]."""
    theta = -np.arcsin(np.clip(C_Ga[2, 0], -1.0, 1.0))
    return np.array([np.arctan2(C_Ga[2, 1], C_Ga[2, 2]), theta, np.arctan2(C_Ga[1, 0], C_Ga[0, 0])])


def euler_321_to_quat(euler) -> np.ndarray:
    """Scalar-first quaternion a -> G of the Euler angles (phi, theta, psi) [rad]."""
    phi, theta, psi = euler
    c, s = np.cos, np.sin
    R_x = np.array([[1, 0, 0], [0, c(phi), -s(phi)], [0, s(phi), c(phi)]])
    R_y = np.array([[c(theta), 0, s(theta)], [0, 1, 0], [-s(theta), 0, c(theta)]])
    R_z = np.array([[c(psi), -s(psi), 0], [s(psi), c(psi), 0], [0, 0, 1]])
    return rotation_to_quat(R_z @ R_y @ R_x)


def flight_path_angle(v_G) -> float:
    """gamma = asin(v_G,z / |v_G|) [rad], climbing positive; 0 when v_G = 0."""
    speed = np.linalg.norm(v_G)
    return float(np.arcsin(np.clip(v_G[2] / speed, -1.0, 1.0))) if speed > 0 else 0.0


@dataclass(frozen=True)
class Inertial:
    """v_G [m/s], omega_G [rad/s], euler (phi, theta, psi) [rad], gamma [rad]."""
    v_G: np.ndarray
    omega_G: np.ndarray
    euler: np.ndarray
    gamma: float


def inertial(v_a, omega_a, quat) -> Inertial:
    """Inertial quantities of frame a moving with v_a, omega_a (in a) at orientation quat (a -> G)."""
    norm = np.linalg.norm(quat)
    if not norm > 0:
        raise ValueError("quat is zero: not an orientation")
    C_Ga = quat_to_rotation(np.asarray(quat, dtype=float) / norm)
    v_G = C_Ga @ v_a
    return Inertial(v_G=v_G, omega_G=C_Ga @ omega_a, euler=euler_321(C_Ga), gamma=flight_path_angle(v_G))
