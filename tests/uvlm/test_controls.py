"""Control surfaces (uvlm/lattice.py deflected_xi): all-moving surfaces and flaps with the hinge off
the base lattice, against the rigid-body equivalence, thin-aerofoil theory and the linear UVLM."""
from dataclasses import replace

import numba
import numpy as np
import pytest
from test_linear_uvlm import assert_second_order, linear_vs_nonlinear, OMEGA

from sharpfmu.common.rotations import crv_to_rotation
from sharpfmu.master.studies.aero_unsteady import first_harmonic
from sharpfmu.uvlm import UVLM, UVLMInputs, UVLMParams, rectangular_surface, span_stations
from sharpfmu.uvlm.lattice import control_rate_velocity, deflected_xi
from sharpfmu.uvlm.linear import LinearUVLM
from test_unsteady import theodorsen_CL


def plate(AR, M, N, alpha=0.0, wake_rows=40, **control):
    """Flat rectangular wing (chord 1, beam at the quarter chord) with a control surface (control_index 0)."""
    R0_a = np.zeros((N + 1, 3))
    R0_a[:, 1] = span_stations(AR, N)
    surface = rectangular_surface("wing", np.arange(N + 1), 1.0, M, elastic_axis=0.25, control_index=0, **control)
    # the semi-infinite steady wake of thin-aerofoil theory (the finite one is wake_rows / M chords)
    return UVLMParams(surfaces=(surface,), R0_a=R0_a, alpha=alpha, wake_rows=wake_rows, steady_wake="semi_infinite")


def steady(params, delta=0.0):
    inputs = UVLMInputs.at_rest(params, delta=np.array([delta]))
    return UVLM(params, inputs).solve_steady(inputs, 1.0 / (params.surfaces[0].M * params.V_inf))


@pytest.mark.parametrize("hinge", [0.0, 0.37, 1.0])
def test_all_moving_plate_equals_the_plate_at_alpha_plus_delta(hinge):
    """Rotating the whole plate by delta about any hinge line (0.37: no lattice line there) is a rigid
    motion, so it flies as the undeflected plate at alpha + delta: the same CL, CDi, CY (to round-off),
    the forces in a turned by C(delta) and the moment about the hinge turned likewise (moments about
    another point transfer by the lever arm to the hinge)."""
    alpha, delta = np.radians(2.0), np.radians(4.0)
    params = plate(4.0, 4, 4, alpha, all_moving_hinge=hinge)
    moved, plain = steady(params, delta), steady(replace(params, alpha=alpha + delta), 0.0)
    np.testing.assert_allclose([moved.CL, moved.CDi, moved.CY], [plain.CL, plain.CDi, plain.CY], rtol=1e-10,
                               atol=1e-13)
    C = crv_to_rotation(np.array([0.0, delta, 0.0]))  # nose up about y_a: trailing edge down
    H_a = np.array([hinge - 0.25, 0.0, 0.0])  # hinge line on the beam's plane of symmetry
    np.testing.assert_allclose(moved.F_total_a, C @ plain.F_total_a, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(moved.M_total_a - np.cross(H_a, moved.F_total_a),
                               C @ (plain.M_total_a - np.cross(H_a, plain.F_total_a)), rtol=1e-10, atol=1e-10)
    assert moved.CL[0] > 0.2  # the rotation lifts: alpha + delta = 6 deg


def test_flap_effectiveness_converges_to_thin_aerofoil_theory_with_the_hinge_off_the_lattice():
    """Full-span flap of 27 % chord on an AR 1000 plate: dCl/ddelta -> 2 (pi - theta_h + sin theta_h),
    cos theta_h = 1 - 2 x_h / c (thin-aerofoil theory; Abbott & von Doenhoff, Theory of Wing Sections,
    Sec. 8.4; Anderson, Fundamentals of Aerodynamics, Eq. 4.61) = 3.9614 at x_h = 0.73. A uniform
    lattice has no line at 0.73 for any M here; the hinge line is put there (lattice.hinge_stations).
    Measured (N = 4): 3.7497, 3.8494, 3.9052 at M = 8, 16, 32 (errors -5.3, -2.8, -1.4 %: first order,
    ratio 1.9-2.0, from the hinge's log singularity); Richardson from M = 16, 32: 3.9609 (-0.013 %)."""
    x_h = 0.73
    theta_h = np.arccos(1 - 2 * x_h)
    reference = 2 * (np.pi - theta_h + np.sin(theta_h))
    h = 1e-3  # CL is odd in delta for the flat plate at alpha = 0: CL(h) / h is a central difference
    slopes = np.array([steady(plate(1000.0, M, 4, flap_chord_fraction=1 - x_h), h).CL[0] / h for M in (8, 16, 32)])
    errors = slopes / reference - 1
    assert np.all(errors < 0) and np.all(1.8 < errors[:-1] / errors[1:]) and np.all(errors[:-1] / errors[1:] < 2.2)
    assert abs((2 * slopes[2] - slopes[1]) / reference - 1) < 1e-3


def harmonic_delta(eps, t):
    """delta = eps sin(omega t) with its rate (k = 0.63)."""
    return dict(delta=np.array([eps * np.sin(OMEGA * t)]), delta_dot=np.array([eps * OMEGA * np.cos(OMEGA * t)]))


@pytest.mark.parametrize("control", [dict(flap_chord_fraction=0.3), dict(all_moving_hinge=0.6)])
def test_linear_control_input_matches_the_nonlinear_uvlm(control):
    """The linear UVLM's delta and delta_dot columns (complex step through deflected_xi and
    control_rate_velocity) against the nonlinear UVLM for a harmonic deflection with its rate of a
    wing at alpha = 0 (Gamma_ref = 0: frozen geometry and dead loads exact to first order, as for pitch
    in test_linear_uvlm): the nodal-load difference is second order in the amplitude (measured: error
    ratio 4.0000 when it doubles, error 2.5e-5 (flap), 6.4e-5 (all-moving) of the response at eps = 1e-4).
    Without the rate in the linear input the difference is first order (ratio 2.000: the surface
    velocity is missing; measured 41 % (flap), 22 % (all-moving) of the response)."""
    params = plate(8.0, 4, 4, wake_rows=12, **control)
    lin = LinearUVLM(params, UVLMInputs.at_rest(params), 1.0 / (4 * params.V_inf))
    assert_second_order(linear_vs_nonlinear(lin, harmonic_delta, steps=8), 1e-4)
    (e1, r1), (e2, r2) = linear_vs_nonlinear(lin, harmonic_delta, steps=8, linear_without=("delta_dot",))
    assert e2 / e1 == pytest.approx(2.0, rel=1e-2) and e1 > 0.1 * r1


@pytest.mark.parametrize("control", [dict(flap_chord_fraction=0.27), dict(all_moving_hinge=0.37)])
def test_control_rate_velocity_is_the_rate_of_the_deflected_points(control):
    """The surface velocity of a turning control (lattice.control_rate_velocity) is d xi / d delta times
    delta_dot of the deflected points (lattice.deflected_xi, complex step), to round-off, for a flap and
    an all-moving surface with the hinge off the base lattice; the points ahead of a flap's hinge and the
    hinge line itself do not move."""
    params = plate(8.0, 8, 4, **control)
    s = params.surfaces[0]
    delta, delta_dot, h = 0.2, -1.7, 1e-30
    xi = deflected_xi(s, delta, params.R0_a)
    rate = np.imag(deflected_xi(s, delta + 1j * h, params.R0_a)) / h * delta_dot
    got = control_rate_velocity(s, xi, delta_dot, params.R0_a)
    np.testing.assert_allclose(got, rate, rtol=1e-12, atol=1e-14)
    assert np.abs(got).max() > 0.1
    if s.control_kind == "flap":
        np.testing.assert_array_equal(got[:, :s.hinge_index + 1], 0.0)


def pitching_plate_CL(k, theta0, path, periods, M):
    """CL history of an AR 1000 plate (one spanwise and M chordwise panels, chord 1, an all-moving control
    about its quarter chord, the origin of a) pitching theta0 sin(w t) at reduced frequency k from an
    impulsive start, one wake row per step
    (U dt = c / M): ``path`` "frame" (frame a turned: quat, omega_a), "control" (the control turned:
    delta, delta_dot) or "control_held" (delta alone, delta_dot = 0). Returns (t, CL, omega)."""
    params = plate(1000.0, M, 1, wake_rows=15 * M, all_moving_hinge=0.25)
    omega = k * params.V_inf / 0.5
    n_period = int(round(2 * np.pi / omega * M * params.V_inf))
    dt = 2 * np.pi / omega / n_period

    def inputs_at(t):
        theta, rate = theta0 * np.sin(omega * t), theta0 * omega * np.cos(omega * t)
        if path == "frame":  # nose up about +y_a through the origin of a
            return UVLMInputs.at_rest(params, quat=np.array([np.cos(theta / 2), 0.0, np.sin(theta / 2), 0.0]),
                                      omega_a=np.array([0.0, rate, 0.0]))
        return UVLMInputs.at_rest(params, delta=np.array([theta]),
                                  delta_dot=np.array([rate if path == "control" else 0.0]))

    model = UVLM(params, inputs_at(0.0))
    out = [model.step(n * dt, dt, inputs_at((n + 1) * dt)) for n in range(periods * n_period)]
    return dt * np.arange(1, periods * n_period + 1), np.array([o.CL[0] for o in out]), omega


@pytest.fixture
def one_thread():
    """numba kernels on one thread for the test (small lattices on busy cores: 5x faster, measured)."""
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    yield
    numba.set_num_threads(threads)


@pytest.mark.parametrize("M, periods", [(4, 2), pytest.param(8, 3, marks=pytest.mark.slow)])
def test_all_moving_plate_pitching_about_its_hinge_is_the_frame_pitch_and_theodorsen(one_thread, M, periods):
    """An all-moving plate turned about its quarter-chord hinge by delta = 1 deg sin(w t), k = 0.5, with
    its rate delta_dot (the non-penetration condition and the loads see the surface velocity omega_delta
    x (r - r_hinge)) is the same rigid motion as frame a pitching about the same axis: the same CL
    history to round-off (measured 6e-15 of its largest value), so the same Theodorsen amplitude and
    phase (NACA Report 496; first harmonic over the last period, measured +3.7 %, 2.6 deg at M = 4 after
    two periods, +1.75 %, 1.1 deg at M = 8 after three, the frame path's error, docs/uvlm.md). With the
    rate dropped (delta_dot = 0: the deflection's geometry alone) it misses Theodorsen by -13 % in
    amplitude and -21 deg in phase (measured, M = 4; -15 %, -22 deg at M = 8)."""
    k, theta0 = 0.5, np.radians(1.0)
    t, CL_frame, omega = pitching_plate_CL(k, theta0, "frame", periods, M)
    _, CL_control, _ = pitching_plate_CL(k, theta0, "control", periods, M)
    np.testing.assert_allclose(CL_control, CL_frame, rtol=0, atol=1e-12 * np.abs(CL_frame).max())
    ref = theodorsen_CL(k, theta0=theta0, a=-0.5)
    got = first_harmonic(t, CL_control, omega)
    assert abs(got) == pytest.approx(abs(ref), rel=0.05)
    assert abs(np.degrees(np.angle(got / ref))) < 5.0
    _, CL_held, _ = pitching_plate_CL(k, theta0, "control_held", periods, M)
    assert abs(first_harmonic(t, CL_held, omega) - ref) > 4 * abs(got - ref)
