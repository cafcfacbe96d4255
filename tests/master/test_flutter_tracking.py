"""Wake-eliminated eigenproblem and mode tracking (sharpfmu.master.analyses.linear.tracking) on a coarse clamped
Goland wing (8 elements, M = 4, 20 wake rows: 400 states): T(lambda) is singular exactly at the
eigenvalues of A, Newton reproduces the dense eigenpairs, and the tracked flutter search equals
the ARPACK one."""
from pathlib import Path

import numpy as np
import pytest

import sharpfmu.master.analyses.linear.tracking as tracking
from sharpfmu.uvlm.solver import _BLAS
from sharpfmu.master.case import CaseError, load_case
from sharpfmu.master.analyses.linear.build import undeformed_model_at
from sharpfmu.master.analyses.linear.flutter import flutter_search
from sharpfmu.master.analyses.linear.modes import modes
from sharpfmu.master.analyses.linear.tracking import ModeTracker, ReducedProblem, delay_line
from coarse_cases import COARSE_HALE

ROOT = Path(__file__).resolve().parents[2]
RHO, ALPHA = 1.020, np.radians(0.01)
SPEEDS = [130.0, 160.0, 190.0]
COARSE = f'''[case]
base = "{(ROOT / "cases" / "goland.toml").as_posix()}"
name = "goland_coarse"
[beams.wing]
n_elem = 8
[[surfaces]]
name = "wing"
beam = "wing"
chord = 1.8288
elastic_axis = 0.33
leading_edge = [-1.0, 0.0, 0.0]
M = 4
[aero]
rho = {RHO}
alpha = {float(ALPHA)!r}
wake_rows = 20
'''


@pytest.fixture(scope="module", autouse=True)
def one_blas_thread():
    """Small dense products: a second BLAS thread only competes (stalls on a busy machine)."""
    with _BLAS.limit(limits=1, user_api="blas"):
        yield


@pytest.fixture(scope="module")
def case(tmp_path_factory):
    path = tmp_path_factory.mktemp("tracking") / "goland_coarse.toml"
    path.write_text(COARSE)
    return load_case(path)


@pytest.fixture(scope="module")
def system(case):
    return undeformed_model_at(case, RHO, ALPHA)(160.0)


@pytest.fixture(scope="module")
def eigen(system):
    """Dense A and its eigenvalues."""
    A = system.dense()
    return A, np.linalg.eigvals(A)


def test_the_reduced_problem_is_singular_at_the_eigenvalues_of_a(system, eigen):
    """sigma_min / sigma_max of T(lambda) (rows equilibrated: the structure's rows carry the
    stiffness, ~1e10) at the 12 eigenvalues of A of largest Re lambda (the band's modes and the
    aerodynamic lags) is below 1e-4 of its value 1e-3 away."""
    _, lam = eigen
    problem = ReducedProblem(system)
    assert problem.n == system.n_S + 8                         # 8 trailing-edge panels

    def ratio(lam_k):
        T = problem.matrix(lam_k)
        sv = np.linalg.svd(T / np.abs(T).max(axis=1)[:, None], compute_uv=False)
        return sv[-1] / sv[0]

    for lam_k in lam[np.argsort(-lam.real)[:12]]:
        assert ratio(lam_k) <= 1e-4 * ratio(lam_k + 1e-3), lam_k


def test_newton_converges_to_the_dense_eigenpairs(system, eigen):
    """From ARPACK's modes perturbed by 1e-3, Newton on T reaches A's dense eigenvalues to 1e-8
    relative (measured ~1e-14) and its full eigenvector satisfies A x = lambda x; T'(lambda) v
    is the derivative of T(lambda) v (central differences)."""
    A, lam = eigen
    problem = ReducedProblem(system)
    m = modes(system, 8, vectors=True)
    for s, x in zip(m.s, m.vectors.T):
        start = np.exp(s * system.dt) * (1 + 1e-3)
        found = problem.newton(start, problem.reduce(x))
        assert found is not None, s
        lam_k, v = found
        assert np.min(np.abs(lam - lam_k)) <= 1e-8 * abs(lam_k), (s, np.min(np.abs(lam - lam_k)))
        x_k = problem.full_vector(lam_k, v)
        assert np.linalg.norm(A @ x_k - lam_k * x_k) <= 1e-10 * np.linalg.norm(x_k)
        h = 1e-6
        dTv = problem.derivative(start, v, *problem.wake(start, derivative=True))
        T = problem.matrix(start)
        assert np.all(np.abs(problem.apply(start, v) - T @ v) <= 1e-12 * (np.abs(T) @ np.abs(v)))
        fd = (problem.apply(start + h, v) - problem.apply(start - h, v)) / (2 * h)
        assert np.linalg.norm(fd - dTv) <= 1e-7 * np.linalg.norm(dTv)


def test_the_seed_is_arpack_s_band_modes_polished(system, eigen):
    """The tracker's seed: ARPACK's band modes (tolerance SEED_TOL), polished by Newton, are
    ARPACK's on the full operator at tol 1e-10 and A's dense eigenvalues to 1e-8 in lambda."""
    _, lam = eigen
    m = modes(system, 8, tol=1e-10)
    seeded = ModeTracker(8, 1e-3, 200.0)(160.0, system)
    lam_arpack = np.exp(m.s[m.band(1e-3, 200.0)] * system.dt)
    assert np.allclose(np.exp(seeded.s * system.dt), lam_arpack, rtol=1e-8, atol=0)
    assert seeded.vectors.shape == (system.n_states, seeded.s.size)
    for s in seeded.s:
        lam_k = np.exp(s * system.dt)
        assert np.min(np.abs(lam - lam_k)) <= 1e-8 * abs(lam_k), s


def test_tracked_flutter_search_equals_arpack(case):
    """Same V_f and omega_f as ARPACK at every speed (1e-4 requested; measured ~1e-13), ARPACK run
    only for the seed and the check at V_f; every tracked eigenvalue is one of A's (dense, 1e-8)."""
    at = undeformed_model_at(case, RHO, ALPHA)
    ref = flutter_search(at, SPEEDS, omega_max=200.0, xtol=1e-3)
    r = flutter_search(at, SPEEDS, omega_max=200.0, xtol=1e-3, method="track")
    assert 150.0 < ref.V_f < 175.0
    assert np.isclose(r.V_f, ref.V_f, rtol=1e-4, atol=0) and np.isclose(r.omega_f, ref.omega_f, rtol=1e-4, atol=0)
    assert r.arpack == [SPEEDS[0], r.V_f]
    assert r.speeds == SPEEDS and len(r.modes) == len(SPEEDS)
    for V, m in zip(r.speeds, r.modes):
        system = at(V)
        lam = np.linalg.eigvals(system.dense())
        for s in m.s:
            lam_k = np.exp(s * system.dt)
            assert np.min(np.abs(lam - lam_k)) <= 1e-8 * abs(lam_k), (V, s)


def test_a_missed_critical_mode_falls_back_to_arpack(case, monkeypatch):
    """A seed of the bending mode only: the tracked growth never crosses zero, ARPACK at the last
    speed finds the unstable torsion mode, and the search is redone with ARPACK at every speed."""
    arpack = tracking.modes

    def bending_only(system, k, **kwargs):
        m = arpack(system, k, **kwargs)
        keep = m.omega < 60.0
        return type(m)(m.s[keep], m.vectors[:, keep])

    monkeypatch.setattr(tracking, "modes", bending_only)
    at = undeformed_model_at(case, RHO, ALPHA)
    r = flutter_search(at, SPEEDS, omega_max=200.0, xtol=1e-2, method="track")
    ref = flutter_search(at, SPEEDS, omega_max=200.0, xtol=1e-2)
    assert np.isclose(r.V_f, ref.V_f, rtol=1e-10, atol=0)
    assert r.arpack[:len(SPEEDS)] == SPEEDS and len(r.arpack) == len(ref.arpack)


def test_bad_input_is_refused(system):
    at = lambda V: system  # noqa: E731
    with pytest.raises(ValueError, match="method: expected one of"):
        flutter_search(at, SPEEDS, method="dense")
    with pytest.raises(ValueError, match="mac_min"):
        ModeTracker(mac_min=0.0)
    with pytest.raises(ValueError, match="k: expected an integer"):
        ModeTracker(k=0)
    with pytest.raises(ValueError, match="band"):
        ModeTracker(omega_min=10.0, omega_max=5.0)
    problem = ReducedProblem(system)
    with pytest.raises(ValueError, match="v: expected a finite, non-zero vector"):
        problem.newton(1.0, np.zeros(problem.n))
    with pytest.raises(ValueError, match="v: expected"):
        problem.newton(1.0, np.ones(problem.n + 1))
    with pytest.raises(ValueError, match="lam: expected"):
        problem.newton(0.0, np.ones(problem.n))
    with pytest.raises(ValueError, match="x: expected a state vector"):
        problem.reduce(np.ones(3))
    B_b, B_w = system.aero.B_b, system.aero.B_w.tolil()
    B_w[-1, -1] = 1.0                                       # the last row kept: not a delay line
    with pytest.raises(ValueError, match="not a delay line"):
        delay_line(B_b, B_w)
    with pytest.raises(ValueError, match="differ in length"):
        delay_line(B_b, _one_line_longer(system))


def _one_line_longer(system):
    """B_w with the last panel of line 1 fed by the last panel of line 0 (line 0 one longer)."""
    _, rows = delay_line(system.aero.B_b, system.aero.B_w)
    B_w = system.aero.B_w.tolil()
    B_w[rows[-1, 1], rows[-2, 1]] = 0.0
    B_w[rows[-1, 1], rows[-1, 0]] = 1.0
    B_w = B_w.tocsr()
    B_w.eliminate_zeros()
    return B_w


def test_flutter_method_key_is_validated(tmp_path):
    case = tmp_path / "bad.toml"
    case.write_text(f'[case]\nbase = "{(ROOT / "cases" / "goland.toml").as_posix()}"\n[study]\nrun = ["flutter"]\n'
                    'flutter = { speeds = [100.0, 150.0], method = "dense" }\n')
    with pytest.raises(CaseError, match="study.flutter.method"):
        load_case(case)
    case.write_text(f'[case]\nbase = "{(ROOT / "cases" / "goland.toml").as_posix()}"\n[study]\nrun = ["flutter"]\n'
                    'flutter = { speeds = [100.0, 150.0], method = "track" }\n')
    assert load_case(case).study.flutter.method == "track"


def test_free_flying_aircraft_with_several_surfaces(tmp_path):
    """The coarse free-flying HALE (three lattices: wing, tail, fin; rigid-body states, the attitude
    wind; 455 states, T of 278): Newton from ARPACK's modes reaches A's dense eigenvalues."""
    from sharpfmu.master.analyses.linear.aircraft import aircraft_model, undeformed_reference
    path = tmp_path / "coarse_hale.toml"
    path.write_text(COARSE_HALE)
    case = load_case(path)
    system = aircraft_model(case, undeformed_reference(case, 25.0, 0.3), 0.02)
    lam = np.linalg.eigvals(system.dense())
    problem = ReducedProblem(system)
    assert problem.n < system.n_states
    m = modes(system, 8, vectors=True, which="LM")
    for s, x in zip(m.s, m.vectors.T):
        lam_0 = np.exp(s * system.dt)
        found = problem.newton(lam_0 * (1 + 1e-4), problem.reduce(x))
        assert found is not None and np.min(np.abs(lam - found[0])) <= 1e-8 * abs(found[0]), s


