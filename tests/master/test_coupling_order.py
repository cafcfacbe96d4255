"""Loose vs strong coupling on wing_tail (clamped): order of the loose-coupling error in dt
and the stability limit (docs/coupling.md; the study is bench/coupling_study.py).

Error = wing tip deflection (R_a z of node (0, 8, 0)) of a loose scheme minus that of strong
coupling at the same dt (tol 1e-10, beam newton_tolerance 1e-8, wake never truncated).
* Smooth start (``gust``: uvlm steady at alpha = 0, the undeformed beam at rest is an
  equilibrium, then a 1-cos gust of 1 m/s over 2.5 m): every loose scheme is first order.
* Impulsive start (uvlm from rest, the case's 4 deg): the load pulse of the first steps
  (dGamma/dt ~ Gamma/dt) is a fixed number of steps long, never resolved, so loose and
  strong coupling converge to different solutions as dt -> 0: e(dt) = a + b dt, a ~ -1.6e-4
  m for Jacobi and Gauss-Seidel alike; Gauss-Seidel's b has the opposite sign (|e| crosses
  zero near 2.5 ms and looked stalled).
* Stability: the loose schemes diverge above an added-mass ratio rho pi c^2/4 / m ~ 1
  (rho ~ 1-1.5 kg/m3 for the wing's 0.75 kg/m), earlier for smaller dt; strong converges.
"""
import sys
from pathlib import Path

import numpy as np
import pytest

from sharpfmu.master.cosim import StepRejected

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "bench"))
from coupling_study import fmus, run  # noqa: E402

LOOSE = {"jacobi": ("jacobi", False), "jacobi+p": ("jacobi", True),
         "gs": ("gauss-seidel", False), "gs+p": ("gauss-seidel", True)}


@pytest.fixture(scope="module")
def paths(tmp_path_factory):
    return fmus(tmp_path_factory.mktemp("coupling_order"))


def errors(paths, dt, T, start, schemes=LOOSE, **kw):
    """{scheme: z_tip(loose) - z_tip(strong)} at T, and the strong passes per step."""
    _, zs, passes, residual, _ = run(paths, "strong", dt, T, start, **kw)
    assert residual <= 1e-10
    return {name: run(paths, s, dt, T, start, predictor=p, **kw)[1][-1] - zs[-1]
            for name, (s, p) in schemes.items()}, passes


@pytest.mark.slow
def test_loose_error_is_first_order_from_a_smooth_start(paths):
    """Measured (T = 0.1 s, z_tip ~ 1.2 cm; strong 8-10 passes per step):

    | dt [ms] | jacobi | jacobi+p | gs | gs+p |
    | 5 | -1.448e-3 | -1.289e-3 | 2.496e-4 | 4.347e-4 |
    | 2.5 | -7.088e-4 | -6.179e-4 | 1.499e-4 | 2.451e-4 |
    | 1.25 | -3.486e-4 | -3.014e-4 | 8.14e-5 | 1.294e-4 |

    observed order log2(e(dt)/e(dt/2)) 1.03 / 1.06 / 0.74 / 0.83 (5 -> 2.5 ms) and
    1.02 / 1.04 / 0.88 / 0.92 (2.5 -> 1.25 ms): first order; the test runs 5 and 2.5 ms."""
    measured = {0.005: {"jacobi": -1.448e-3, "jacobi+p": -1.289e-3, "gs": 2.496e-4, "gs+p": 4.347e-4},
                0.0025: {"jacobi": -7.088e-4, "jacobi+p": -6.179e-4, "gs": 1.499e-4, "gs+p": 2.451e-4}}
    e = {}
    for dt in measured:
        e[dt], passes = errors(paths, dt, 0.1, "gust")
        assert passes.max() <= 10, passes
        for name, value in measured[dt].items():
            assert e[dt][name] == pytest.approx(value, rel=0.02), (dt, name, e[dt][name])
    for name in LOOSE:
        order = np.log2(e[0.005][name] / e[0.0025][name])
        assert 0.7 < order < 1.1, (name, order)


@pytest.mark.slow
def test_impulsive_start_error_does_not_shrink_with_dt(paths):
    """Measured (T = 0.04 s, impulsive start): gs+p 8.44e-5, -2.24e-5, -4.94e-5, -1.046e-4 and
    gs 9.3e-6, -6.32e-5, -7.06e-5, -1.154e-4 m at dt = 2.5, 1.25, 0.625, 0.3125 ms; Jacobi
    -1.141e-3, -6.28e-4, -3.59e-4, -2.63e-4. Richardson on the last two: all three tend to
    a ~ -1.6e-4 m, not 0 (Newmark alpha = 0.3: Jacobi and gs both tend to ~ -2.3e-4 m)."""
    e = {dt: errors(paths, dt, 0.04, "impulsive", schemes={k: LOOSE[k] for k in ("gs+p", "jacobi")})[0]
         for dt in (0.00125, 0.000625)}
    assert e[0.00125]["gs+p"] == pytest.approx(-2.24e-5, rel=0.05)
    assert e[0.000625]["gs+p"] == pytest.approx(-4.94e-5, rel=0.05)   # larger at half the dt
    assert e[0.000625]["jacobi"] == pytest.approx(-3.59e-4, rel=0.02)
    assert 1.6 < e[0.00125]["jacobi"] / e[0.000625]["jacobi"] < 1.9


def test_gauss_seidel_diverges_above_added_mass_ratio_one_and_earlier_for_smaller_dt(paths):
    """rho = 1.5 kg/m3 (added-mass ratio ~1.6), smooth gust start, T = 0.2 s (measured):
    Gauss-Seidel + predictor runs at dt = 5 ms (z_tip 0.108 m) but diverges at 2.5 ms (the beam
    rejects the step at t = 0.13 s; at 1.25 ms at t = 0.069 s). ~8 s CPU."""
    _, z, *_ = run(paths, "gauss-seidel", 0.005, 0.2, "gust", rho=1.5)
    assert z[-1] == pytest.approx(0.1083, rel=0.01)
    with pytest.raises(StepRejected, match=r"beam: doStep at t = 0.13 s"):
        run(paths, "gauss-seidel", 0.0025, 0.2, "gust", rho=1.5)


@pytest.mark.slow
def test_jacobi_diverges_at_lower_density_than_gauss_seidel(paths):
    """Measured, gust start, T = 0.2 s: rho = 1.5, dt = 5 ms: Jacobi diverges at t = 0.185 s
    (Gauss-Seidel + predictor runs); rho = 1, dt = 2.5 ms: Jacobi at t = 0.12 s, Gauss-Seidel
    without predictor at t = 0.1875 s, with the predictor it runs (z_tip 0.0951 m)."""
    with pytest.raises(StepRejected, match=r"beam: doStep at t = 0.185 s"):
        run(paths, "jacobi", 0.005, 0.2, "gust", predictor=False, rho=1.5)
    with pytest.raises(StepRejected, match=r"beam: doStep at t = 0.12 s"):
        run(paths, "jacobi", 0.0025, 0.2, "gust", predictor=False, rho=1.0)
    _, z, *_ = run(paths, "gauss-seidel", 0.0025, 0.2, "gust", rho=1.0)
    assert z[-1] == pytest.approx(0.09506, rel=0.01)


@pytest.mark.slow
def test_strong_coupling_converges_where_loose_coupling_diverges(paths):
    """rho = 3 kg/m3, dt = 5 ms: every loose scheme diverges (gs+p at t = 0.11 s), strong
    coupling runs 0.2 s to 1e-10 in 23.4 passes per step (max 26), z_tip 0.1223 m (measured)."""
    _, z, passes, residual, _ = run(paths, "strong", 0.005, 0.2, "gust", rho=3.0)
    assert residual <= 1e-10 and passes.max() <= 26 and z[-1] == pytest.approx(0.1223, rel=0.01)
    with pytest.raises(StepRejected, match=r"doStep at t = 0.11 s"):
        run(paths, "gauss-seidel", 0.005, 0.2, "gust", rho=3.0)
