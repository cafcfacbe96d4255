"""Linearised discrete-time UVLM (src/sharpfmu/uvlm/linear.py) against the nonlinear UVLM and theory.

Murua, Hesse, Palacios & Graham (SHARP), Sec. IV.C: linearisation about a steady reference
with the boundary condition on the frozen reference lattice, a prescribed wake and dead
aerodynamic loads; states Gamma_b, Gamma_w, Gamma_b_dot (Eq. 41). The nonlinear UVLM
(src/sharpfmu/uvlm/solver.py) is the reference: where the assumptions are exact (a reference without
lift, or inputs that move no lattice point) the two must agree to second order in the
perturbation.
"""
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse.linalg
from test_unsteady import harmonic_response, theodorsen_CL
from wings import quasi_2d, rectangular_wing

from sharpfmu.uvlm import UVLM, Gust, UVLMInputs
from sharpfmu.uvlm.linear import LinearUVLM

EPS = (1e-4, 2e-4)
OMEGA = 2 * np.pi * 2.0  # rad/s, k = omega c / (2 U) = 0.63 at U = 10 m/s


def small_wing(alpha_deg, M=4, N=8, **settings):
    """AR 8 flat wing, beam at the quarter chord, 40 wake rows, U dt = one chordwise panel."""
    settings.setdefault("wake_rows", 40)
    params = rectangular_wing(8.0, M, N, alpha=np.radians(alpha_deg), elastic_axis=0.25, **settings)
    return LinearUVLM(params, UVLMInputs.at_rest(params), 1.0 / (M * params.V_inf))


@pytest.fixture(scope="module")
def flat():
    return small_wing(0.0)


@pytest.fixture(scope="module")
def lifting():
    return small_wing(5.0)


def nodal_loads(out):
    return np.concatenate([out.F_a.ravel(), out.M_a.ravel()])


def linear_vs_nonlinear(lin, motion, nl_params=None, steps=40, linear_without=()):
    """Max |y_nonlinear - y_ref - y_linear| and max |y_nonlinear - y_ref| over ``steps`` steps from
    the reference, for each eps in EPS. motion(eps, t) -> beam perturbations (input_from_beam
    keywords, delta and delta_dot among them); nl_params(eps) -> params of the nonlinear model (default: the linear
    model's); linear_without: keys of the motion left out of the linear model's input."""
    p = lin.params
    y_ref = nodal_loads(lin.reference)
    result = []
    for eps in EPS:
        nl = lin.reference_model()
        if nl_params is not None:
            nl.params = nl_params(eps)
        x = np.zeros(lin.n_x)
        err = resp = 0.0
        for k in range(steps):
            d = motion(eps, (k + 1) * lin.dt)
            beam = {key: d[key] for key in ("R_a_dot", "Psi", "Psi_dot", "v_a", "omega_a", "delta", "delta_dot")
                    if key in d}
            inputs = UVLMInputs.at_rest(p, R_a=p.R0_a + d.get("R_a", 0.0), **beam)
            dy = nodal_loads(nl.step(k * lin.dt, lin.dt, inputs)) - y_ref
            x, y = lin.step(x, lin.input_from_beam(**{key: v for key, v in d.items() if key not in linear_without}))
            err, resp = max(err, np.abs(dy - y).max()), max(resp, np.abs(dy).max())
        result.append((err, resp))
    return result


def plunge(eps, t, n_nodes=9):
    """Heave h = eps sin(omega t) [m] of all beam nodes (position and velocity)."""
    R, R_dot = np.zeros((n_nodes, 3)), np.zeros((n_nodes, 3))
    R[:, 2], R_dot[:, 2] = eps * np.sin(OMEGA * t), eps * OMEGA * np.cos(OMEGA * t)
    return dict(R_a=R, R_a_dot=R_dot)


def pitch(eps, t, n_nodes=9):
    """Nose-up pitch theta = eps sin(omega t) [rad] of all beam nodes about y_a."""
    Psi, Psi_dot = np.zeros((n_nodes, 3)), np.zeros((n_nodes, 3))
    Psi[:, 1], Psi_dot[:, 1] = eps * np.sin(OMEGA * t), eps * OMEGA * np.cos(OMEGA * t)
    return dict(Psi=Psi, Psi_dot=Psi_dot)


def assert_second_order(result, max_relative):
    """Error ratio ~4 when eps doubles (second order) while the response doubles."""
    (e1, r1), (e2, r2) = result
    assert r2 / r1 == pytest.approx(2.0, rel=1e-3)
    assert 3.8 < e2 / e1 < 4.2, (e1, e2)
    assert e1 < max_relative * r1, (e1, r1)


@pytest.mark.parametrize("motion", [plunge, pitch])
def test_matches_nonlinear_to_second_order_without_lift(flat, motion):
    """Plunge and pitch (positions and rates of the beam nodes, through the beam -> lattice
    Jacobians of Eqs. 33-34) of a wing at alpha = 0: Gamma_ref = 0, so frozen geometry, the
    prescribed flat wake and dead loads are exact to first order (their errors multiply
    Gamma_ref); pitch lifts only through the W_b rotation term delta(n) . V (Sec. IV.C). The
    linear-vs-nonlinear nodal load error scales with eps^2 (measured ratio 4.0000, error
    2e-5 (plunge), 3e-5 (pitch) of the response at eps = 1e-4)."""
    assert_second_order(linear_vs_nonlinear(flat, motion), 1e-4)


def test_nonlinear_reference_is_the_fixed_point(lifting):
    """The reference (UVLM.solve_steady with the wake truncated as in UVLM.step) is a fixed
    point of the nonlinear step, and the linear model's A_w Gamma_w reproduces the normal wash
    of the nonlinear solver's wake velocity at the collocation points (Eq. 2)."""
    nl = lifting.reference_model()
    out = nl.step(0.0, lifting.dt, lifting.reference_inputs())
    assert np.abs(nodal_loads(out) - nodal_loads(lifting.reference)).max() < 1e-12 * np.abs(out.F_a).max()
    normal_wash = np.sum(lifting.n_G * lifting.u_w_ref, axis=-1)
    assert np.abs(lifting.A_w @ lifting.Gamma_w_ref - normal_wash).max() < 1e-12 * np.abs(normal_wash).max()
    assert np.abs(lifting.A_b @ lifting.Gamma_b_ref + normal_wash + np.sum(lifting.n_G * lifting.V_kin_ref, axis=-1)
                  ).max() < 1e-12 * lifting.params.V_inf


def velocities_only(eps, t, n_nodes=9):
    """Beam node rates without displacement (the lattice stays at the reference), spanwise varying."""
    R_dot, Psi_dot = np.zeros((n_nodes, 3)), np.zeros((n_nodes, 3))
    R_dot[:, 0], R_dot[:, 2] = 0.3 * eps, eps * np.cos(OMEGA * t)
    Psi_dot[:, 1] = eps * np.sin(OMEGA * t) * np.linspace(0.0, 1.0, n_nodes)
    return dict(R_a_dot=R_dot, Psi_dot=Psi_dot)


def frame_velocities(eps, t):
    """Velocity and angular velocity of frame a (Eq. 34's v_a + omega_a x R_a)."""
    return dict(v_a=eps * np.cos(OMEGA * t) * np.array([0.2, 0.1, 1.0]), omega_a=eps * np.array([0.3, 1.0, 0.2]))


GUST_DIRECTION = np.array([0.0, 0.3, 1.0]) / np.linalg.norm([0.0, 0.3, 1.0])


@pytest.mark.parametrize("case", ["beam rates", "frame velocities", "gust"])
def test_matches_nonlinear_to_second_order_with_lift(lifting, case):
    """alpha = 5 deg (CL 0.42): inputs that move no lattice point (beam rates, frame velocities,
    a uniform gust u_g_G, Eq. 3) keep the nonlinear lattice and wake exactly at the reference,
    so every term of the load linearisation (Eqs. 7-9: Gamma_ref times velocity perturbations,
    the rotation of the lift and drag directions with V_kin, Gamma_b_dot) is checked: error
    ratio 4.0000, error 2e-6 - 5e-6 of the response at eps = 1e-4."""
    if case == "gust":
        result = linear_vs_nonlinear(
            lifting, lambda eps, t: dict(u_g_G=np.tile(eps * GUST_DIRECTION, (lifting.n_b, 1))),
            nl_params=lambda eps: replace(lifting.params, gust=Gust(kind="sharp", amplitude=eps, x0=100.0,
                                                                    direction_G=tuple(GUST_DIRECTION))))
    else:
        result = linear_vs_nonlinear(lifting, velocities_only if case == "beam rates" else frame_velocities)
    assert_second_order(result, 1e-5)


@pytest.mark.parametrize("motion, bound", [(plunge, 1e-3), (pitch, 3e-3)])
def test_frozen_geometry_error_is_first_order_with_lift(lifting, motion, bound):
    """alpha = 5 deg, motions that move the lattice: the nonlinear wake follows the moving
    trailing edge and its segment midpoints move, the linear model keeps the reference wake and
    velocities at the reference midpoints (Sec. IV.C; the Kutta-Joukowski forces turn with the
    segments dl, linearised), errors proportional to eps Gamma_ref: ratio 2 when eps doubles.
    Measured at eps = 1e-4: plunge 5.9e-4 of the response, pitch 1.3e-3 (the pressure form, whose
    linearisation keeps dead loads: 3.1e-4 and 8.0e-3, load re-orientation 0.15 eps |y_ref|)."""
    (e1, r1), (e2, _) = linear_vs_nonlinear(lifting, motion)
    assert 1.9 < e2 / e1 < 2.1, (e1, e2)
    assert e1 < bound * r1, (e1, r1)


def fixed_point(lin, u):
    """x with x = A x + B u, from the descriptor form: (E - F) x = G u."""
    E, F, G = lin.descriptor()
    return scipy.sparse.linalg.spsolve((E - F).tocsc(), G @ u)


def lift_coefficient(lin, y):
    """CL of the nodal loads y (alpha = 0: lift along z_a = z_G), planform area reference."""
    S = lin.geometry[0].normal_area_G[1].sum()
    return y[:3 * lin.params.n_nodes].reshape(-1, 3)[:, 2].sum() / (0.5 * lin.params.rho * lin.params.V_inf ** 2 * S)


@pytest.mark.parametrize("how", ["pitch", "free stream"])
def test_steady_limit_reproduces_nonlinear_CL_alpha(flat, how):
    """The linear system's fixed point for a small angle of attack -- the beam nodes pitched by
    d (W_b rotation term) or the free stream turned by d (u_g_G = d V z_G) -- gives the
    nonlinear steady CL_alpha, the central difference of two UVLM.solve_steady solutions at
    +-d with the same truncated wake (steady_wake = 'finite'), to 1e-6 (measured 1.0e-8 both ways, the
    O(d^2) of the difference; the semi-infinite steady wake gives +0.69 %)."""
    p, d = flat.params, 1e-4
    if how == "pitch":
        Psi = np.zeros((p.n_nodes, 3))
        Psi[:, 1] = d
        u = flat.input_from_beam(Psi=Psi)
        CL = [flat.reference_model().solve_steady(UVLMInputs.at_rest(p, Psi=s * Psi), flat.dt).CL[0]
              for s in (1, -1)]
    else:
        u = flat.input_from_beam(u_g_G=np.tile([0.0, 0.0, d * p.V_inf], (flat.n_b, 1)))
        CL = [UVLM(replace(p, alpha=s * d), UVLMInputs.at_rest(p)).solve_steady(
            UVLMInputs.at_rest(p), flat.dt).CL[0] for s in (1, -1)]
    x = fixed_point(flat, u)
    CL_alpha_linear = lift_coefficient(flat, flat.C @ x + flat.D @ u) / d
    assert CL_alpha_linear == pytest.approx((CL[0] - CL[1]) / (2 * d), rel=1e-6)
    assert 4.0 < CL_alpha_linear < 5.0  # AR 8 (docs/uvlm.md: 4.64 at 8 x 32 panels)


def linear_harmonic_CL(k, h0, M=8, cycles=3):
    """First harmonic of CL over the last cycle for the plunge h0 sin(w t) (up) of the quasi-2-D
    wing of tests/uvlm/test_unsteady.py (AR 1000, 240 wake rows) through the linear model, with
    the sampling of test_unsteady.harmonic_response (dt = period / round(period M U / c))."""
    params = quasi_2d(M, wake_rows=240)
    U, b = params.V_inf, 0.5
    omega = k * U / b
    n_period = round(2 * np.pi / omega * M * U)
    dt = 2 * np.pi / omega / n_period
    lin = LinearUVLM(params, UVLMInputs.at_rest(params), dt)
    n = params.n_nodes
    x, CL = np.zeros(lin.n_x), []
    for step in range(1, cycles * n_period + 1):
        R, R_dot = np.zeros((n, 3)), np.zeros((n, 3))
        R[:, 2], R_dot[:, 2] = h0 * np.sin(omega * step * dt), h0 * omega * np.cos(omega * step * dt)
        x, y = lin.step(x, lin.input_from_beam(R_a=R, R_a_dot=R_dot))
        CL.append(lift_coefficient(lin, y))
    t = dt * np.arange(1, cycles * n_period + 1)[-n_period:]
    return 2 * np.mean(np.array(CL[-n_period:]) * np.exp(-1j * omega * t)) * 1j


@pytest.mark.parametrize("k, M", [(0.1, 8), (0.5, 8), (1.0, 16)])
def test_harmonic_plunge_vs_theodorsen(k, M):
    """Plunge h0 = 0.05 c of the quasi-2-D wing through the linear model: CL amplitude within
    5 % and phase within 5 deg of Theodorsen (NACA Report 496), the tolerance of the nonlinear
    test (test_unsteady.test_harmonic_plunge_vs_theodorsen). Measured: +0.035 % / +1.91 % at
    M = 8 (nonlinear +0.03 / +1.9 %), 0.46 / 1.25 deg. At k = 1 the linear limit at M = 8 is
    +5.06 % (the nonlinear test's +4.9 % at h0 = 0.05 c is the amplitude effect; at 0.01 c
    it is +5.06 % too, next test), so k = 1 is checked at M = 16: +2.08 %, 0.43 deg."""
    got, ref = linear_harmonic_CL(k, 0.05, M), theodorsen_CL(k, h0=0.05)
    assert abs(got) == pytest.approx(abs(ref), rel=0.05)
    assert abs(np.degrees(np.angle(got / ref))) < 5.0


def test_harmonic_plunge_vs_nonlinear():
    """k = 1, M = 8, plunge 0.01 c: the linear CL amplitude equals the nonlinear one
    (test_unsteady.harmonic_response) to 1e-3 and the phase to 0.05 deg (measured 6e-5,
    0.001 deg; at 0.05 c the nonlinear amplitude is 0.16 % lower, an O(h0^2) effect)."""
    h0 = 0.01
    got, nonlinear = linear_harmonic_CL(1.0, h0), harmonic_response(quasi_2d(8, wake_rows=240), 1.0, h0=h0)
    assert abs(got) == pytest.approx(abs(nonlinear), rel=1e-3)
    assert abs(np.degrees(np.angle(got / nonlinear))) < 0.05


def test_aerodynamic_eigenvalues_inside_unit_circle(lifting):
    """Structure fixed (u = 0): all eigenvalues of the discrete-time A lie inside the unit
    circle (the wake is stable; the truncated wake shift is nilpotent, the bound/wake feedback
    puts the wake modes on a ring near |lambda| = 0.85-0.9). AR 8, 4 x 8 panels, 40 rows:
    measured max |lambda| = 0.897. The sparse A agrees with the LinearOperator."""
    A = lifting.state_matrix("sparse")
    lam = np.linalg.eigvals(A.toarray())
    assert np.abs(lam).max() < 0.95
    assert np.abs(lam).max() > 0.5  # not trivially nilpotent: the wake feeds back on the wing
    v = np.random.default_rng(0).standard_normal(lifting.n_x)
    assert np.allclose(A @ v, lifting.state_matrix() @ v, rtol=0, atol=1e-12 * np.abs(A @ v).max())


@pytest.mark.parametrize("second_order", [True, False])
def test_step_is_the_assembled_system(second_order):
    """step(x, u) = (A x + B u, C x' + D u); E x' = F x + G u (descriptor form); beam-level B =
    B T_beam. With first-order Gamma_b_dot there is no Gamma_b_old state (n_x = 2 n_b + n_w)."""
    lin = small_wing(5.0, M=3, N=4, wake_rows=6, second_order_Gamma_dot=second_order)
    assert lin.n_x == (3 if second_order else 2) * lin.n_b + lin.n_w
    rng = np.random.default_rng(1)
    x, u = rng.standard_normal(lin.n_x), rng.standard_normal(lin.n_u)
    x1, y = lin.step(x, u)
    assert np.allclose(x1, lin.state_matrix("sparse") @ x + lin.input_matrix() @ u, rtol=1e-12, atol=1e-10)
    assert np.allclose(y, lin.C @ x1 + lin.D @ u, rtol=1e-12, atol=1e-10)
    E, F, G = lin.descriptor()
    assert np.abs(E @ x1 - F @ x - G @ u).max() < 1e-10 * np.abs(x1).max()
    u_beam = rng.standard_normal(lin.T_beam.shape[1])
    assert np.allclose(lin.input_matrix(beam=True) @ u_beam, lin.input_matrix() @ (lin.T_beam @ u_beam))


def test_rate_first_order_matches_nonlinear():
    """second_order_Gamma_dot=False (first-order Gamma_b_dot in the nonlinear loads): plunge at
    alpha = 0 still agrees to second order."""
    lin = small_wing(0.0, second_order_Gamma_dot=False)
    assert_second_order(linear_vs_nonlinear(lin, plunge, steps=20), 1e-4)


def test_bad_input_is_refused(flat):
    """Wrong shapes, NaN and unsupported settings raise ValueError naming the problem."""
    x, u = np.zeros(flat.n_x), np.zeros(flat.n_u)
    with pytest.raises(ValueError, match="x: expected shape"):
        flat.step(x[:-1], u)
    with pytest.raises(ValueError, match="u: contains NaN"):
        flat.step(x, np.full(flat.n_u, np.nan))
    with pytest.raises(ValueError, match="Psi: expected shape"):
        flat.input_from_beam(Psi=np.zeros(3))
    with pytest.raises(ValueError, match="form must be"):
        flat.state_matrix("dense")
    p, inputs = flat.params, flat.reference_inputs()
    with pytest.raises(ValueError, match="dt must be positive"):
        LinearUVLM(p, inputs, 0.0)
    with pytest.raises(ValueError, match="epsilon = 1"):
        LinearUVLM(replace(p, epsilon=0.5), inputs, flat.dt)
    with pytest.raises(ValueError, match="gust must be None"):
        LinearUVLM(replace(p, gust=Gust()), inputs, flat.dt)
    with pytest.raises(ValueError, match="R_a: contains NaN"):
        LinearUVLM(p, replace(inputs, R_a=np.full_like(inputs.R_a, np.nan)), flat.dt)


def test_goland_lattice_builds_in_seconds(tmp_path):
    """Goland wing (cases/goland.toml) refined to M = 16, N = 32 (32 beam elements), 160 wake
    rows: n_b = 512, n_w = 5120, n_x = 6656, n_u = 4902 (lattice), 1938 (beam level). Measured
    on 2 shared cores: build 0.5-2.3 s, step 2.0-2.7 ms, A product 1.7 ms."""
    import time
    from pathlib import Path

    from sharpfmu.master.case import load_case
    text = Path(__file__).parents[2].joinpath("cases", "goland.toml").read_text()
    for old, new in (("n_elem = 16", "n_elem = 32"), ("M = 8", "M = 16"), ("wake_rows = 60", "wake_rows = 160")):
        assert old in text
        text = text.replace(old, new)
    (tmp_path / "goland.toml").write_text(text)
    case = load_case(tmp_path / "goland.toml")
    params = case.uvlm_params()
    start = time.perf_counter()
    lin = LinearUVLM(params, UVLMInputs.at_rest(params), case.aero.step_size(case.surfaces))
    assert time.perf_counter() - start < 20.0
    assert (lin.n_b, lin.n_w, lin.n_x, lin.n_u, lin.n_y) == (512, 5120, 6656, 4902, 198)
    assert lin.T_beam.shape == (4902, 12 * 33 + 6 + 3 * 512)  # R_a, Psi, rates, v_a, omega_a, u_g_G
    y = lin.step(np.zeros(lin.n_x), lin.input_from_beam(Psi_dot=np.full((params.n_nodes, 3), 1e-3)))[1]
    assert np.all(np.isfinite(y)) and np.abs(y).max() > 0


def test_at_flight_equals_a_model_built_at_that_speed():
    """LinearUVLM.at_flight(V, rho): with dt = c / (M V) only velocities, circulations and loads
    scale (V, rho V^2); every matrix equals that of a model built at (V, rho) to round-off
    (Goland lattice at alpha = 3 deg, 150 -> 190 m/s, rho 1.02 -> 0.9)."""
    from sharpfmu.master.case import load_case
    from sharpfmu.master.analyses.linear.build import flight_params
    case = load_case(Path(__file__).resolve().parents[2] / "cases" / "goland.toml")
    p0, dt0 = flight_params(case, 150.0, 1.02, np.radians(3.0))
    p1, dt1 = flight_params(case, 190.0, 0.9, np.radians(3.0))
    moved = LinearUVLM(p0, UVLMInputs.at_rest(p0), dt0).at_flight(190.0, 0.9)
    fresh = LinearUVLM(p1, UVLMInputs.at_rest(p1), dt1)
    assert np.isclose(moved.dt, fresh.dt, rtol=1e-14) and np.allclose(moved.rate, fresh.rate, rtol=1e-12)
    for name in ("A_b", "A_w", "W", "C", "D", "T_beam", "Gamma_b_ref", "Gamma_w_ref", "V_segment_ref"):
        a, b = (getattr(m, name) for m in (moved, fresh))
        a, b = (x.toarray() if hasattr(x, "toarray") else np.asarray(x) for x in (a, b))
        assert np.abs(a - b).max() <= 1e-12 * np.abs(b).max(), name
    assert np.allclose(moved.reference.F_a, fresh.reference.F_a, rtol=0, atol=1e-12 * np.abs(fresh.reference.F_a).max())
    with pytest.raises(ValueError, match="the reference lattice moves"):
        moving = replace(UVLMInputs.at_rest(p0), v_a=np.array([1.0, 0, 0]))
        LinearUVLM(p0, moving, dt0).at_flight(190.0)
