"""Finite-rotation kinematics in the paper's notation (Murua et al., Sec. III.A).

Conventions
-----------
* ``Psi`` is a Cartesian rotation vector (CRV). ``crv_to_rotation(Psi)`` returns the
  matrix ``C^{aB} = exp(skew(Psi))`` whose columns are the B axes in a components; the
  paper's ``C^{Ba}`` is its transpose.
* ``T(Psi)`` is the tangent operator of Eq. (13): the angular velocity of B relative to a,
  in B components, is ``T(Psi) @ Psi_dot`` (Eq. 14, ``section_velocities``) and the
  curvature is ``T(Psi) @ Psi'`` (Eq. 12).
* Quaternions are scalar-first, ``quat = (zeta_0, zeta_v)``, and ``quat_to_rotation``
  is ``C^{Ga}`` of Eq. (29).

Every function accepts stacked inputs of shape ``(..., 3)`` (or ``(..., 4)``) and real
or complex dtype, so that the beam's tangent matrices can be taken by complex-step
differentiation. Trigonometric coefficients are evaluated as even functions of
``phi^2`` with Taylor series below ``phi = 0.1``, so all functions are smooth and exact
to round-off near ``Psi = 0``.
"""
import math

import numpy as np

_SMALL_PHI2 = 1e-2  # below this phi^2 the Taylor series are exact to ~1e-16


def skew(v):
    """Cross-product matrix ``v~`` with ``skew(v) @ w == cross(v, w)``; shape (..., 3, 3)."""
    v = np.asarray(v)
    out = np.zeros(v.shape + (3,), dtype=v.dtype)
    out[..., 0, 1] = -v[..., 2]
    out[..., 0, 2] = v[..., 1]
    out[..., 1, 0] = v[..., 2]
    out[..., 1, 2] = -v[..., 0]
    out[..., 2, 0] = -v[..., 1]
    out[..., 2, 1] = v[..., 0]
    return out


def _series_or_exact(phi2, exact, coeffs):
    """Evaluate ``exact(phi)`` or its even Taylor series ``sum c_k phi^(2k)`` for small phi."""
    small = np.real(phi2) < _SMALL_PHI2
    safe_phi2 = np.where(small, 1.0, phi2)
    series = np.zeros_like(phi2) + coeffs[-1]
    for c in coeffs[-2::-1]:
        series = series * phi2 + c
    return np.where(small, series, exact(np.sqrt(safe_phi2), safe_phi2))


def _coefficients(Psi):
    """phi^2 and the CRV coefficient functions used by C, T and dT."""
    phi2 = np.sum(Psi * Psi, axis=-1)
    # sin(phi)/phi
    s1 = _series_or_exact(phi2, lambda p, p2: np.sin(p) / p,
                          [1.0, -1 / 6, 1 / 120, -1 / 5040, 1 / 362880])
    # (1 - cos(phi))/phi^2
    c2 = _series_or_exact(phi2, lambda p, p2: (1 - np.cos(p)) / p2,
                          [1 / 2, -1 / 24, 1 / 720, -1 / 40320, 1 / 3628800])
    # (phi - sin(phi))/phi^3
    s3 = _series_or_exact(phi2, lambda p, p2: (p - np.sin(p)) / (p2 * p),
                          [1 / 6, -1 / 120, 1 / 5040, -1 / 362880, 1 / 39916800])
    return phi2, s1, c2, s3


def crv_to_rotation(Psi):
    """Rotation matrix ``C^{aB}(Psi) = I + sin(phi)/phi Psi~ + (1-cos(phi))/phi^2 Psi~Psi~``."""
    Psi = np.asarray(Psi)
    _, s1, c2, _ = _coefficients(Psi)
    P = skew(Psi)
    PP = P @ P
    eye = np.broadcast_to(np.eye(3), P.shape)
    return eye + s1[..., None, None] * P + c2[..., None, None] * PP


def crv_tangent(Psi):
    """Tangent operator ``T(Psi)`` of Eq. (13): ``I - (1-cos)/phi^2 Psi~ + (1-sin/phi)/phi^2 Psi~Psi~``."""
    Psi = np.asarray(Psi)
    _, _, c2, s3 = _coefficients(Psi)
    P = skew(Psi)
    eye = np.broadcast_to(np.eye(3), P.shape)
    return eye - c2[..., None, None] * P + s3[..., None, None] * (P @ P)


def crv_tangent_derivative(Psi, v):
    """Jacobian ``A = d(T(Psi) v)/dPsi`` (3x3) for a fixed vector v.

    With ``T v = v + a Psi~ v + b (Psi Psi^T - phi^2 I) v`` (a = -(1-cos)/phi^2,
    b = (phi - sin)/phi^3), ``A = -a v~ + (Psi~ v)(a'/phi) Psi^T
    + b((Psi.v) I + Psi v^T - 2 v Psi^T) + (Psi~Psi~ v)(b'/phi) Psi^T``.
    Used for dK_B/dPsi (Eq. 12) and for dT/dt in the inertial velocities (Eq. 14).
    """
    Psi, v = np.broadcast_arrays(np.asarray(Psi), np.asarray(v))
    phi2, _, c2, s3 = _coefficients(Psi)
    a = -c2
    b = s3
    # a'(phi)/phi = (2 - 2cos - phi sin)/phi^4
    da = _series_or_exact(phi2, lambda p, p2: (2 - 2 * np.cos(p) - p * np.sin(p)) / (p2 * p2),
                           [1 / 12, -1 / 180, 1 / 6720, -1 / 453600])
    # b'(phi)/phi = (3 sin - 2 phi - phi cos)/phi^5
    db = _series_or_exact(phi2, lambda p, p2: (3 * np.sin(p) - 2 * p - p * np.cos(p)) / (p2 * p2 * p),
                          [-1 / 60, 1 / 1260, -1 / 60480, 1 / 4989600])
    P = skew(Psi)
    Pv = np.einsum("...ij,...j->...i", P, v)
    PPv = np.einsum("...ij,...j->...i", P, Pv)
    psi_dot_v = np.sum(Psi * v, axis=-1)
    eye = np.broadcast_to(np.eye(3), P.shape)
    outer = lambda x, y: x[..., :, None] * y[..., None, :]  # noqa: E731
    return (-a[..., None, None] * skew(v)
            + da[..., None, None] * outer(Pv, Psi)
            + b[..., None, None] * (psi_dot_v[..., None, None] * eye + outer(Psi, v) - 2 * outer(v, Psi))
            + db[..., None, None] * outer(PPv, Psi))


def section_velocities(Psi, R_a, R_a_dot, Psi_dot, v_a, omega_a):
    """Inertial velocities of the reference line, Eq. (14): ``(C_aB, V_a, V_B, Omega_B)``.

    ``V_a = R_a_dot + omega_a~ R_a + v_a`` (the velocity in a, also the first terms of
    Eq. 34), ``V_B = C^{Ba} V_a``, ``Omega_B = T(Psi) Psi_dot + C^{Ba} omega_a``; inputs
    (..., 3) broadcasting (v_a, omega_a e.g. (3,) against nodal (n, 3)), real or complex.
    ``crv_kernels.section_velocities`` is the numba twin.
    """
    C_aB = crv_to_rotation(Psi)
    V_a = R_a_dot + np.cross(omega_a, R_a) + v_a
    V_B = np.einsum("...ji,...j->...i", C_aB, V_a)
    Omega_B = np.einsum("...ij,...j->...i", crv_tangent(Psi), Psi_dot) + np.einsum("...ji,...j->...i", C_aB, omega_a)
    return C_aB, V_a, V_B, Omega_B


def rotation_to_crv(C):
    """CRV of a rotation matrix ``C^{aB}`` with ``|Psi| <= pi`` (robust at 0 and pi); real input."""
    from scipy.spatial.transform import Rotation
    return Rotation.from_matrix(np.asarray(C, dtype=float)).as_rotvec()


def crv_equivalent_near(Psi, Psi_ref):
    """The CRV describing the same rotation as ``Psi`` that lies closest to ``Psi_ref``.

    Equivalent CRVs are ``Psi (1 + 2 pi k/|Psi|)``, k integer. Used to keep the CRV
    continuous within an element when nodal rotations pass through |Psi| = pi.
    """
    Psi = np.asarray(Psi)
    phi = np.sqrt(np.sum(np.real(Psi) ** 2, axis=-1))
    safe = np.where(phi > 1e-12, phi, 1.0)
    axis = np.real(Psi) / safe[..., None]
    # projection of the reference on the axis picks the branch
    proj = np.sum(np.real(Psi_ref) * axis, axis=-1)
    k = np.round((proj - phi) / (2 * np.pi))
    k = np.where(phi > 1e-12, k, 0.0)
    phi_c = np.sqrt(np.where(phi > 1e-12, np.sum(Psi * Psi, axis=-1), 1.0))
    scale = np.where(phi > 1e-12, 1 + 2 * np.pi * k / phi_c, 1.0)
    return Psi * scale[..., None]


def crv_rescale(Psi):
    """Equivalent CRV with ``|Psi| <= pi`` (the principal one)."""
    return crv_equivalent_near(Psi, np.zeros_like(np.real(Psi)))


def quat_to_rotation(quat):
    """``C^{Ga}`` of Eq. (29) from a scalar-first unit quaternion; shape (..., 3, 3)."""
    quat = np.asarray(quat)
    if quat.shape == (4,) and quat.dtype == np.float64:  # one real quaternion: the same sums in floats
        z0, z1, z2, z3 = quat.tolist()
        a = 2 * (z0 * z0) - 1
        return np.array([[a + 2 * (z1 * z1), 2 * (z1 * z2 - z0 * z3), 2 * (z1 * z3 + z0 * z2)],
                         [2 * (z2 * z1 + z0 * z3), a + 2 * (z2 * z2), 2 * (z2 * z3 - z0 * z1)],
                         [2 * (z3 * z1 - z0 * z2), 2 * (z3 * z2 + z0 * z1), a + 2 * (z3 * z3)]])
    z0 = quat[..., 0]
    zv = quat[..., 1:]
    eye = np.broadcast_to(np.eye(3), zv.shape + (3,))
    return ((2 * z0 ** 2 - 1)[..., None, None] * eye
            + 2 * (zv[..., :, None] * zv[..., None, :] + z0[..., None, None] * skew(zv)))


def rotation_to_quat(C):
    """Scalar-first unit quaternion with non-negative scalar part for a rotation matrix."""
    from scipy.spatial.transform import Rotation
    xyzw = Rotation.from_matrix(np.asarray(C, dtype=float)).as_quat()
    quat = np.concatenate([xyzw[..., 3:], xyzw[..., :3]], axis=-1)
    return np.where(quat[..., :1] < 0, -quat, quat)


def quat_multiply(p, q):
    """Hamilton product ``p * q`` (scalar-first): rotation q followed by p in the fixed frame;
    of two lists of 4 floats, a list."""
    if isinstance(p, list):
        return list(_hamilton(p, q))
    return np.stack(_hamilton([p[..., k] for k in range(4)], [q[..., k] for k in range(4)]), axis=-1)


def _hamilton(p, q):
    """The four components of ``p * q`` from the components (p0, .., p3), (q0, .., q3)."""
    (p0, p1, p2, p3), (q0, q1, q2, q3) = p, q
    return (p0 * q0 - p1 * q1 - p2 * q2 - p3 * q3, p0 * q1 + p1 * q0 + p2 * q3 - p3 * q2,
            p0 * q2 - p1 * q3 + p2 * q0 + p3 * q1, p0 * q3 + p1 * q2 - p2 * q1 + p3 * q0)


def quat_rate(quat, omega_a):
    """Quaternion propagation of Eq. (28): ``d(zeta)/dt`` for body rate ``omega_a``."""
    z0, zv = quat[..., 0], quat[..., 1:]
    dz0 = -0.5 * np.sum(omega_a * zv, axis=-1)
    dzv = 0.5 * (z0[..., None] * omega_a - np.cross(omega_a, zv))
    return np.concatenate([dz0[..., None], dzv], axis=-1)


def quat_step(quat, omega_a, dt):
    """Exact solution of Eq. (28) over dt for a constant body rate ``omega_a``.

    Eq. (28) is ``zeta_dot = 1/2 zeta * (0, omega)``; for constant omega its solution is
    ``zeta(t+dt) = zeta(t) * (cos(|w| dt/2), sin(|w| dt/2) w/|w|)`` in the product
    convention of Eq. (29) (body-frame increment on the right). Renormalised.
    """
    quat, omega_a = np.asarray(quat, dtype=float), np.asarray(omega_a, dtype=float)
    if quat.shape == (4,) and omega_a.shape == (3,):  # one rotation: the same operations in floats
        h = (0.5 * omega_a * dt).tolist()
        theta = math.sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2])
        s = np.sinc(theta / np.pi)
        out = quat_multiply(quat.tolist(), [np.cos(theta), s * h[0], s * h[1], s * h[2]])
        return np.array(out) / math.sqrt(out[0] * out[0] + out[1] * out[1] + out[2] * out[2] + out[3] * out[3])
    half = 0.5 * omega_a * dt
    theta = np.sqrt(np.sum(half * half, axis=-1))
    inc = np.concatenate([np.cos(theta)[..., None], np.sinc(theta / np.pi)[..., None] * half], axis=-1)
    out = quat_multiply(quat, inc)
    return out / np.sqrt(np.sum(out * out, axis=-1))[..., None]
