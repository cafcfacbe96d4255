"""Linearised structure + rigid body as a discrete-time state space (src/sharpfmu/beam/linear.py):
eigenvalues against the modal frequencies through the Newmark map, rigid-body modes, the
linear response against the nonlinear Newmark march, the gravity/attitude coupling."""
import copy
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse.linalg as spla

from sharpfmu.beam.assembly import BeamSystem
from sharpfmu.beam.dynamic import NewmarkSettings
from sharpfmu.beam.linear import LinearBeam, frequency_and_damping, to_continuous, to_discrete
from sharpfmu.beam.loads import BeamLoads
from sharpfmu.beam.modal import modal_analysis
from sharpfmu.beam.solver import BeamSolver
from sharpfmu.beam.state import BeamState
from sharpfmu.beam.static import NewtonSettings
from sharpfmu.common.rotations import crv_tangent, crv_to_rotation, quat_multiply
from sharpfmu.master.case import load_case

CASES = Path(__file__).resolve().parents[2] / "cases"
TIGHT = NewtonSettings(tol=1e-10, max_iter=30)


def _trapezoidal(omega, dt):
    """Frequency the trapezoidal rule (Newmark gamma = 1/2, beta = 1/4) gives an undamped
    oscillator of frequency omega: lambda = exp(+-i omega_d dt), omega_d = (2/dt) atan(omega dt/2)
    (Hughes, The Finite Element Method, 1987, Sec. 9.3: period elongation of the average
    acceleration method)."""
    return 2 / dt * np.arctan(omega * dt / 2)


def _oscillation_frequencies(s, k):
    """The k lowest positive imaginary parts of continuous eigenvalues s."""
    return np.sort(s.imag[s.imag > 0])[:k]


def test_cantilever_eigenvalues_are_the_trapezoidal_map_of_the_modes():
    """Clamped cantilever of cases/cantilever.toml, alpha = 0: every discrete eigenvalue has
    |lambda| = 1 (the trapezoidal rule conserves energy) and s = ln(lambda)/dt has the
    frequencies (2/dt) atan(omega dt/2) of the modal frequencies omega (modal.py); dt is chosen
    so that this distortion (up to 60 % here) is far above the tolerance."""
    case = load_case(CASES / "cantilever.toml")
    model = case.beam_model()
    system, ref = BeamSystem(model), BeamState.reference(model)
    dt = 0.02
    lin = LinearBeam(system, ref, BeamLoads(), dt, alpha=0.0)
    lam = lin.eigenvalues()
    assert lam.size == 2 * system.n_dof
    assert np.abs(np.abs(lam) - 1).max() < 1e-9
    omega = modal_analysis(system, ref, n_modes=12).omega
    expected = _trapezoidal(omega, dt)
    got = _oscillation_frequencies(lin.continuous_eigenvalues(), 12)
    assert np.abs(got / expected - 1).max() < 1e-8
    assert np.abs(expected / omega - 1).max() > 0.3  # the check sees the distortion


@pytest.mark.parametrize("alpha", [0.01, 0.1])
def test_newmark_damping_puts_the_eigenvalues_inside_the_unit_circle(alpha):
    """gamma = 1/2 + alpha > 1/2 dissipates every mode (Hughes 1987, Sec. 9.3): |lambda| < 1,
    damping ratio > 0, the more the higher omega dt."""
    case = load_case(CASES / "cantilever.toml")
    model = case.beam_model()
    lin = LinearBeam(BeamSystem(model), BeamState.reference(model), BeamLoads(), 0.02, alpha=alpha)
    s = lin.continuous_eigenvalues()
    assert np.abs(lin.eigenvalues()).max() < 1 - 1e-4 * alpha
    omega, zeta = frequency_and_damping(s)
    low, high = np.argmin(omega), np.argmax(omega)
    assert 0 < zeta[low] < zeta[high]


def test_continuous_map_round_trip():
    """to_discrete inverts to_continuous (s = ln(lambda)/dt, lambda = exp(s dt)); a mode of
    frequency omega and damping ratio zeta gives back omega and zeta."""
    dt, omega, zeta = 0.01, np.array([3.0, 40.0, 250.0]), np.array([0.0, 0.02, 0.3])
    s = -zeta * omega + 1j * omega * np.sqrt(1 - zeta ** 2)
    lam = to_discrete(s, dt)
    np.testing.assert_allclose(to_continuous(lam, dt), s, rtol=1e-13)
    np.testing.assert_allclose(frequency_and_damping(s), (omega, zeta), rtol=1e-12, atol=1e-15)
    with pytest.raises(ValueError, match="dt"):
        to_continuous(lam, 0.0)


def test_free_flying_frame_rigid_modes_and_elastic_frequencies():
    """Free-flying H frame of Table 1 (cases/frame_table1.toml), no gravity: the rigid-body
    motion is 3 constant velocities v_a and 3 constant rates omega_a, each with its growing
    attitude theta_a (theta_a_dot = omega_a, Eq. 28), so lambda = 1 nine times (s = 0); the
    elastic eigenvalues are the trapezoidal map of the free-free modes (modal.py on the
    unconstrained structure, whose own six rigid modes are dropped). dt = 0.03 s: distortion
    up to 14 % in these modes, while the stiff axial modes (omega dt ~ 6e3) stay well resolved
    (at dt = 0.1 s their clustered lambda ~ -1 come out with |lambda| - 1 ~ 2e-5, round-off
    amplified by the non-normal A, see docs/beam.md)."""
    case = load_case(CASES / "frame_table1.toml")
    model = case.beam_model()
    dt = 0.03
    lin = LinearBeam(BeamSystem(model, free_flight=True), BeamState.reference(model), BeamLoads(), dt)
    lam = lin.eigenvalues()
    rigid = np.abs(lam - 1) < 1e-6
    assert rigid.sum() == 9
    assert np.abs(np.abs(lam) - 1).max() < 1e-7
    free = replace(model, clamped=())
    omega = modal_analysis(BeamSystem(free), BeamState.reference(free), n_modes=16).omega[6:]
    got = _oscillation_frequencies(to_continuous(lam[~rigid], dt), omega.size)
    assert np.abs(got / _trapezoidal(omega, dt) - 1).max() < 1e-6
    assert np.abs(_trapezoidal(omega, dt) / omega - 1).max() > 1e-3


def _theta_a(quat0, quat):
    """Small rotation of frame a from quat0 to quat, in a: quat = quat0 * (1, theta_a / 2)."""
    conj = quat0 * np.array([1.0, -1.0, -1.0, -1.0])
    return 2 * quat_multiply(conj, quat)[1:]


def _march_nonlinear(solver, loads, n_steps, dt):
    """BeamSolver.step from (a copy of) the solver's state: [q, v_a, omega_a, theta_a] per step."""
    solver, quat0 = copy.deepcopy(solver), solver.state.frame.quat.copy()
    out = []
    for _ in range(n_steps):
        solver.step(dt, loads)
        f = solver.state.frame
        out.append(np.concatenate([solver.state.q.ravel(), f.v_a, f.omega_a, _theta_a(quat0, f.quat)]))
    return np.array(out)


def _march_linear(lin, u, n_steps):
    """x^{n+1} = A x^n + B u from x = 0: the increments of [q, v_a, omega_a, theta_a] per step."""
    x, out = np.zeros(lin.n_states), []
    for _ in range(n_steps):
        x = lin.step(x, u)
        inc = lin.increments(x)
        rigid = np.concatenate(inc[2:]) if len(inc) > 2 else np.zeros(9)
        out.append(np.concatenate([inc[0].ravel(), rigid]))
    return np.array(out)


def _linearisation_errors(solver, loads, du_a, dt, n_steps, epsilons):
    """Nonlinear response to the loads (1 + eps du) minus the response to the loads alone (drift
    of the reference), against the linear prediction for eps du: (max errors, max responses).
    ``du_a`` (n, 6): the load increment as nodal F_a, M_a (dead in a)."""
    lin = LinearBeam.from_solver(solver, loads, dt)
    base = _march_nonlinear(solver, loads, n_steps, dt)
    u = np.concatenate([du_a[:, :3].ravel(), du_a[:, 3:].ravel()])
    errors, sizes = [], []
    for eps in epsilons:
        nl = _march_nonlinear(solver, replace(loads, dead_a=loads.dead_a + eps * du_a), n_steps, dt) - base
        li = _march_linear(lin, eps * u, n_steps)
        errors.append(np.abs(nl - li).max())
        sizes.append(np.abs(li).max())
    return np.array(errors), np.array(sizes), li


def test_linear_response_of_a_bent_cantilever_matches_the_nonlinear_one_to_second_order(make_beam):
    """From the static equilibrium of a cantilever bent by a tip force to ~10 % of its span,
    a step increment eps of that force: the nonlinear Newmark march (BeamSolver.step) differs
    from the linear state-space march by O(eps^2) (the definition of the linearisation, Eq. 32),
    with Newmark damping alpha = 0.05 so that gamma and beta must match dynamic.py."""
    model = make_beam(L=16.0, n_elem=8, nn=2, EA=1e8, GA=1e8, J=(0.1, 0.05, 0.05))
    F = np.zeros((model.n_nodes, 6))
    F[-1, 2] = -25.0
    loads = BeamLoads(dead_a=F)
    solver = BeamSolver(model, settings=NewmarkSettings(0.05, TIGHT))
    solver.static(loads, load_steps=4, settings=TIGHT)
    assert solver.state.q[-1, 2] < -1.2  # geometrically nonlinear reference
    errors, sizes, _ = _linearisation_errors(solver, loads, F, 0.05, 50, (1e-4, 2e-4))
    assert errors[0] < 1e-3 * sizes[0]
    assert 3.5 < errors[1] / errors[0] < 4.5, errors


def _trimmed_free_beam(make_beam):
    """Free-flying beam (16 m along x_a, frame a at its mid node) under gravity, held by two
    equal lifts (dead in a) at the quarter points: a deformed equilibrium at rest, as a trim."""
    model = make_beam(L=16.0, n_elem=8, nn=2, EA=1e8, GA=1e8, EI_y=2e3, J=(0.1, 0.05, 0.05), clamped=(4,))
    g = 9.81
    F = np.zeros((model.n_nodes, 6))
    F[[2, 6], 2] = 0.75 * 16.0 * g / 2
    loads = BeamLoads(dead_a=F, gravity_G=np.array([0.0, 0.0, -g]))
    clamped = BeamSolver(model)
    clamped.static(loads, load_steps=2, settings=TIGHT)
    solver = BeamSolver(model, free_flight=True, settings=NewmarkSettings(0.0, TIGHT))
    solver.state.q = clamped.state.q.copy()
    solver.start(loads)
    return solver, loads


@pytest.mark.slow
def test_free_flight_linear_response_matches_the_nonlinear_one_to_second_order(make_beam):
    """Trimmed free-flying beam, a step increment eps of a tip force: the beam climbs and
    pitches, and its attitude tilts gravity in a (the K_theta column of the stiffness, through
    which v_a,x grows); nonlinear minus linear response is O(eps^2) over 50 steps."""
    solver, loads = _trimmed_free_beam(make_beam)
    assert np.abs(solver.state.qdd).max() < 1e-6 * 9.81 and np.abs(solver.state.frame.v_a_dot).max() < 1e-6 * 9.81
    dF = np.zeros_like(loads.dead_a)
    dF[-1, 2] = 10.0
    errors, sizes, li = _linearisation_errors(solver, loads, dF, 0.02, 50, (1e-4, 2e-4))
    assert errors[0] < 1e-3 * sizes[0]
    assert 3.5 < errors[1] / errors[0] < 4.5, errors
    # the climb and pitch are far above the error; with K_theta zeroed the linear march would
    # differ from the nonlinear one by 8.7e-5 (measured), 1.7e4 times the error at eps = 2e-4
    n = 6 * solver.model.n_nodes
    assert np.abs(li[:, n + 2]).max() > 1e4 * errors[1] and np.abs(li[:, n + 7]).max() > 1e3 * errors[1]


def test_attitude_perturbation_tilts_gravity_as_the_nonlinear_model(make_beam):
    """Trimmed free-flying beam turned by a small theta_a: gravity turns in a, g_a = g_a0 + g_a0 x
    theta_a (Eq. 29), a uniform body-force change that accelerates every particle alike. The
    linear accelerations a = -M^-1 K_theta theta_a are exactly that (dv_a_dot = g_a0 x theta_a,
    no elastic or angular acceleration), and the nonlinear ones (NewmarkIntegrator's consistent
    accelerations at the turned quaternion) agree to first order: error O(theta^2)."""
    solver, loads = _trimmed_free_beam(make_beam)
    lin = LinearBeam.from_solver(solver, loads, 0.02)
    g_a0 = np.array([0.0, 0.0, -9.81])
    n_el = lin.slices["eta"].stop
    errors = []
    for scale in (1e-3, 2e-3):
        theta = scale * np.array([0.3, 1.0, -0.5])
        a_lin = -spla.splu(lin.M.tocsc()).solve(lin.K_theta @ theta)
        np.testing.assert_allclose(a_lin[n_el:n_el + 3], np.cross(g_a0, theta), rtol=1e-9, atol=1e-12 * scale)
        assert np.abs(a_lin[:n_el]).max() < 1e-9 * scale and np.abs(a_lin[n_el + 3:]).max() < 1e-9 * scale
        turned = copy.deepcopy(solver)
        turned.state.frame.quat = quat_multiply(solver.state.frame.quat, np.r_[1.0, 0.5 * theta])
        turned.state.frame.quat /= np.linalg.norm(turned.state.frame.quat)
        turned.start(loads)
        st0, st = solver.state, turned.state
        a_nl = lin.system.pack(st.qdd - st0.qdd, np.r_[st.frame.v_a_dot - st0.frame.v_a_dot,
                                                       st.frame.omega_a_dot - st0.frame.omega_a_dot])
        errors.append(np.abs(a_nl - a_lin).max())
        assert errors[-1] < 1e-2 * np.abs(a_lin).max()
    assert 3.5 < errors[1] / errors[0] < 4.5, errors


def test_moment_input_enters_through_the_tangent_operator(make_beam):
    """A nodal moment M_a (dead in a) does virtual work on dphi_a = C^{aB} T dPsi (Eq. 23 with
    dPhi_B = T dPsi), so its generalised force on the CRV row is T^T C^{Ba} M_a; a force F_a
    acts on the R_a row as itself. Checked at the tip of the bent cantilever."""
    model = make_beam(L=16.0, n_elem=8, nn=2, EA=1e8, GA=1e8, J=(0.1, 0.05, 0.05))
    F = np.zeros((model.n_nodes, 6))
    F[-1, 2], F[-1, 3] = -25.0, 5.0
    solver = BeamSolver(model)
    solver.static(BeamLoads(dead_a=F), load_steps=4, settings=TIGHT)
    lin = LinearBeam.from_solver(solver, BeamLoads(dead_a=F), 0.01)
    n, tip = model.n_nodes, model.n_nodes - 1
    Psi = solver.state.q[tip, 3:]
    rows = slice(6 * (tip - 1), 6 * tip)   # the tip's free DOFs (node 0 is clamped)
    col_F, col_M = 3 * tip, 3 * n + 3 * tip
    np.testing.assert_allclose(lin.B_u[rows, col_F:col_F + 3], np.vstack([np.eye(3), np.zeros((3, 3))]), atol=1e-12)
    expected = crv_tangent(Psi).T @ crv_to_rotation(Psi).T
    assert np.abs(Psi).max() > 0.1
    np.testing.assert_allclose(lin.B_u[rows, col_M:col_M + 3], np.vstack([np.zeros((3, 3)), expected]), atol=1e-12)
    assert lin.input_names[col_M] == f"M_a[{n},1]"


def test_bad_input_is_refused(make_beam):
    model = make_beam(n_elem=4)
    system, ref = BeamSystem(model), BeamState.reference(model)
    with pytest.raises(ValueError, match="dt"):
        LinearBeam(system, ref, BeamLoads(), 0.0)
    with pytest.raises(ValueError, match="dt"):
        LinearBeam(system, ref, BeamLoads(), float("nan"))
    with pytest.raises(ValueError, match="alpha"):
        LinearBeam(system, ref, BeamLoads(), 0.01, alpha=0.6)
    bad = ref.copy()
    bad.q[1, 2] = np.nan
    with pytest.raises(ValueError, match="state.q"):
        LinearBeam(system, bad, BeamLoads(), 0.01)
    bad = ref.copy()
    bad.qd = np.zeros((3, 6))
    with pytest.raises(ValueError, match="state.qd"):
        LinearBeam(system, bad, BeamLoads(), 0.01)
    with pytest.raises(ValueError, match="dead_a"):
        LinearBeam(system, ref, BeamLoads(dead_a=np.zeros((2, 6))), 0.01)
    lin = LinearBeam(system, ref, BeamLoads(), 0.01)
    with pytest.raises(ValueError, match="u"):
        lin.step(np.zeros(lin.n_states), np.zeros(3))
    with pytest.raises(ValueError, match="x"):
        lin.increments(np.zeros(lin.n_states + 1))
    spinning = BeamState.reference(replace(model, clamped=(0,)))
    spinning.frame.omega_a = np.array([0.0, 0.0, 1.0])
    with pytest.raises(ValueError, match="omega_a"):
        LinearBeam(BeamSystem(model, free_flight=True), spinning, BeamLoads(), 0.01)
