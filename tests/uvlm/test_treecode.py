"""Treecode summation of the segment Biot-Savart sum (uvlm.treecode) against direct summation
(kernels.induced_velocity): issue 15's target is max |u_tree - u_direct| / max |u_direct| <= 1e-4
and the same for the RMS; the core of kernels measured from the segment."""
import numpy as np
import pytest

from sharpfmu.uvlm import UVLM, UVLMInputs, kernels, treecode
from wings import rectangular_wing

DT, CORE = 1.0 / 60.0, 0.02


def _errors(u, u_ref):
    """max |u - u_ref| / max |u_ref| and RMS |u - u_ref| / RMS |u_ref|."""
    e = np.linalg.norm(u - u_ref, axis=1)
    return e.max() / np.linalg.norm(u_ref, axis=1).max(), np.sqrt(np.mean(e ** 2) / np.mean(np.sum(u_ref ** 2, 1)))


def _rolled_sheet(rows=60, cols=24):
    """Segments and corners of a spiral (Kaden-like) rolled-up sheet, elliptic loading, 4 m span."""
    x = np.linspace(0.0, 15.0, rows + 1)[:, None]
    eta = np.linspace(-1.0, 1.0, cols + 1)[None, :]
    turn = 3.0 * np.pi * np.abs(eta) ** 3 * np.minimum(x / 5.0, 1.0)  # roll-up grows downstream
    radius = 0.5 * (1.0 - np.abs(eta))
    X = np.stack(np.broadcast_arrays(x, np.sign(eta) * (2.0 - radius * np.cos(turn)), radius * np.sin(turn)), axis=-1)
    Gamma = np.broadcast_to(0.5 * (np.sqrt(1 - eta[0, :-1] ** 2) + np.sqrt(1 - eta[0, 1:] ** 2)), (rows, cols))
    return X.reshape(-1, 3), kernels.concat_segments(list(kernels.grid_segments(X, Gamma)))


def test_core_is_measured_from_the_segment():
    """Beside the segment the Vatistas factor h^2 / sqrt(h^4 + r_c^4) of the line distance h; beyond
    its end that of the distance D to the end (uncored Biot-Savart, Katz & Plotkin Eq. 10.115, times it)."""
    A, B, rc = np.array([[0.0, 0.0, 0.0]]), np.array([[1.0, 0.0, 0.0]]), 0.1
    for P in ([0.5, 0.05, 0.0], [1.3, 0.05, 0.0], [-0.2, 0.0, 0.08]):
        P = np.array([P])
        r1, r2 = P - A, P - B
        D = np.linalg.norm(P[0, 1:]) if 0 < P[0, 0] < 1 else min(np.linalg.norm(r1), np.linalg.norm(r2))
        c = np.cross(r1, r2)
        e = (r1 / np.linalg.norm(r1) - r2 / np.linalg.norm(r2))[0]
        u = c / np.sum(c ** 2) * np.dot((B - A)[0], e) / (4 * np.pi)
        factor = D ** 2 / np.sqrt(D ** 4 + rc ** 4)
        np.testing.assert_allclose(kernels.induced_velocity(P, A, B, [1.0], rc), factor * u, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("order", [2, 4, 6])
def test_far_expansion_converges_at_its_order(order):
    """One cluster of random segments seen from distance d: the expansion's error falls as
    (rho / d)^(order + 1) (halving rho / d divides it by at least 2^order). theta just above
    rho / d: one far node, expanded to the full order."""
    rng = np.random.default_rng(0)
    A = rng.random((40, 3))
    B, G = A + 0.3 * rng.standard_normal((40, 3)), rng.standard_normal(40)
    ends = np.concatenate([A, B])
    c = 0.5 * (ends.min(axis=0) + ends.max(axis=0))
    rho = np.linalg.norm(ends - c, axis=1).max()
    direction = np.array([0.6, 0.48, 0.64])
    errors = []
    for d in (4.0, 8.0, 16.0):
        P = c + d * direction[None]
        u_ref = kernels.induced_velocity(P, A, B, G, 0.0)
        u = treecode.tree_velocity(P, A, B, G, 0.0, theta=1.01 * rho / d, order=order, leaf=40)
        errors.append(np.linalg.norm(u - u_ref) / np.linalg.norm(u_ref))
    assert errors[1] < errors[0] / 2 ** order and errors[2] < errors[1] / 2 ** order


def test_tree_equals_direct_on_a_rolled_up_sheet_and_converges_in_theta():
    """Rolled-up sheet (2 928 corners, 5 784 segments), r_c = 0.02: error <= 1e-4 max and RMS at the
    default theta, and it falls as theta decreases."""
    P, (A, B, G) = _rolled_sheet()
    u_ref = kernels.induced_velocity(P, A, B, G, CORE)
    errors = [_errors(treecode.tree_velocity(P, A, B, G, CORE, theta=theta), u_ref)
              for theta in (0.6, 0.45, treecode.THETA)]
    assert max(errors[-1]) <= 1e-4
    assert errors[0][0] > errors[1][0] > errors[2][0] and errors[0][1] > errors[1][1] > errors[2][1]


def _free_run(M, N, n_steps, method):
    params = rectangular_wing(4, M, N, alpha=np.radians(5), wake_rows=n_steps, free_wake=True, core_radius=CORE,
                              wake_summation=method, tree_summation_pairs=0)
    inputs = UVLMInputs.at_rest(params)
    model = UVLM(params, inputs)
    CL = [model.step(k * DT, DT, inputs).CL[0] for k in range(n_steps)]
    return model, np.array(CL)


def _corner_problem(model):
    """Targets and segments of the solver's wake-corner call (bound and wake segments) in the model's state."""
    state = model.state
    P = np.concatenate([w.active_corners.reshape(-1, 3) for w in state.wakes])
    return P, kernels.concat_segments([model._bound_segments(state.geometry, state.Gamma_b),
                                       model._wake_segments(state.wakes)])


def test_tree_equals_direct_on_a_wing_free_wake():
    """4 x 8 wing, 30 free-wake steps (the solver's wake-corner call: bound and wake segments):
    tree within 1e-4 of direct, max and RMS."""
    P, (A, B, G) = _corner_problem(_free_run(4, 8, 30, "direct")[0])
    u_ref = kernels.induced_velocity(P, A, B, G, CORE)
    assert max(_errors(treecode.induced_velocity(P, A, B, G, CORE, "tree"), u_ref)) <= 1e-4


@pytest.mark.slow
def test_free_wake_run_with_the_tree_equals_the_direct_run():
    """6 x 12 wing, 60 free-wake steps: the wake shape and CL of the whole run with the tree within
    1e-4 of the direct run's (wake extent and max CL)."""
    direct, CL_direct = _free_run(6, 12, 60, "direct")
    tree, CL_tree = _free_run(6, 12, 60, "tree")
    X_d, X_t = direct.state.wakes[0].active_corners, tree.state.wakes[0].active_corners
    assert np.max(np.abs(X_t - X_d)) <= 1e-4 * np.max(np.abs(X_d - X_d[0]))
    assert np.max(np.abs(CL_tree - CL_direct)) <= 1e-4 * np.max(np.abs(CL_direct))


def test_auto_follows_the_threshold():
    """'auto' sums directly (bit-identical) below tree_summation_pairs and by the tree from it on."""
    P, (A, B, G) = _rolled_sheet(8, 8)
    u_ref = kernels.induced_velocity(P, A, B, G, CORE)
    pairs = P.shape[0] * np.count_nonzero(G)
    assert np.array_equal(treecode.induced_velocity(P, A, B, G, CORE, "auto", pairs + 1), u_ref)
    assert np.array_equal(treecode.induced_velocity(P, A, B, G, CORE, "direct", 0), u_ref)
    u_tree = treecode.tree_velocity(P, A[G != 0], B[G != 0], G[G != 0], CORE)
    assert np.array_equal(treecode.induced_velocity(P, A, B, G, CORE, "auto", pairs), u_tree)


def test_bad_wake_summation_is_refused():
    with pytest.raises(ValueError, match="wake_summation must be one of 'auto', 'direct', 'tree', got 'fmm'"):
        UVLM(rectangular_wing(4, 2, 4, wake_summation="fmm"), None)
