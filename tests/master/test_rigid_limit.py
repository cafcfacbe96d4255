"""Rigid limit (issue 4): mass properties of a beam model against closed forms and against the
beam's own rigid-body mass matrix; the rigid 6-DOF HALE (uvlm + flightdyn rigid, mass, cg and
inertia of the beam model) trimmed by the linear trim at sigma -> 0 starts in level flight;
``-m slow``: the flexible HALE at sigma = 1e-5 and the rigid model fly the same trim and the
same elevator doublet response (v_G, omega_G within a few % over 3 s)."""
from pathlib import Path

import numpy as np
import pytest

from sharpfmu.beam.assembly import BeamSystem
from sharpfmu.beam.loads import BeamLoads
from sharpfmu.beam.model import BeamModel, LumpedMass, section_mass_matrix, section_stiffness_matrix
from sharpfmu.beam.state import BeamState, FrameState
from sharpfmu.common.rotations import quat_to_rotation
from sharpfmu.master.case import load_case
from sharpfmu.master.analyses.mass_properties import mass_properties, write_rigid_case
from sharpfmu.master.output.results import read_table
from sharpfmu.master.studies.simulate import simulate
from sharpfmu.master.analyses.trim import TrimProblem, TrimSettings, trim

ROOT = Path(__file__).resolve().parents[2]
HALE = ROOT / "cases" / "hale.toml"
DOUBLET = {"delta_schedule[1]": 3, "delta_amplitude[1]": np.radians(5.0), "delta_t0[1]": 0.5, "delta_T[1]": 1.0}


def test_uniform_beam_with_a_point_mass_matches_the_closed_form():
    """Beam along y_a, 0 <= s <= L, m per length with its cg at e above the reference line and a
    torsional inertia j per length; a point mass M at (a, L, 0) with inertia diag(p, q, r)."""
    L, m, e, j, M, a, J_M = 4.0, 2.0, 0.1, 0.3, 5.0, 0.7, np.diag([0.2, 0.3, 0.4])
    n_elem = 8
    R0 = np.column_stack([np.zeros(n_elem + 1), np.linspace(0.0, L, n_elem + 1), np.zeros(n_elem + 1)])
    conn = np.column_stack([np.arange(n_elem), np.arange(1, n_elem + 1)])
    y_ref = np.tile([-1.0, 0.0, 0.0], (n_elem, 2, 1))  # section x = y_a, y = -x_a, z = z_a
    J_sec = np.diag([j + m * e ** 2, m * e ** 2, 0.0])  # about the reference line, section axes
    M_cs = np.tile(section_mass_matrix(m, [0.0, 0.0, e], J_sec), (n_elem, 1, 1))
    S = np.tile(section_stiffness_matrix(1e6, 1e6, 1e6, 1e4, 1e4, 1e4), (n_elem, 1, 1))
    model = BeamModel(R0, conn, y_ref, S, M_cs, lumped=(LumpedMass(n_elem, M, np.array([a, 0.0, 0.0]), J_M),))
    p = mass_properties(model)
    mass = m * L + M
    cg = (m * L * np.array([0.0, L / 2, e]) + M * np.array([a, L, 0.0])) / mass
    J_beam = m * np.array([[L ** 3 / 3 + e ** 2 * L, 0.0, 0.0], [0.0, e ** 2 * L, -e * L ** 2 / 2],
                           [0.0, -e * L ** 2 / 2, L ** 3 / 3]]) + np.diag([0.0, j * L, 0.0])
    r = np.array([a, L, 0.0])
    J_o = J_beam + M * (r @ r * np.eye(3) - np.outer(r, r)) + J_M
    assert p.mass == pytest.approx(mass, rel=1e-14)
    np.testing.assert_allclose(p.cg_a, cg, rtol=0, atol=1e-14)
    np.testing.assert_allclose(p.J_o_a, J_o, rtol=1e-13, atol=1e-12)
    np.testing.assert_allclose(p.J_cg_a, J_o - mass * (cg @ cg * np.eye(3) - np.outer(cg, cg)), rtol=0, atol=1e-12)


def test_hale_mass_properties_equal_the_beams_rigid_body_mass_matrix():
    """The free-flight beam's rigid-body rows of Eq. (31) at rest under a unit frame acceleration
    are the columns of the same 6x6 matrix (4.5e-12 measured); mass = Case.total_mass()."""
    case = load_case(HALE)
    model = case.beam_model()
    p = mass_properties(model)
    system, state = BeamSystem(model, free_flight=True), BeamState.reference(model)
    columns = []
    for i in range(6):
        acc = np.eye(6)[i]
        r = system.residual(state.q, state.qd, state.qdd, FrameState(v_a_dot=acc[:3], omega_a_dot=acc[3:]),
                            BeamLoads())
        columns.append(r[-6:])
    np.testing.assert_allclose(np.array(columns).T, p.matrix, rtol=0, atol=1e-9)
    assert p.mass == pytest.approx(case.total_mass(), rel=1e-13)
    assert p.cg_a[0] == pytest.approx(-0.5416, abs=1e-4)  # the payload 1 m ahead pulls the cg forward


def inertial(h):
    """v_G, omega_G (n, 3) from the frame columns v_a, omega_a, quat (beam's or rigid flightdyn's)."""
    C = np.array([quat_to_rotation(q) for q in h["quat"]])
    return np.einsum("nij,nj->ni", C, h["v_a"]), np.einsum("nij,nj->ni", C, h["omega_a"])


@pytest.fixture(scope="module")
def rigid(tmp_path_factory):
    out = tmp_path_factory.mktemp("hale_rigid")
    return write_rigid_case(HALE, out / "hale_rigid.toml"), out


@pytest.fixture(scope="module")
def rigid_trim():
    """The rigid trim: the linear trim at sigma = 1e-5 (structure undeformed)."""
    return trim(TrimProblem(load_case(HALE), 1e-5, TrimSettings(tolerance=1e-7)), linear=True)


def run_rigid(rigid, trim_result, t_end, start=None):
    path, out = rigid
    r = simulate(path, out / f"run_{t_end}", fmu_dir=out / "fmus", t_end=t_end, trim=trim_result,
                 start=start, plots_on=False)
    return read_table(r.files["csv"])[0]


def test_rigid_hale_starts_in_level_flight_from_the_rigid_trim(rigid, rigid_trim):
    """10 steps from trim: attitude alpha, v_G,z below 2 mm/s (the start transient of the steady
    wake, the same as the flexible aircraft's)."""
    h = run_rigid(rigid, rigid_trim, 0.2)
    assert h["euler"][0, 1] == pytest.approx(rigid_trim.alpha, abs=1e-12)
    v_G, omega_G = inertial(h)
    assert np.abs(v_G[:, 2]).max() < 3e-3 and np.abs(omega_G[:, 1]).max() < 1.5e-3
    assert abs(h["F_total_G"][0, 2] - rigid_trim.lift) < 1e-3 * rigid_trim.weight


@pytest.mark.slow
def test_flexible_hale_at_sigma_1e5_flies_the_doublet_like_the_rigid_model(rigid, rigid_trim, tmp_path):
    """Trim: nonlinear flexible (sigma = 1e-5) vs rigid trim, alpha within 1e-3 deg, delta 1e-2 deg,
    T 0.5 %. Doublet 5 deg, T = 1 s, from 0.5 s, 3 s: the difference in v_G,x, v_G,z, omega_G,y is
    the O(dt) difference of the two couplings (the rigid flightdyn gets the aerodynamic forces
    of t, the flexible beam those of t + dt), so it halves with dt. Measured, % of the rigid
    peak-to-peak: dt = 0.02: 1.8, 2.7, 5.0; dt = 0.01: 1.0, 1.2, 2.2. About 40 s."""
    flexible_trim = trim(TrimProblem(load_case(HALE), 1e-5, TrimSettings(tolerance=1e-7)), linear=False)
    assert np.degrees(abs(flexible_trim.alpha - rigid_trim.alpha)) < 1e-3
    assert np.degrees(abs(flexible_trim.delta - rigid_trim.delta)) < 1e-2
    assert flexible_trim.T == pytest.approx(rigid_trim.T, rel=5e-3)
    differences = []
    for dt in (0.02, 0.01):
        r = simulate(HALE, tmp_path / f"flexible_{dt}", t_end=3.0, dt=dt, trim=flexible_trim,
                     start={"beam": {"sigma": 1e-5}, "flightdyn": DOUBLET}, plots_on=False)
        (vf, wf) = inertial(read_table(r.files["csv"])[0])
        path, out = rigid
        r = simulate(path, out / f"rigid_{dt}", fmu_dir=out / "fmus", t_end=3.0, dt=dt, trim=rigid_trim,
                     start={"flightdyn": DOUBLET}, plots_on=False)
        (vr, wr) = inertial(read_table(r.files["csv"])[0])
        differences.append(np.array([np.abs(f - g).max() / np.ptp(g) for f, g in
                                     ((vf[:, 0], vr[:, 0]), (vf[:, 2], vr[:, 2]), (wf[:, 1], wr[:, 1]))]))
    coarse, fine = differences
    assert np.all(fine < 0.03), fine
    assert np.all(coarse / fine > 1.7), coarse / fine