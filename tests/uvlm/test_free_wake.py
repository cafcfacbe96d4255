"""Free wake (Eq. 5): symmetry of roll-up, circulation, small effect on lift at small alpha."""
import numpy as np
import pytest

from sharpfmu.uvlm import UVLM, UVLMInputs
from wings import rectangular_wing, steady

M, N, DT = 6, 12, 1.0 / 60.0


def _free_run(n_steps):
    params = rectangular_wing(4, M, N, alpha=np.radians(5), wake_rows=40, free_wake=True, core_radius=0.02)
    inputs = UVLMInputs.at_rest(params)
    model = UVLM(params, inputs)
    te_history, outs = [], []
    for k in range(n_steps):
        te_history.append(model.state.Gamma_b.reshape(M, N)[-1].copy())
        outs.append(model.step(k * DT, DT, inputs))
    return model, te_history, outs


def test_roll_up_is_symmetric_and_conserves_circulation():
    """Symmetric wing and flow: the rolled-up wake is the mirror image of itself about
    y = 0 to round-off, it has rolled up (tip corners moved inboard/up), and every wake
    ring keeps the circulation it was shed with (Helmholtz; Kelvin at shedding, Eq. 6)."""
    model, te_history, _ = _free_run(30)
    w = model.state.wakes[0]
    X = w.active_corners
    mirror = X[:, ::-1] * np.array([1, -1, 1])
    assert np.max(np.abs(X - mirror)) < 1e-9
    tip_z = X[-1, 0, 2] - X[-1, N // 2, 2]
    assert abs(tip_z) > 1e-3  # the wake is no longer flat
    for r in range(w.n_rows):
        assert np.array_equal(w.Gamma_w[r], te_history[-1 - r])


def test_free_wake_steady_lift_close_to_prescribed():
    """At alpha = 5 deg the relaxed free wake changes the steady CL by less than 2 %
    (Katz & Plotkin Sec. 13.13: wake shape is a second-order effect on lift)."""
    params = rectangular_wing(4, M, N, alpha=np.radians(5), wake_rows=40, core_radius=0.02)
    inputs = UVLMInputs.at_rest(params)
    prescribed = steady(params, DT * 6).CL[0]
    free = UVLM(params, inputs).solve_steady(inputs, DT * 6, relax_iterations=6).CL[0]
    assert free != prescribed
    assert free == pytest.approx(prescribed, rel=0.02)


def test_unsteady_free_wake_lift_close_to_prescribed():
    """After 30 steps the free- and prescribed-wake CL differ by less than 2 %."""
    _, _, outs = _free_run(30)
    params = rectangular_wing(4, M, N, alpha=np.radians(5), wake_rows=40, core_radius=0.02)
    inputs = UVLMInputs.at_rest(params)
    model = UVLM(params, inputs)
    for k in range(30):
        out = model.step(k * DT, DT, inputs)
    assert outs[-1].CL[0] == pytest.approx(out.CL[0], rel=0.02)
