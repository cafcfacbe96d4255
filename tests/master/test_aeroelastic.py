"""Static aeroelastic solution (sharpfmu.master.analyses.aeroelastic): rigid limit, linear limit, wash-in, load conservation;
Newton vs fixed point, static divergence (Patil, Hodges & Cesnik 2001), response near divergence."""
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from sharpfmu.beam.assembly import BeamSystem
from sharpfmu.beam.loads import BeamLoads
from sharpfmu.beam.state import BeamState
from sharpfmu.common.rotations import quat_to_rotation
from sharpfmu.master.analyses.aeroelastic import (AeroelasticError, AeroelasticSettings, LinearStructure, aero_loads_a, case_uvlm,
                                divergence, feedback_eigenvalue, solve_static_aeroelastic, uvlm_inputs)
from sharpfmu.master.case import Case, CaseError, load_case
from sharpfmu.master.output.results import read_table
from sharpfmu.master.run import run_case

CASES = Path(__file__).resolve().parents[2] / "cases"
HALE_WING = load_case(CASES / "hale_wing.toml")
TIP = HALE_WING.node("right_wing.end")


FIXED_POINT = AeroelasticSettings(load_steps=3, method="fixed_point")


def solve(sigma, loads=None, settings=AeroelasticSettings(load_steps=3), **aero):
    """Static aeroelastic solution of hale_wing and the rigid UVLM outputs at the same condition."""
    model = HALE_WING.beam_model(sigma)
    uvlm, dt = case_uvlm(HALE_WING, **aero)
    reference = BeamState.reference(model)
    rigid = uvlm.solve_steady(uvlm_inputs(uvlm.params, reference, []), dt)
    sol = solve_static_aeroelastic(BeamSystem(model), uvlm, HALE_WING.beam_loads() if loads is None else loads,
                                   reference, [], dt, settings)
    return sol, rigid, model


def test_rigid_limit_loads_equal_rigid_uvlm():
    sol, rigid, model = solve(1e-5)
    assert sol.iterations <= 4 and sol.residuals[-1] <= 1e-6
    L = aero_loads_a(sol.aero)
    assert np.abs(L - aero_loads_a(rigid)).max() <= 1e-4 * np.abs(L).max()
    assert np.linalg.norm(sol.state.q[TIP, :3] - model.R0_a[TIP]) < 1e-4  # 16 m semi-span


def test_small_loads_tip_deflection_proportional_to_dynamic_pressure():
    """No gravity, alpha = 0.5 deg, stiff wing (sigma = 0.01, far from divergence):
    z_tip(V = 20) / z_tip(V = 10) = q ratio = 4; on the sigma = 1 wing the wash-in feedback
    makes it 5.1, but the deflection stays proportional to alpha."""
    z = [solve(0.01, BeamLoads(), V_inf=V, alpha=np.radians(0.5))[0].state.q[TIP, 2] for V in (10.0, 20.0)]
    assert z[0] > 0
    assert z[1] / z[0] == pytest.approx(4.0, rel=0.005)
    z = [solve(1.0, BeamLoads(), V_inf=20.0, alpha=np.radians(a))[0].state.q[TIP, 2] for a in (0.25, 0.5)]
    assert z[1] / z[0] == pytest.approx(2.0, rel=0.005)


def test_wash_in_elastic_axis_aft_of_aerodynamic_centre():
    """EA at 50 %, AC at 25 %: the lift twists the wing nose-up (Psi_y > 0 on both sides) and CL grows."""
    sol, rigid, _ = solve(1.0)
    left = HALE_WING.node("left_wing.end")
    assert sol.state.q[TIP, 4] > 0.01 and sol.state.q[left, 4] > 0.01
    assert sol.aero.CL[0] > 1.1 * rigid.CL[0]
    assert sol.iterations < 15


def test_nodal_loads_conserve_the_uvlm_total():
    sol, _, _ = solve(1.0)
    out = sol.aero
    C_aG = quat_to_rotation(sol.state.frame.quat).T
    np.testing.assert_allclose(out.F_a.sum(axis=0), out.F_total_a, rtol=0, atol=1e-10 * np.abs(out.F_total_a).max())
    np.testing.assert_allclose(out.F_a.sum(axis=0), C_aG @ out.F_panel_G.sum(axis=0), rtol=1e-12, atol=1e-9)


def test_aitken_and_plain_relaxation_agree_aitken_faster():
    a, _, _ = solve(1.0, settings=FIXED_POINT)
    b, _, _ = solve(1.0, settings=replace(FIXED_POINT, aitken=False))
    np.testing.assert_allclose(a.state.q, b.state.q, atol=1e-4)
    assert a.iterations < b.iterations


def test_no_convergence_names_iteration_and_residual():
    with pytest.raises(AeroelasticError, match=r"\(fixed point\): no convergence at iteration 2: load residual \d"):
        solve(1.0, settings=AeroelasticSettings(max_iterations=2, method="fixed_point"))
    with pytest.raises(AeroelasticError, match=r"\(newton\): no convergence at iteration 2: load residual \d"):
        solve(1.0, settings=AeroelasticSettings(max_iterations=2))


@pytest.mark.parametrize("sigma", [0.1, 1.0])
def test_newton_equals_fixed_point(sigma):
    """Gravity and alpha = 4 deg (tip z 0.146 m at sigma = 0.1, 3.37 m at 1): the same equilibrium to
    the solvers' tolerance (load residual 1e-6), in fewer beam solves."""
    a, _, _ = solve(sigma, settings=FIXED_POINT)
    b, _, _ = solve(sigma)
    assert b.residuals[-1] <= 1e-6 and b.iterations < a.iterations
    np.testing.assert_allclose(b.state.q, a.state.q, rtol=0, atol=1e-5 * np.abs(a.state.q[TIP, 2]))
    np.testing.assert_allclose(aero_loads_a(b.aero), aero_loads_a(a.aero), rtol=0,
                               atol=1e-5 * np.abs(aero_loads_a(a.aero)).max())


def test_method_is_validated():
    text = (CASES / "hale_wing.toml").read_text().replace("aitken = true, load_steps = 3",
                                                         'aitken = true, load_steps = 3, method = "secant"')
    with pytest.raises(CaseError, match=r"study.static_aeroelastic.method: must be one of 'fixed_point', 'newton'"):
        Case.from_string(text)
    assert Case.from_string(text.replace('"secant"', '"fixed_point"')).study.static_aeroelastic.method == "fixed_point"
    with pytest.raises(ValueError, match="method"):
        AeroelasticSettings(method="secant")


# hale_wing with 4 elements per semi-span and M = 4 (fast; V_D 39.6 m/s against 39.8 for the full lattice)
COARSE_WING = Case.from_string((CASES / "hale_wing.toml").read_text().replace("n_elem = 16", "n_elem = 4")
                               .replace("M = 8", "M = 4"))


@pytest.fixture(scope="module")
def coarse_divergence():
    return divergence(COARSE_WING)


def near_divergence(case, ratio, q_D, alpha, settings, linear=False):
    """Static aeroelastic solution without gravity at q = ratio q_D, angle of attack ``alpha`` [rad]."""
    V = np.sqrt(2 * ratio * q_D / case.aero.rho)
    uvlm, dt = case_uvlm(replace(case, aero=replace(case.aero, V_inf=V, alpha=alpha)))
    system = BeamSystem(case.beam_model())
    return solve_static_aeroelastic(system, uvlm, BeamLoads(), BeamState.reference(system.model), [], dt, settings,
                                    LinearStructure(system) if linear else None)


def test_linear_response_grows_like_one_over_one_minus_q_over_q_D(coarse_divergence):
    """K_0 u = q A_s u + q f_alpha has u = q sum_i phi_i c_i / (1 - q / q_i): near the divergence
    eigenvalue q_D, z_tip (1 - q/q_D) / q tends to a constant (alpha = 0.001 deg keeps the lattice
    linear; measured 2.974e-3, 2.992e-3, 2.988e-3 m/Pa at q/q_D = 0.9, 0.95, 0.99, z_tip growing 11x)."""
    q_D, tip = coarse_divergence.q_D, COARSE_WING.node("right_wing.end")
    settings = AeroelasticSettings(tolerance=1e-9)
    ratios = np.array([0.9, 0.95, 0.99])
    z = np.array([near_divergence(COARSE_WING, r, q_D, np.radians(0.001), settings, linear=True).state.q[tip, 2]
                  for r in ratios])
    g = z * (1 - ratios) / (ratios * q_D)
    assert z[2] / z[0] > 10
    assert np.ptp(g) < 0.01 * g.mean()


@pytest.mark.parametrize("ratio", [0.9, 1.05])
def test_load_feedback_eigenvalue_is_q_over_q_D(coarse_divergence, ratio):
    """Linear structure, alpha = 0.001 deg: the largest eigenvalue of the load feedback at the
    equilibrium is q / q_D (measured 0.899998 and 1.049992). Past divergence (1.05 q_D) the linear
    system still has an equilibrium, and Newton finds it: the eigenvalue > 1 tells it is unstable."""
    q_D = coarse_divergence.q_D
    V = np.sqrt(2 * ratio * q_D / COARSE_WING.aero.rho)
    uvlm, dt = case_uvlm(replace(COARSE_WING, aero=replace(COARSE_WING.aero, V_inf=V, alpha=np.radians(0.001))))
    system = BeamSystem(COARSE_WING.beam_model())
    structure = LinearStructure(system)
    sol = solve_static_aeroelastic(system, uvlm, BeamLoads(), BeamState.reference(system.model), [], dt,
                                   AeroelasticSettings(tolerance=1e-9), structure)
    assert feedback_eigenvalue(system, uvlm, sol, [], dt, structure) == pytest.approx(ratio, rel=1e-4)


@pytest.mark.parametrize("ratio", [0.95 ** 2, 0.97 ** 2])
def test_newton_converges_near_divergence_where_the_fixed_point_does_not(coarse_divergence, ratio):
    """Nonlinear structure at V = 0.95 and 0.97 V_D, alpha = 0.05 deg, no gravity: Newton converges in
    a few iterations; the Aitken fixed point does not within the same 50-iteration budget."""
    q_D = coarse_divergence.q_D
    sol = near_divergence(COARSE_WING, ratio, q_D, np.radians(0.05), AeroelasticSettings())
    assert sol.residuals[-1] <= 1e-6 and sol.iterations <= 8
    with pytest.raises(AeroelasticError, match=r"\(fixed point\): no convergence at iteration 50"):
        near_divergence(COARSE_WING, ratio, q_D, np.radians(0.05), AeroelasticSettings(method="fixed_point"))


def test_divergence_mode_is_symmetric_nose_up_twist(coarse_divergence):
    mode, tip, left = coarse_divergence.mode, COARSE_WING.node("right_wing.end"), COARSE_WING.node("left_wing.end")
    assert mode[tip, 2] == pytest.approx(1.0) and mode[left, 2] == pytest.approx(1.0, rel=1e-6)
    assert mode[tip, 4] > 0 and mode[left, 4] == pytest.approx(mode[tip, 4], rel=1e-6)  # wash-in, as test_wash_in


@pytest.mark.slow
def test_hale_wing_divergence_above_patil_strip_theory():
    """Patil, Hodges & Cesnik (2001), the same wing at sigma = 1, rho = 0.0889: V_D = 37.29 m/s with
    strip theory (2D lift slope 2 pi everywhere). The 3D UVLM loses lift towards the tips, where the
    twist is largest, so V_D is higher (measured 39.82 m/s, +6.8 %)."""
    d = divergence(HALE_WING, 1.0)
    assert d.rho == 0.0889
    assert d.V_D > 37.29
    assert d.q_D == pytest.approx(0.5 * d.rho * d.V_D ** 2)


def test_static_aeroelastic_study_writes_loads(tmp_path):
    text = (CASES / "hale_wing.toml").read_text().replace('run = ["static", "modal", "static_aeroelastic"]',
                                                           'run = ["static_aeroelastic"]')
    path = tmp_path / "hw.toml"
    path.write_text(text)
    result = run_case(path, tmp_path / "out", sigma=0.5, plots=False)
    data, units = read_table(result.files["static_aeroelastic"])
    assert units["F_a"] == "N" and data["u_a"].shape == (HALE_WING.structure.n_nodes, 3)
    assert data["F_a"][:, 2].sum() > data["F_rigid_a"][:, 2].sum() > 0
