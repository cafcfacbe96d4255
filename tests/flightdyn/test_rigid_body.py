"""Rigid 6-DOF: torque-free precession vs closed form, conserved energy and momenta, the
intermediate-axis instability, uniform acceleration, free fall, second order in dt."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from sharpfmu.common.rotations import quat_rate, quat_to_rotation
from sharpfmu.flightdyn import RigidBody, RigidBodyParams, RigidState

G_G = np.array([0.0, 0.0, -9.80665])
BODY = RigidBodyParams(mass=30.0, cg_a=np.array([0.3, -0.1, 0.05]),
                       J_cg_a=np.array([[12.0, 0.0, -1.0], [0.0, 4.0, 0.2], [-1.0, 0.2, 15.0]]))


def run(params, state, dt, n, F_a=np.zeros(3), M_a=np.zeros(3), g_G=np.zeros(3)):
    body = RigidBody(params, state, g_G)
    states = [body.state]
    for _ in range(n):
        states.append(body.step(dt, F_a, M_a))
    return body, states


def inertial_momenta(body, s):
    """Linear momentum and angular momentum about the origin of G, in G."""
    PH = body.momenta(s.v_a, s.omega_a)
    C = quat_to_rotation(s.quat)
    return C @ PH[:3], C @ PH[3:] + np.cross(s.p_G, C @ PH[:3])


def test_torque_free_axisymmetric_precession_matches_closed_form():
    """J = diag(J1, J1, J3): omega_3 constant, (omega_1, omega_2) turn at lambda = (J3 - J1)/J1 omega_3."""
    J1, J3, w3, wp = 2.0, 5.0, 3.0, 0.4
    params = RigidBodyParams(1.0, np.zeros(3), np.diag([J1, J1, J3]))
    dt, n = 1e-3, 3000
    _, states = run(params, RigidState(omega_a=np.array([wp, 0.0, w3])), dt, n)
    lam = (J3 - J1) / J1 * w3
    t = dt * np.arange(n + 1)
    got = np.array([s.omega_a for s in states])
    np.testing.assert_allclose(got, np.c_[wp * np.cos(lam * t), wp * np.sin(lam * t), np.full_like(t, w3)],
                               atol=3e-5)  # midpoint phase error ~ lambda^3 dt^2 t / 12 * wp = 1e-5


def test_energy_and_body_momentum_magnitude_are_conserved_and_inertial_momenta_to_second_order():
    state = RigidState(v_a=np.array([1.0, 0.0, 0.5]), omega_a=np.array([0.3, 2.0, 0.05]))
    drift = []
    for dt in (0.02, 0.01):
        body, states = run(BODY, state, dt, int(round(5.0 / dt)))
        E = [body.kinetic_energy(s) for s in states]
        assert np.max(np.abs(np.array(E) / E[0] - 1)) < 1e-12
        P0, L0 = inertial_momenta(body, states[0])
        P1, L1 = inertial_momenta(body, states[-1])
        drift.append(max(np.linalg.norm(P1 - P0) / np.linalg.norm(P0), np.linalg.norm(L1 - L0) / np.linalg.norm(L0)))
    assert drift[0] < 2e-2 and 3.5 < drift[0] / drift[1] < 4.5  # second order


def test_spin_about_the_intermediate_axis_is_unstable():
    params = RigidBodyParams(1.0, np.zeros(3), np.diag([1.0, 2.0, 3.0]))
    growth = []
    for axis in range(3):
        w = np.full(3, 1e-4)
        w[axis] = 2.0
        _, states = run(params, RigidState(omega_a=w), 0.01, 1000)
        growth.append(max(np.linalg.norm(np.delete(s.omega_a, axis)) for s in states) / np.linalg.norm(np.delete(w, axis)))
    assert growth[0] < 3 and growth[2] < 3 and growth[1] > 1e3


def test_constant_force_gives_uniform_acceleration_in_G():
    quat = np.array([np.cos(0.3), 0.0, np.sin(0.3), 0.0])  # pitched, not rotating
    params = RigidBodyParams(2.0, np.zeros(3), np.diag([1.0, 2.0, 3.0]))
    F_a, v0, dt, n = np.array([4.0, -2.0, 1.0]), np.array([1.0, 0.5, 0.0]), 0.05, 40
    body, states = run(params, RigidState(v_a=v0, quat=quat), dt, n, F_a=F_a)
    C, t = quat_to_rotation(quat), n * dt
    np.testing.assert_allclose(states[-1].p_G, C @ v0 * t + 0.5 * C @ F_a / 2.0 * t ** 2, rtol=0, atol=1e-12)
    np.testing.assert_allclose(states[-1].quat, quat, atol=1e-15)


def test_free_fall_with_the_cg_off_the_origin_does_not_rotate():
    dt, n = 0.01, 100
    _, states = run(BODY, RigidState(), dt, n, g_G=G_G)
    t = n * dt
    np.testing.assert_allclose(states[-1].p_G, 0.5 * G_G * t ** 2, rtol=0, atol=1e-12)
    np.testing.assert_allclose(states[-1].omega_a, 0.0, atol=1e-13)


def reference(state, t_end, F_a, M_a, g_G):
    """The same ODE (Newton-Euler, Eq. 28 by quat_rate, Eq. 29) by scipy's DOP853 at rtol 1e-12."""
    body = RigidBody(BODY, g_G=g_G)

    def rhs(_t, y):
        v, w, q = y[:3], y[3:6], y[6:10] / np.linalg.norm(y[6:10])
        return np.concatenate([body.accelerations(v, w, q, F_a, M_a), quat_rate(q, w), quat_to_rotation(q) @ v])

    y0 = np.concatenate([state.v_a, state.omega_a, state.quat, state.p_G])
    return solve_ivp(rhs, (0, t_end), y0, method="DOP853", rtol=1e-12, atol=1e-12).y[:, -1]


def test_second_order_in_dt_against_a_tight_reference():
    state = RigidState(v_a=np.array([-20.0, 0.5, 1.0]), omega_a=np.array([0.2, -0.4, 0.3]),
                       quat=np.array([0.99, 0.05, 0.1, -0.05]) / np.linalg.norm([0.99, 0.05, 0.1, -0.05]))
    F_a, t_end = np.array([5.0, 2.0, 290.0]), 2.0  # about the weight, through the cg, plus a moment
    M_a = np.cross(BODY.cg_a, F_a) + np.array([1.0, -3.0, 0.5])
    ref = reference(state, t_end, F_a, M_a, G_G)
    errors = []
    for dt in (0.04, 0.02, 0.01):
        _, states = run(BODY, state, dt, int(round(t_end / dt)), F_a, M_a, G_G)
        s = states[-1]
        errors.append(np.max(np.abs(np.concatenate([s.v_a, s.omega_a, s.quat, s.p_G]) - ref)))
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all((ratios > 3.7) & (ratios < 4.3)), (errors, ratios)


@pytest.mark.parametrize("kwargs, match", [
    (dict(mass=0.0), "mass must be > 0"),
    (dict(J_cg_a=np.diag([1.0, -1.0, 1.0])), "positive definite"),
    (dict(J_cg_a=np.array([[1.0, 0.1, 0], [0, 1.0, 0], [0, 0, 1.0]])), "symmetric"),
    (dict(cg_a=[0.0, np.nan, 0.0]), "cg_a"),
])
def test_bad_parameters_are_named(kwargs, match):
    args = dict(mass=1.0, cg_a=np.zeros(3), J_cg_a=np.eye(3)) | kwargs
    with pytest.raises(ValueError, match=match):
        RigidBodyParams(**args)
