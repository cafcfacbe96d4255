"""Load mapping (Eqs. 35-36), frame invariance, multiple surfaces, flaps, state, bad input."""
import pickle

import numpy as np
import pytest

from sharpfmu.common.rotations import crv_to_rotation, rotation_to_crv, rotation_to_quat
from sharpfmu.uvlm import UVLM, Gust, UVLMInputs, UVLMParams, rectangular_surface
from sharpfmu.uvlm.kernels import induced_velocity
from wings import rectangular_wing, run, steady


def test_segment_kernel_matches_closed_form():
    """Straight segment of length 2 along z, point at distance d on its bisector:
    v = Gamma/(4 pi d) * 2 cos(theta), cos(theta) = 1/sqrt(1 + d^2) (Katz & Plotkin Eq. 2.68)."""
    d = 0.7
    v = induced_velocity([[d, 0, 0]], [[0, 0, -1]], [[0, 0, 1]], [2.0], 0.0)[0]
    assert v == pytest.approx([0, 2.0 / (4 * np.pi * d) * 2 / np.sqrt(1 + d * d), 0], rel=1e-12)
    assert np.all(induced_velocity([[0, 0, 0.3], [0, 0, 5.0]], [[0, 0, -1]], [[0, 0, 1]], [1.0], 0.0) == 0.0)


def test_collinear_pieces_induce_as_one_segment():
    """Biot-Savart is additive along a line (v ~ e/h (cos theta_1 - cos theta_2) with the distance h): a
    straight wake of uniform strips (Wake.inducing: one ring per strip) induces what its rows do, to
    round-off without a core; with the core (measured from each piece: kernels) the pieces' factors differ
    only near their ends, by at most (r_c / D)^4 / 2 at distance D from the corners: 1.3e-14 at the
    default r_c = 1e-4 and these points (D >= 0.25 m; measured 1.8e-15, and 9e-5 with r_c = 0.05);
    a bent wake is not collapsed."""
    from sharpfmu.uvlm.kernels import concat_segments, grid_segments
    from sharpfmu.uvlm.wake import Wake
    rows, te = 12, np.stack([np.zeros(5), np.linspace(-1.0, 1.0, 5), 0.1 * np.linspace(-1, 1, 5) ** 2], axis=-1)
    wake = Wake.empty(rows, te)
    wake.X_G[:] = te + np.arange(rows + 1)[:, None, None] * 0.3 * np.array([1.0, 0.05, 0.02])
    wake.Gamma_w[:] = [0.7, 1.1, 0.9, 0.4]
    wake.n_rows = rows
    P = np.random.default_rng(3).normal(size=(40, 3))
    X, G = wake.inducing
    assert X.shape[0] == 2 and G.shape == (1, 4)
    for core in (0.0, 1e-4):
        full = induced_velocity(P, *concat_segments(grid_segments(wake.active_corners, wake.active_Gamma)), core)
        collapsed = induced_velocity(P, *concat_segments(grid_segments(X, G)), core)
        assert np.abs(collapsed - full).max() < 1e-14 * np.abs(full).max()
    wake.X_G[5, 2, 2] += 1e-6
    assert wake.inducing[0].shape[0] == rows + 1


def test_influence_from_lattice_lines_equals_ring_by_ring():
    """A_b from every lattice line once with the rings on its two sides (kernels.ring_lines) equals the sum
    over each ring's four segments (kernels.ring_segments) on a curved, twisted lattice, and a strip whose
    rings share one column (the steady wake's E) leaves out its inner lines without changing the result."""
    from sharpfmu.uvlm.kernels import normal_influence_matrix, ring_lines, ring_segments
    i, j = np.meshgrid(np.arange(5), np.arange(7), indexing="ij")
    X = np.stack([0.3 * i + 0.05 * j ** 1.5, 0.5 * j - 0.02 * i * j, 0.1 * np.sin(i + 0.3 * j)], axis=-1)
    P = np.random.default_rng(4).normal(size=(24, 3))
    n = np.random.default_rng(5).normal(size=(24, 3))
    columns = np.arange(24).reshape(4, 6)
    A, B, ring = ring_segments(X)
    by_ring = normal_influence_matrix(P, n, A, B, ring, 24, 0.01)
    A, B, plus, minus = ring_lines(X, columns)
    assert A.shape[0] == 5 * 6 + 4 * 7
    by_line = normal_influence_matrix(P, n, A, B, plus, 24, 0.01, column_minus=minus)
    assert np.abs(by_line - by_ring).max() < 1e-14 * np.abs(by_ring).max()
    strip = np.broadcast_to(columns[-1], (4, 6))
    A, B, plus, minus = ring_lines(X, strip)
    assert A.shape[0] == 2 * 6 + 4 * 7
    merged = normal_influence_matrix(P, n, A, B, plus, 24, 0.01, column_minus=minus)
    expected = np.zeros_like(by_ring)
    expected[:, columns[-1]] = sum(by_ring[:, columns[r]] for r in range(4))
    assert np.abs(merged - expected).max() < 1e-14 * np.abs(expected).max()


@pytest.mark.parametrize("n_points", [3, 300])
def test_split_segment_matches_closed_form_threaded_or_not(n_points):
    """The segment of the test above cut into 2000 collinear pieces induces the same velocity (the
    Biot-Savart integral is additive along the line), in one thread (3 x 2000 point-segment pairs)
    and threaded (300 x 2000 > kernels.PARALLEL_PAIRS)."""
    from sharpfmu.uvlm import kernels
    S = 2000
    z = np.linspace(-1, 1, S + 1)
    A, B = np.zeros((S, 3)), np.zeros((S, 3))
    A[:, 2], B[:, 2] = z[:-1], z[1:]
    d = np.linspace(0.2, 3.0, n_points)
    P = np.zeros((n_points, 3))
    P[:, 0] = d
    assert (n_points * S > kernels.PARALLEL_PAIRS) == (n_points == 300)
    v = induced_velocity(P, A, B, np.full(S, 2.0), 0.0)
    np.testing.assert_allclose(v[:, 1], 2.0 / (4 * np.pi * d) * 2 / np.sqrt(1 + d * d), rtol=1e-11)
    assert np.all(v[:, [0, 2]] == 0.0)


@pytest.mark.parametrize("load_form", ["kutta_joukowski", "pressure"])
def test_mapping_conserves_force_and_moment(load_form):
    """Nodal forces sum to the panel forces (UVLMOutputs.F_panel_G); nodal moments + R x F equal the
    moment of the loads about any point (Eq. 36 with exact lumping): pressure form, the panel forces
    at the ring leading segments; Kutta-Joukowski, the segment forces at their midpoints (the
    panel forces without the chordwise segments' at the leading-segment midpoints, those on the
    spanwise lines at theirs)."""
    from sharpfmu.uvlm.loads import bound_segments, panel_share
    params = rectangular_wing(6, 6, 12, wake_rows=10, load_form=load_form)
    inputs = UVLMInputs.at_rest(params)
    model = UVLM(params, inputs)
    out = model.solve_steady(inputs, 0.1)
    g = model.state.geometry[0]
    x_span, _, x_chord, _ = bound_segments(g.ring_a)
    F = out.F_panel_G
    assert out.F_a.sum(axis=0) == pytest.approx(F.sum(axis=0), rel=1e-12)
    O = np.array([0.3, -1.2, 0.4])
    M_nodes = out.M_a.sum(axis=0) + np.cross(inputs.R_a - O, out.F_a).sum(axis=0)
    if load_form == "pressure":
        M_ref = np.cross(x_span.reshape(-1, 3) - O, F).sum(axis=0)
    else:
        [(F_span, _, _), (F_chord, _, _)], = model._kutta_joukowski_loads(
            model.state, model.state.geometry, inputs, None)
        np.testing.assert_allclose(panel_share(F_span, F_chord).reshape(-1, 3), F, rtol=0, atol=1e-12)
        M_ref = (np.cross(x_span - O, F_span).reshape(-1, 3).sum(axis=0)
                 + np.cross(x_chord - O, F_chord).reshape(-1, 3).sum(axis=0))
    assert M_nodes == pytest.approx(M_ref, rel=1e-12, abs=1e-12)


def test_corner_velocities_are_the_time_derivative_of_the_corners():
    """Eq. 34 against Eq. 33: for a wing whose nodes translate and rotate (R_a(t), Psi(t)) in a frame a
    that moves and turns (p_G(t), C^{Ga}(t) = C0 exp(t omega_a~), v_a = C^{aG} p_G_dot), X_dot_G of
    surface_geometry equals the central difference of X_G (error O(h^2), h = 1e-4 s)."""
    from sharpfmu.common.rotations import quat_to_rotation
    from sharpfmu.uvlm.lattice import surface_geometry
    params = rectangular_wing(4.0, 3, 4, wake_rows=2)
    n, rng = params.n_nodes, np.random.default_rng(3)
    R1, R2, P0, P1 = (rng.normal(size=(n, 3)) for _ in range(4))
    omega_a, p1, p2 = np.array([0.3, -0.2, 0.5]), np.array([20.0, 1.0, -2.0]), np.array([0.5, 0.3, -1.0])
    C0 = crv_to_rotation(np.array([0.1, 0.2, -0.3]))

    def inputs(t):
        C_Ga = C0 @ crv_to_rotation(omega_a * t)
        p_G_dot = p1 + 2 * t * p2
        return UVLMInputs.at_rest(params, R_a=params.R0_a + 0.1 * np.sin(t) * R1 + 0.05 * t * t * R2,
                                  R_a_dot=0.1 * np.cos(t) * R1 + 0.1 * t * R2, Psi=0.2 * P0 + 0.3 * np.sin(t) * P1,
                                  Psi_dot=0.3 * np.cos(t) * P1, quat=rotation_to_quat(C_Ga), omega_a=omega_a,
                                  p_G=t * p1 + t * t * p2, v_a=C_Ga.T @ p_G_dot).validated(params)

    t, h = 0.4, 1e-4
    surface = params.surfaces[0]
    X_G = [surface_geometry(surface, inputs(t + k * h), params.R0_a).X_G for k in (-1, 1)]
    geometry = surface_geometry(surface, inputs(t), params.R0_a)
    assert np.allclose(quat_to_rotation(inputs(t).quat), C0 @ crv_to_rotation(omega_a * t), atol=1e-14)
    np.testing.assert_allclose(geometry.X_dot_G, (X_G[1] - X_G[0]) / (2 * h), rtol=0, atol=1e-7)  # got 1.4e-9


def test_rigid_rotation_of_nodes_equals_rotated_free_stream():
    """Rotating every beam node (R_a, Psi) by C is the same flow as rotating the free
    stream by C^T: forces in the body frame rotate with C (Galilean/frame invariance)."""
    C = crv_to_rotation(np.array([0.05, -0.08, 0.1]))
    base = rectangular_wing(6, 6, 12, alpha=np.radians(4), beta=np.radians(3), wake_rows=10)
    out0 = steady(base)
    u = C @ base.u_inf_G
    V = np.linalg.norm(u)
    rotated_params = rectangular_wing(6, 6, 12, alpha=np.arctan2(u[2], u[0]), beta=-np.arcsin(u[1] / V),
                                      wake_rows=10, V_inf=V)
    Psi = np.tile(rotation_to_crv(C), (base.n_nodes, 1))
    inputs = UVLMInputs.at_rest(base, R_a=base.R0_a @ C.T, Psi=Psi)
    out1 = UVLM(rotated_params, inputs).solve_steady(inputs, 0.1)
    assert out1.F_total_a == pytest.approx(C @ out0.F_total_a, rel=1e-8, abs=1e-10)
    assert out1.M_total_a == pytest.approx(C @ out0.M_total_a, rel=1e-8, abs=1e-10)


def test_orientation_quat_rotates_outputs():
    """A quaternion orientation of a with the free stream rotated along gives the same
    body-frame loads (same relative flow)."""
    params = rectangular_wing(6, 6, 12, wake_rows=5)
    out0 = steady(params)
    C = crv_to_rotation(np.array([0.0, 0.1, 0.0]))  # pitch a about y_G: alpha' = alpha - 0.1
    rotated = rectangular_wing(6, 6, 12, wake_rows=5, alpha=params.alpha - 0.1)
    inputs = UVLMInputs.at_rest(rotated, quat=rotation_to_quat(C))
    out1 = UVLM(rotated, inputs).solve_steady(inputs, 0.1)
    assert out1.F_total_a == pytest.approx(out0.F_total_a, rel=1e-8, abs=1e-10)
    assert out1.CL == pytest.approx(out0.CL, rel=1e-8)


def _wing_and_tail(gust=None, flap=False):
    """Wing (AR 6) and a tail 4 chords behind it, one beam node set each."""
    Nw, Nt = 12, 6
    R0 = np.zeros((Nw + 1 + Nt + 1, 3))
    R0[:Nw + 1, 1] = np.linspace(-3, 3, Nw + 1)
    R0[Nw + 1:, 0] = 4.0
    R0[Nw + 1:, 1] = np.linspace(-1, 1, Nt + 1)
    wing = rectangular_surface("wing", np.arange(Nw + 1), 1.0, 6, elastic_axis=0.0)
    tail = rectangular_surface("tail", np.arange(Nw + 1, Nw + Nt + 2), 0.5, 4, elastic_axis=0.0,
                               control_index=0 if flap else -1, flap_chord_fraction=0.25)
    return UVLMParams(surfaces=(wing, tail), R0_a=R0, V_inf=10.0, alpha=np.radians(3), wake_rows=60,
                      gust=gust)


def test_gust_reaches_tail_after_wing():
    """A 1-cos gust frozen in the air loads the tail about 4 c/U after the wing."""
    params = _wing_and_tail(Gust(kind="1-cos", length=2.0, amplitude=0.5, x0=-1.0))
    dt = 1.0 / 60
    CL = np.array([o.CL for o in run(params, 120, dt)])
    base = np.array([o.CL for o in run(_wing_and_tail(), 120, dt)])
    t = dt * np.arange(1, 121)
    peak_wing, peak_tail = t[np.argmax(CL[:, 0] - base[:, 0])], t[np.argmax(CL[:, 1] - base[:, 1])]
    assert peak_tail - peak_wing == pytest.approx(4.0 / 10.0, abs=0.08)


def test_elevator_deflection_adds_tail_lift():
    """Trailing edge down (delta > 0) on the aft 25 % of the tail chord increases tail
    lift; the wing ahead changes little."""
    params = _wing_and_tail(flap=True)
    inputs = UVLMInputs.at_rest(params)
    CL0 = UVLM(params, inputs).solve_steady(inputs, 0.05).CL
    CL1 = UVLM(params, inputs).solve_steady(UVLMInputs.at_rest(params, delta=[np.radians(5)]), 0.05).CL
    assert CL1[1] > CL0[1] + 0.05
    assert abs(CL1[0] - CL0[0]) < 0.1 * (CL1[1] - CL0[1])


def test_save_and_pickle_restore_bit_for_bit():
    """Saving the state, stepping, restoring and stepping again gives identical outputs."""
    params = rectangular_wing(4, 4, 8, wake_rows=6, free_wake=True, core_radius=0.01)
    inputs = UVLMInputs.at_rest(params)
    model = UVLM(params, inputs)
    for k in range(8):
        model.step(k * 0.025, 0.025, inputs)
    saved = pickle.dumps(model.save())
    a = model.step(0.2, 0.025, inputs)
    model.restore(pickle.loads(saved))
    b = model.step(0.2, 0.025, inputs)
    assert np.array_equal(a.F_a, b.F_a) and np.array_equal(a.Gamma_b, b.Gamma_b)


@pytest.mark.parametrize("field, value, message", [
    ("R_a", np.full((9, 3), np.nan), "R_a: contains NaN"),
    ("Psi", np.zeros((8, 3)), "Psi: expected shape"),
    ("quat", np.array([2.0, 0, 0, 0]), "unit quaternion"),
])
def test_bad_inputs_raise(field, value, message):
    params = rectangular_wing(4, 4, 8, wake_rows=4)
    model = UVLM(params, UVLMInputs.at_rest(params))
    with pytest.raises(ValueError, match=message):
        model.step(0.0, 0.01, UVLMInputs.at_rest(params, **{field: value}))


def test_zero_area_panel_and_zero_chord_raise():
    params = rectangular_wing(4, 4, 8, wake_rows=4)
    R = params.R0_a.copy()
    R[3] = R[2]
    with pytest.raises(ValueError, match="zero area"):
        UVLM(params, UVLMInputs.at_rest(params, R_a=R))
    s = params.surfaces[0]
    xi = s.xi_a.copy()
    xi[2] = 0.0
    bad = UVLMParams(surfaces=(rectangular_surface("w", s.node_indices, 1.0, 4),), R0_a=params.R0_a)
    object.__setattr__(bad.surfaces[0], "xi_a", xi)
    with pytest.raises(ValueError, match="zero chord"):
        UVLM(bad, UVLMInputs.at_rest(bad))


def test_tail_in_wing_downwash():
    """The wing's wake and bound vortices reduce the tail's lift (downwash, several
    surfaces interacting): tail CL with the wing ahead is lower than alone."""
    both = steady(_wing_and_tail(), dt=0.05)
    params = _wing_and_tail()
    tail_only = UVLMParams(surfaces=(params.surfaces[1],), R0_a=params.R0_a, V_inf=10.0,
                           alpha=params.alpha, wake_rows=60)
    alone = steady(tail_only, dt=0.05)
    assert both.CL[1] < 0.9 * alone.CL[0]


def test_epsilon_setting():
    """epsilon only moves the lattice used in Eq. (2) inside the step: a static wing gives
    the same loads for any epsilon; values outside [0, 1] are refused."""
    a = run(rectangular_wing(4, 4, 8, wake_rows=10), 10, 0.025)[-1]
    b = run(rectangular_wing(4, 4, 8, wake_rows=10, epsilon=0.5), 10, 0.025)[-1]
    assert np.array_equal(a.F_a, b.F_a)
    with pytest.raises(ValueError, match="epsilon"):
        UVLM(rectangular_wing(4, 4, 8, epsilon=1.5), UVLMInputs.at_rest(rectangular_wing(4, 4, 8)))


def test_flying_through_still_air_equals_free_stream():
    """Galilean invariance (Eqs. 3, 34): a wing flying with v_a through still air
    (V_inf = 0, p_G moving with it) gives the loads of the fixed wing in the free stream."""
    alpha, dt, n = np.radians(4.0), 0.025, 20
    fixed = run(rectangular_wing(4, 4, 8, alpha=alpha, wake_rows=30), n, dt)[-1]
    params = rectangular_wing(4, 4, 8, alpha=0.0, V_inf=0.0, wake_rows=30)
    v_a = -10.0 * np.array([np.cos(alpha), 0.0, np.sin(alpha)])
    flying = run(params, n, dt, lambda t: UVLMInputs.at_rest(params, v_a=v_a, p_G=v_a * t))[-1]
    assert flying.F_total_a == pytest.approx(fixed.F_total_a, rel=1e-9, abs=1e-9)
    assert flying.CL == pytest.approx(fixed.CL, rel=1e-9)


def test_state_size_fixed_by_wake_rows_not_steps():
    """Wake storage is preallocated: after 5 or 40 steps with 10 wake rows the state has
    the same size, and 10 rows are active after truncation."""
    params = rectangular_wing(4, 4, 8, wake_rows=10)
    inputs = UVLMInputs.at_rest(params)
    sizes = []
    for n in (5, 40):
        model = UVLM(params, inputs)
        for k in range(n):
            model.step(k * 0.025, 0.025, inputs)
        sizes.append(len(pickle.dumps(model.state)))
    assert sizes[0] == sizes[1]
    assert model.state.wakes[0].n_rows == 10
