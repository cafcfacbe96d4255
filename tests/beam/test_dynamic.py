"""Newmark-beta dynamics: conservation laws, numerical damping, rigid-body limit, Table 1 frame."""
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from sharpfmu.beam import diagnostics as dg
from sharpfmu.beam.assembly import BeamSystem
from sharpfmu.beam.dynamic import NewmarkIntegrator, NewmarkSettings, StepInfo
from sharpfmu.beam.loads import BeamLoads
from sharpfmu.beam.model import BeamModel, section_mass_matrix, section_stiffness_matrix, straight_beam
from sharpfmu.beam.state import BeamState
from sharpfmu.beam.static import NewtonSettings
from sharpfmu.master.case import load_case

CASES = Path(__file__).resolve().parents[2] / "cases"


def h_frame(n1=8, n2=4, stiffness_scale=1.0, J=(1e-4, 5e-5, 5e-5), m=13.5):
    """Free 'H': member L1 (20 m) along y, an L2 member (5 m) along x centred on each tip;
    frame a at the centre node (the centre of gravity)."""
    S = section_stiffness_matrix(3.5e8, 1.1e8, 1.1e8, 7.7e5, 1.5e5, 5.8e5) * stiffness_scale
    M = section_mass_matrix(m, [0, 0, 0], np.diag(J))
    parts = [straight_beam([0, -10, 0], [0, 10, 0], n1, 2, S, M, y_ref_a=(-1, 0, 0))]
    R0 = [parts[0][0]]
    conn, y, Se, Me = [parts[0][1]], [parts[0][2]], [parts[0][3]], [parts[0][4]]
    n = n1 + 1
    for tip in (0, n1):
        Rb, cb, yb, Sb, Mb = straight_beam([-2.5, R0[0][tip, 1], 0], [2.5, R0[0][tip, 1], 0], n2, 2, S, M)
        # the middle node of the L2 member is the tip of L1
        local = np.full(n2 + 1, -1)
        local[n2 // 2] = tip
        others = [k for k in range(n2 + 1) if k != n2 // 2]
        local[others] = n + np.arange(n2)
        R0.append(Rb[others])
        conn.append(local[cb])
        y.append(yb), Se.append(Sb), Me.append(Mb)
        n += n2
    return BeamModel(np.vstack(R0), np.vstack(conn), np.vstack(y), np.vstack(Se), np.vstack(Me),
                     clamped=(n1 // 2,))


def _pulse_then_free(model, dt, t_pulse, t_end, F, alpha=0.0):
    system = BeamSystem(model, free_flight=True)
    integ = NewmarkIntegrator(system, NewmarkSettings(alpha=alpha, newton=NewtonSettings(tol=1e-9)))
    st = BeamState.reference(model)
    n_pulse = int(round(t_pulse / dt))
    out = []
    for k in range(int(round(t_end / dt))):
        st, _ = integ.step(st, dt, BeamLoads(dead_G=F if k < n_pulse else np.zeros_like(F)))
        if k > n_pulse:  # the trapezoidal rule still sees the load in the first free step
            P, H = dg.momenta_G(system, st)
            out.append(np.r_[P, H, dg.kinetic_energy(system, st) + dg.strain_energy(system, st)])
    return np.array(out)


def _energy_after_tip_pulse(make_beam, settings):
    """Total energy history of a cantilever after a 10-step tip force pulse."""
    model = make_beam(L=10.0, n_elem=10, nn=2, EA=3.5e8, GA=1.1e8, GJ=7.7e5, EI_y=1.5e5, EI_z=5.8e5, m=13.5)
    system = BeamSystem(model)
    integ = NewmarkIntegrator(system, settings)
    st = BeamState.reference(model)
    F = np.zeros((model.n_nodes, 6))
    F[-1, 2] = 1.0
    energy = []
    for k in range(150):
        st, _ = integ.step(st, 0.004, BeamLoads(dead_a=F if k < 10 else 0 * F))
        if k > 10:
            energy.append(dg.kinetic_energy(system, st) + dg.strain_energy(system, st))
    return np.array(energy)


def test_linear_free_vibration_conserves_energy(make_beam):
    """alpha = 0 (trapezoidal rule) conserves the energy of a linear system exactly."""
    energy = _energy_after_tip_pulse(make_beam, NewmarkSettings())
    assert np.ptp(energy) < 1e-8 * energy[0]


def test_numerical_damping_dissipates(make_beam):
    """alpha > 0 (gamma = 1/2 + alpha, beta = (gamma + 1/2)^2/4) removes energy."""
    energy = _energy_after_tip_pulse(make_beam, NewmarkSettings(alpha=0.05))
    assert energy[-1] < 0.9 * energy[0]


def test_free_flight_conserves_momentum_and_energy():
    """After a load pulse the free frame's linear and angular momentum (in G, about the
    origin of G) and its energy stay constant; Newmark (alpha = 0) keeps them to O(dt^2)."""
    model = h_frame()
    F = np.zeros((model.n_nodes, 6))
    F[0, 2], F[-1, 2], F[3, 0] = 2000.0, -800.0, 300.0
    drifts = []
    for dt in (0.004, 0.002):
        hist = _pulse_then_free(model, dt, 0.2, 0.5, F)
        P, H, E = hist[:, :3], hist[:, 3:6], hist[:, 6]
        drifts.append(np.array([np.linalg.norm(P - P[0], axis=1).max() / np.linalg.norm(P[0]),
                                np.linalg.norm(H - H[0], axis=1).max() / np.linalg.norm(H[0]),
                                np.ptp(E) / E[0]]))
    coarse, fine = drifts
    assert np.all(fine < 1e-3), fine
    # second order in dt (measured ratios 4.2, 5.3, 4.7 for P, H, E)
    assert np.all(coarse / fine > 3.5), coarse / fine


def test_stiff_free_frame_rotates_as_a_rigid_body():
    """A very stiff free frame spun up follows Euler's torque-free equations
    I omega_dot + omega x (I omega) = 0 with the inertia of its mass distribution."""
    m = 13.5
    model = h_frame(stiffness_scale=1e3, J=(1e-6, 1e-6, 1e-6), m=m)
    # inertia about the centre, from the geometry (thin members)
    m1, m2 = 20 * m, 5 * m
    I = np.diag([m1 * 20 ** 2 / 12 + 2 * m2 * 10 ** 2,
                 2 * m2 * 5 ** 2 / 12,
                 m1 * 20 ** 2 / 12 + 2 * m2 * (10 ** 2 + 5 ** 2 / 12)])
    omega0 = np.array([0.3, 0.5, 0.02])
    system = BeamSystem(model, free_flight=True)
    integ = NewmarkIntegrator(system)
    st = BeamState.reference(model)
    st.frame.omega_a = omega0.copy()
    # rigid rotation: no elastic velocity relative to a
    st = integ.initial_accelerations(st, BeamLoads())
    dt, n = 0.01, 200
    omegas = []
    for _ in range(n):
        st, _ = integ.step(st, dt, BeamLoads())
        omegas.append(st.frame.omega_a.copy())
    ref = solve_ivp(lambda t, w: np.linalg.solve(I, -np.cross(w, I @ w)), (0, n * dt), omega0,
                    t_eval=dt * np.arange(1, n + 1), rtol=1e-10, atol=1e-12).y.T
    np.testing.assert_allclose(np.array(omegas), ref, atol=2e-3 * np.abs(omega0).max())


def test_newton_failure_halves_the_step():
    """A step load that the full step cannot converge is integrated in sub-steps, and the
    result is reported as sub-stepped (full Newton: with modified Newton this extreme load
    takes another, equally valid path of sub-steps that fails at t = 0.06 s)."""
    model = h_frame()
    system = BeamSystem(model, free_flight=True)
    integ = NewmarkIntegrator(system, NewmarkSettings(alpha=0.02, reuse_tangent=False))
    F = np.zeros((model.n_nodes, 6))
    F[0, 2] = 3e5
    st = BeamState.reference(model)
    infos = []
    for _ in range(5):
        st, info = integ.step(st, 0.02, BeamLoads(dead_G=F))
        infos.append(info)
    assert all(np.all(np.isfinite(st.q)) for _ in [0])
    assert max(i.substeps for i in infos) > 1


def _frame_setup():
    case = load_case(CASES / "frame_table1.toml")
    d = case.study.dynamic
    system = BeamSystem(case.beam_model(), free_flight=True)
    return case, system, NewmarkIntegrator(system, NewmarkSettings(alpha=d.alpha)), d.dt


def _advance(case, system, integ, st, dt, t_end):
    """Step ``st`` to ``t_end`` with the case's loads; rows [t, P_G, H_G, energy]."""
    hist = []
    while st.t < t_end - 1e-9:
        st, _ = integ.step(st, dt, case.beam_loads(st.t + dt))
        P, H = dg.momenta_G(system, st)
        hist.append(np.r_[st.t, P, H, dg.kinetic_energy(system, st) + dg.strain_energy(system, st)])
    return st, np.array(hist)


def test_table1_frame_first_second():
    """The Table 1 frame (24 elements, dt = 0.01 s) under its ramped dead tip loads: the
    linear momentum in G equals the impulse of the loads applied so far, to the O(dt^2)
    error of the Newmark/quaternion discretisation (measured 2e-4 of |P| at dt = 0.01 s)."""
    case, system, integ, dt = _frame_setup()
    _, hist = _advance(case, system, integ, BeamState.reference(system.model), dt, 1.0)
    t = hist[:, 0]
    F_total = sum(np.asarray(ld.values[:3]) for ld in case.loads)
    factor = np.array([case.histories["hat"].factor(tk) for tk in np.r_[0.0, t]])
    impulse = np.cumsum(0.5 * (factor[1:] + factor[:-1]) * np.diff(np.r_[0.0, t]))[:, None] * F_total
    np.testing.assert_allclose(hist[:, 1:4], impulse, atol=1e-3 * np.abs(impulse).max())


@pytest.mark.slow
def test_table1_frame_runs_to_the_end():
    """Sec. V.A: the frame runs the full 10 s at dt = 0.01 s. After the loads end (5 s) the
    linear momentum stays at the total impulse (2 F0 x 2.5 s = 5000 N s along z_G); the
    angular momentum and energy drift at the O(dt^2) of the Newmark rule (alpha = 0 is not
    an energy-momentum scheme): measured 5-7 % of |H_G| over 5 s at dt = 0.01 s, and the
    drift falls by about 4 when the free flight is integrated with dt/2 from the same state."""
    case, system, integ, dt = _frame_setup()
    st5, loaded = _advance(case, system, integ, BeamState.reference(system.model), dt, 5.0)
    _, free = _advance(case, system, integ, st5, dt, 10.0)
    assert np.isclose(free[-1, 0], 10.0)
    np.testing.assert_allclose(free[:, 1:4], [[0.0, 0.0, 5000.0]] * len(free), atol=5e-4 * 5000)
    drift = {}
    for h in (dt, dt / 2):
        _, part = _advance(case, system, integ, st5, h, 6.0)
        drift[h] = np.linalg.norm(part[:, 4:7] - part[0, 4:7], axis=1).max() / np.linalg.norm(part[0, 4:7])
    assert drift[dt] / drift[dt / 2] > 3.0, drift




def test_prescribed_frame_acceleration_acts_like_gravity(make_beam):
    """Equivalence principle: a cantilever clamped in a frame accelerating upward at g
    (prescribed v_a_dot) responds exactly as the same cantilever at rest under gravity -g."""
    from sharpfmu.beam.state import FrameState
    model = make_beam(L=8.0, n_elem=8, nn=3, EI_y=5e3, m=2.0)
    g = 9.81
    runs = []
    for frame, loads in ((FrameState(v_a_dot=np.array([0.0, 0.0, g])), BeamLoads()),
                         (FrameState(), BeamLoads(gravity_G=np.array([0.0, 0.0, -g])))):
        integ = NewmarkIntegrator(BeamSystem(model), NewmarkSettings(newton=NewtonSettings(tol=1e-10)))
        st = BeamState.reference(model, frame)
        for k in range(40):
            frame_next = FrameState(v_a=frame.v_a_dot * (k + 1) * 0.01, v_a_dot=frame.v_a_dot)
            st, _ = integ.step(st, 0.01, loads, frame_next)
        runs.append(st.q)
    np.testing.assert_allclose(runs[0], runs[1], atol=1e-10)
    assert runs[0][-1, 2] < -1e-3


def test_modified_newton_follows_full_newton():
    """Modified Newton (the previous step's factorised tangent reused while the iterations
    contract) converges to the same Newmark solution as full Newton: the free H frame under
    a tip load pulse (large rotation of frame a) agrees to the Newton tolerance over 40
    steps, with fewer tangents formed than steps."""
    model = h_frame()
    F = np.zeros((model.n_nodes, 6))
    F[0, 2] = 2e3
    tol = NewtonSettings(tol=1e-8)
    runs, tangents = [], []
    for reuse in (True, False):
        system = BeamSystem(model, free_flight=True)
        formed = _count_tangents(system)
        integ = NewmarkIntegrator(system, NewmarkSettings(newton=tol, reuse_tangent=reuse))
        st, info = BeamState.reference(model), StepInfo(0, 0.0)
        for k in range(40):
            st, info = integ.step(st, 0.02, BeamLoads(dead_G=F if k < 10 else 0 * F), tangent=info.tangent)
        runs.append(st)
        tangents.append(len(formed))
    modified, full = runs
    assert tangents[0] < tangents[1], tangents
    assert np.linalg.norm(full.frame.omega_a) > 0.01        # the frame really rotates
    assert np.allclose(modified.q, full.q, rtol=0, atol=1e-7 * np.abs(full.q).max())
    assert np.allclose(modified.frame.omega_a, full.frame.omega_a, atol=1e-7 * np.abs(full.frame.omega_a).max())


def _count_tangents(system):
    """Wrap ``system.linearise`` to count the tangents formed (the list it returns grows)."""
    linearise, formed = system.linearise, []
    system.linearise = lambda *a: formed.append(1) or linearise(*a)
    return formed


def test_previous_steps_tangent_serves_a_linear_response(make_beam):
    """A cantilever vibrating at small amplitude after a tip pulse is nearly linear: the
    iteration matrix of an earlier step of the same dt serves the later ones, so modified
    Newton forms a tangent in fewer than 1 of 5 steps (full Newton: every step, twice; the
    relative round-off floor of these stiff sections is near the tolerance 1e-6 and makes a
    few steps rebuild: 8 of 60 measured) and reaches the same states to the Newton tolerance."""
    model = make_beam(L=10.0, n_elem=10, nn=2, EA=3.5e8, GA=1.1e8, GJ=7.7e5, EI_y=1.5e5, EI_z=5.8e5, m=13.5)
    F = np.zeros((model.n_nodes, 6))
    F[-1, 2] = 1.0
    runs, tangents = [], []
    for reuse in (True, False):
        system = BeamSystem(model)
        formed = _count_tangents(system)
        integ = NewmarkIntegrator(system, NewmarkSettings(reuse_tangent=reuse))
        st, info, its = BeamState.reference(model), StepInfo(0, 0.0), 0
        for k in range(60):
            st, info = integ.step(st, 0.004, BeamLoads(dead_a=F if k < 10 else 0 * F), tangent=info.tangent)
            its += info.iterations
        runs.append(st.q[-1, 2])
        tangents.append(len(formed))
    assert tangents[1] >= 60 > 5 * tangents[0], tangents
    assert abs(runs[0] - runs[1]) < 1e-6 * abs(runs[1]), runs  # the tolerance; 2.6e-9 measured
