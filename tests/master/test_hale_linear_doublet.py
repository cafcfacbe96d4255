"""bench/hale_linear_doublet.py: Figure 11 (Sec. V.D) linearised about the nonlinear trim of the
HALE at 25 m/s, sigma = 0.2 (docs/hale-stability.md, "Linearised doublet (Figure 11)").

Fast: the linear doublet response is linear in the amplitude, and its slow swing after the
doublet is the phugoid of the linear model (flight_modes). Slow: the co-simulated FMUs from the
same trim, minus their drift from trim, follow the linear response of a small doublet.
"""
import sys
from pathlib import Path

import numpy as np
import pytest

from sharpfmu.master.analyses.linear.aircraft import flight_modes, phugoid_lanchester

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "bench"))
from hale_linear_doublet import linear_doublet, linear_model, nonlinear_doublet  # noqa: E402

SIGMA = 0.2


@pytest.fixture(scope="module")
def model():
    """(AircraftReference, AeroelasticSystem) about the nonlinear trim at sigma = 0.2."""
    return linear_model(SIGMA)


def test_linear_doublet_is_linear_in_the_amplitude(model):
    ref, system = model
    t, *small = linear_doublet(system, ref, 1.0, 3.0)
    _, *large = linear_doublet(system, ref, 2.0, 3.0)
    assert np.isclose(t[-1], 3.0) and np.abs(small[1]).max() > 0.05  # v_G,z of 1 deg: ~0.12 m/s
    for a, b in zip(small, large):
        assert np.allclose(b, 2 * a, rtol=1e-9, atol=1e-14 * np.abs(b).max())


def damped_sine_fit(t, y, omega0):
    """(Re s, Im s) of y = c + a e^{rt} cos(omega t + phi) fitted by least squares from omega0."""
    from scipy.optimize import curve_fit
    f = lambda t, c, a, r, w, phi: c + a * np.exp(r * (t - t[0])) * np.cos(w * (t - t[0]) + phi)  # noqa: E731
    p, _ = curve_fit(f, t, y, p0=(y.mean(), np.ptp(y) / 2, 0.0, omega0, 0.0))
    return p[2], abs(p[3])


@pytest.mark.slow  # about 25 s idle: the linear doublet to 30 s; the amplitude test stays default
def test_doublet_excites_the_phugoid(model):
    """After the doublet (t > 5 s) v_G,x swings at the phugoid of the linear model: a damped sine
    fitted to 5-30 s (started at Lanchester's sqrt(2) g / V = 0.555 rad/s) has the frequency of
    the lightly damped longitudinal pair of flight_modes within 2 % and its rate within 0.01 1/s
    (measured -0.005683 + 0.42143i from the fit and from flight_modes: equal to 1e-6)."""
    ref, system = model
    m, rigid = flight_modes(system, 30)
    phugoid = np.flatnonzero((m.omega > 0.1) & (m.omega < 1.0) & (np.abs(m.s.real) < 0.05))
    assert len(phugoid) == 1 and rigid[phugoid[0]] > 0.99, m.s[:12]
    s_p = m.s[phugoid[0]]
    t, vx, _, _ = linear_doublet(system, ref, 5.0, 30.0)
    keep = t >= 5.0
    rate, omega = damped_sine_fit(t[keep], vx[keep], phugoid_lanchester(25.0))
    print("phugoid", s_p, "fit", rate, omega)
    assert omega == pytest.approx(s_p.imag, rel=0.02) and abs(rate - s_p.real) < 0.01, (rate, omega, s_p)


@pytest.mark.slow
def test_cosimulation_follows_the_linear_doublet(model, tmp_path):
    """0.5 deg doublet, 3 s, Gauss-Seidel + predictor (bench/hale_doublet.py's setup): the FMUs
    minus their drift from trim (the same run without the doublet) differ from the linear
    response by max |nl - drift - lin| < 10 % of the linear peak-to-peak in v_G,x, v_G,z,
    omega_G,y (measured 2.9 %, 2.3 %, 6.9 % with the control rate in both models, 7.2 %, 4.3 %, 6.8 % without; 17 s). The difference is first order in the amplitude (0.25 -> 0.5 deg:
    ratio 2.0): loose-coupling lag and the frozen lifting geometry (docs/hale-stability.md)."""
    ref, system = model
    lin = linear_doublet(system, ref, 0.5, 3.0)
    drift, _ = nonlinear_doublet(ref, 0.0, tmp_path / "drift", 3.0, fmu_dir=tmp_path / "fmus")
    nl, _ = nonlinear_doublet(ref, 0.5, tmp_path / "doublet", 3.0, fmu_dir=tmp_path / "fmus")
    assert np.allclose(nl[0], lin[0])
    rel = [np.abs(a - d - b).max() / np.ptp(b) for a, d, b in zip(nl[1:], drift[1:], lin[1:])]
    print("max |nl - drift - lin| / lin p-p:", rel)
    assert max(rel) < 0.10, rel
