"""Shared test cases: flat rectangular wings on a straight beam along y_a."""
import numpy as np

from sharpfmu.uvlm import UVLM, UVLMInputs, UVLMParams, rectangular_surface, span_stations


def rectangular_wing(AR, M, N, alpha=np.radians(5.0), chord=1.0, span_spacing="uniform",
                     elastic_axis=0.0, **settings):
    """Params of a flat wing of aspect ratio AR, chord c, beam nodes at elastic_axis*c."""
    R0_a = np.zeros((N + 1, 3))
    R0_a[:, 1] = span_stations(AR * chord, N, span_spacing)
    surface = rectangular_surface("wing", np.arange(N + 1), chord, M, elastic_axis=elastic_axis)
    settings.setdefault("V_inf", 10.0)
    return UVLMParams(surfaces=(surface,), R0_a=R0_a, alpha=alpha, **settings)


def steady(params, dt=0.1):
    """Outputs of the steady solution at rest."""
    inputs = UVLMInputs.at_rest(params)
    return UVLM(params, inputs).solve_steady(inputs, dt)


def quasi_2d(M=8, alpha=0.0, wake_rows=200, **settings):
    """AR 1000 wing with 8 spanwise panels: the high aspect ratio limit (2-D strip)."""
    return rectangular_wing(1000.0, M, 8, alpha=alpha, wake_rows=wake_rows, **settings)


def run(params, n_steps, dt, inputs_at=None):
    """Time histories (list of outputs) from rest; inputs_at(t) gives the inputs at t."""
    inputs_at = inputs_at or (lambda t: UVLMInputs.at_rest(params))
    model = UVLM(params, inputs_at(0.0))
    return [model.step(k * dt, dt, inputs_at((k + 1) * dt)) for k in range(n_steps)]
