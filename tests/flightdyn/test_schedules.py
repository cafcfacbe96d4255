"""Command schedules: the (1-cos) doublet of Fig. 11a (zero mean, continuity, amplitude), step, ramp."""
import numpy as np
import pytest
from scipy.integrate import quad

from sharpfmu.flightdyn import KINDS, Commands

A, T0, T = np.radians(5.0), 1.0, 1.0


def single(kind, trim=0.0, amplitude=A, t0=T0, duration=T):
    c = Commands([trim], [KINDS.index(kind)], [amplitude], [t0], [duration])
    return lambda t: float(c.values(t)[0])


def test_doublet_zero_integral_amplitude_and_continuity():
    d = single("doublet", trim=0.02)
    integral = sum(quad(lambda t: d(t) - 0.02, a, b)[0] for a, b in ((0, T0), (T0, T0 + T), (T0 + T, T0 + 2 * T),
                                                                    (T0 + 2 * T, 4.0)))
    assert abs(integral) < 1e-12
    assert d(T0 + T / 2) == pytest.approx(0.02 + A, abs=1e-15)  # up ...
    assert d(T0 + 1.5 * T) == pytest.approx(0.02 - A, abs=1e-15)  # ... then down
    t = np.linspace(0, 4, 40001)
    values = np.array([d(x) for x in t])
    assert values.max() == pytest.approx(0.02 + A) and values.min() == pytest.approx(0.02 - A)
    assert np.max(np.abs(np.diff(values))) < 2 * np.pi * A / T * (t[1] - t[0]) * 1.001  # no jump (slope bound)
    for edge in (T0, T0 + T, T0 + 2 * T):  # continuous with its slope (zero) at the joins
        assert abs(d(edge - 1e-7) - d(edge + 1e-7)) < 1e-12
    assert d(0.5) == 0.02 and d(3.5) == 0.02


def test_step_and_ramp():
    step, ramp = single("step", trim=1.0, amplitude=2.0), single("ramp", amplitude=3.0, duration=2.0)
    assert (step(T0 - 1e-9), step(T0), step(10.0)) == (1.0, 3.0, 3.0)
    assert [ramp(t) for t in (0.0, T0, T0 + 0.5, T0 + 2.0, 9.0)] == [0.0, 0.0, 0.75, 3.0, 3.0]
    assert single("none", trim=0.3)(T0 + 0.5) == 0.3


def test_channels_are_independent_and_bad_values_refused():
    c = Commands([0.0, 10.0], [3, 1], [1.0, 5.0], [0.0, 1.0], [1.0, 1.0])
    np.testing.assert_array_equal(c.values(0.5), [1.0, 10.0])
    np.testing.assert_array_equal(c.values(1.5), [-1.0, 15.0])
    with pytest.raises(ValueError, match="duration: channel 1"):
        Commands([0, 0], [0, 2], [0, 0], [0, 0], [1, 0])
    with pytest.raises(ValueError, match="kind: channel 0 has kind 7"):
        Commands([0], [7], [0], [0], [1])
    with pytest.raises(ValueError, match="amplitude: shape"):
        Commands([0, 0], [0, 0], [0], [0, 0], [1, 1])


@pytest.mark.parametrize("kind", ["doublet", "ramp", "step", "none"])
def test_rates_are_the_time_derivative_of_the_commands(kind):
    """rates(t) against a central difference of values(t) away from the schedule's corners
    (doublet: A pi/T sin 2 pi tau, peak pi A/T at tau = 1/4; ramp: A/T; step, none: 0)."""
    c = Commands([0.1], [KINDS.index(kind)], [A], [T0], [T])
    h = 1e-6
    for t in np.linspace(0.0, 4.0, 81) + 0.0123:  # no sample on a corner of the ramp
        fd = (c.values(t + h) - c.values(t - h)) / (2 * h)
        np.testing.assert_allclose(c.rates(t), fd, rtol=0, atol=1e-8)
    if kind == "doublet":
        assert c.rates(T0 + T / 4)[0] == pytest.approx(np.pi * A / T, rel=1e-14)
        assert c.rates(T0 + 1.25 * T)[0] == pytest.approx(-np.pi * A / T, rel=1e-14)
