"""UVLM.save / UVLM.restore: step, save, step, restore, step again gives the same bits."""
import pickle

import numpy as np

from sharpfmu.uvlm import UVLM, Gust, UVLMInputs
from wings import rectangular_wing


def _inputs(params, k):
    """Inputs of step k: the tip bends on every other step (A_b rebuilt), rigid in between
    (cached LU reused), with a moving frame."""
    inputs = UVLMInputs.at_rest(params, omega_a=np.array([0.0, 0.02, 0.0]), v_a=np.array([0.0, 0.0, 0.1 * k]))
    inputs.Psi[-1, 0] = 0.01 * (k % 2)
    inputs.R_a_dot[-1, 2] = 0.05 * k
    return inputs


def _run(model, k0, n):
    outs = [model.step(k * 0.025, 0.025, _inputs(model.params, k + 1)) for k in range(k0, k0 + n)]
    return np.concatenate([np.r_[o.F_a.ravel(), o.M_a.ravel(), o.Gamma_b, o.CL, o.Gamma_w_total] for o in outs])


def test_restore_repeats_the_steps_bit_for_bit():
    params = rectangular_wing(4, 4, 8, wake_rows=6, free_wake=True, core_radius=0.01,
                              gust=Gust(kind="sharp", amplitude=0.5, x0=0.3))
    model = UVLM(params, _inputs(params, 0))
    _run(model, 0, 3)
    saved = model.save()
    first = _run(model, 3, 4)
    model.restore(saved)
    assert np.array_equal(_run(model, 3, 4), first)
    model.restore(saved)  # the saved point is not consumed by a restore
    assert np.array_equal(_run(model, 3, 4), first)
    model.restore(pickle.loads(pickle.dumps(saved)))  # and survives pickling (FMU state serialization)
    assert np.array_equal(_run(model, 3, 4), first)


def test_saved_point_is_independent_of_the_model():
    """Changes of the live state, before or after a restore, do not reach the saved point."""
    params = rectangular_wing(4, 4, 8, wake_rows=6)
    model = UVLM(params, _inputs(params, 0))
    _run(model, 0, 2)
    saved = model.save()
    Gamma_b, X_w, t = model.state.Gamma_b.copy(), model.state.wakes[0].X_G.copy(), model.state.t
    for _ in range(2):
        _run(model, 2, 3)
        model.state.Gamma_b[:] = np.nan
        model.state.wakes[0].X_G[:] = np.nan
        model.restore(saved)
        assert model.state.t == t and np.array_equal(model.state.Gamma_b, Gamma_b)
        assert np.array_equal(model.state.wakes[0].X_G, X_w)
