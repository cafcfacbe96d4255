"""The flutter study of a free-flying case (sharpfmu.master.studies.flutter, Figure 10): the case keys, the
(sigma, variant) table with a failed trim, and the ParaView mode shapes moving with frame a; on
a coarse HALE (4 elements per wing side, 10 wake rows)."""
import subprocess
import sys
import xml.etree.ElementTree as ET
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from sharpfmu.beam.state import FrameState
from sharpfmu.common.rotations import quat_to_rotation
from sharpfmu.master.case import CaseError, load_case
from sharpfmu.master.analyses.linear.aircraft import aircraft_model, undeformed_reference
from sharpfmu.master.output.results import read_table
from sharpfmu.master.run import run_case
from sharpfmu.master.output.paraview import write_mode_shape
from sharpfmu.master.analyses.trim import pitch_quat
from coarse_cases import COARSE_HALE

ROOT = Path(__file__).resolve().parents[2]
# sigma = 0.3 about the undeformed aircraft: flutter at 33.8 m/s, 48.6 rad/s; no trim below 0.01 rad
STUDY = ('[study]\nrun = ["flutter"]\ntrim = { alpha_max = 0.01 }\n'
         'flutter = { speeds = [25.0, 36.0], sigma = [0.3], variants = ["undeformed", "nonlinear"], '
         'omega_min = 1.0, tolerance = 0.01, flight_mode_speed = 25.0 }\n')


@pytest.fixture(scope="module")
def coarse(tmp_path_factory):
    """The coarse HALE case file (no study) and its Case."""
    path = tmp_path_factory.mktemp("coarse") / "coarse.toml"
    path.write_text(COARSE_HALE)
    return path, load_case(path)


def _case(tmp_path, coarse, text):
    path = tmp_path / "case.toml"
    path.write_text(f'[case]\nbase = "{coarse[0].as_posix()}"\n{text}')
    return load_case(path)


def test_free_flight_defaults(tmp_path, coarse):
    s = _case(tmp_path, coarse, STUDY).study.flutter
    assert s.variants == ("undeformed", "nonlinear") and s.sigma == (0.3,) and s.flight_mode_speed == 25.0
    assert s.newmark_alpha == 0.02 and s.which == "LM"
    goland = load_case(ROOT / "cases" / "goland_flutter.toml").study.flutter
    assert goland.newmark_alpha is None and goland.which == "LR"


@pytest.mark.parametrize("keys, message", [
    ("variants = ['trimmed']", "study.flutter.variants: expected a list of distinct"),
    ("variants = []", "study.flutter.variants"),
    ("sigma = [0.3, 0.0]", "study.flutter.sigma: expected a list of distinct stiffness scales > 0"),
    ("sigma = 0.3", "study.flutter.sigma"),
    ("newmark_alpha = 0.5", "study.flutter.newmark_alpha: Newmark damping must be in"),
    ("which = 'SR'", "study.flutter.which: must be one of 'LR', 'LM'"),
    ("flight_mode_speed = -1.0", "study.flutter.flight_mode_speed: must be > 0"),
    ("reference = 'static'", "study.flutter.reference: applies to a clamped case only"),
    ("rho = 1.0", "study.flutter.rho: applies to a clamped case only"),
    ("sigmas = [0.3]", "study.flutter: unknown key 'sigmas'"),
])
def test_bad_keys_name_the_key(tmp_path, coarse, keys, message):
    with pytest.raises(CaseError, match=message):
        _case(tmp_path, coarse, f'[study.flutter]\nspeeds = [25.0, 36.0]\n{keys}\n')


def test_free_flight_keys_refused_for_a_clamped_case(tmp_path):
    path = tmp_path / "case.toml"
    path.write_text(f'[case]\nbase = "{(ROOT / "cases" / "goland.toml").as_posix()}"\n'
                    '[study.flutter]\nspeeds = [100.0, 150.0]\nvariants = ["linear"]\n')
    with pytest.raises(CaseError, match="study.flutter.variants: applies to a free-flying case only"):
        load_case(path)


def _points(vtp):
    return np.array(ET.parse(vtp).getroot().find(".//Points/DataArray").text.split(), float).reshape(-1, 3)


def _series(pvd):
    """(times, point arrays) of a .pvd series."""
    sets = list(ET.parse(pvd).getroot().iter("DataSet"))
    return [float(d.get("timestep")) for d in sets], [_points(pvd.parent / d.get("file")) for d in sets]


def test_study_table_failed_trim_and_mode_shapes(tmp_path, coarse):
    """One row per (sigma, variant); the failed trim recorded with its speed, the other point's
    flutter kept; per-speed modes, flight modes and ParaView series of the flutter mode."""
    case = _case(tmp_path, coarse, STUDY)
    result = run_case(case.path, tmp_path / "out", workers=1)
    rows, units = read_table(tmp_path / "out" / "flutter.csv")
    assert sorted(rows["variant"]) == ["nonlinear", "undeformed"] and np.all(rows["sigma"] == 0.3)
    assert units["V_f"] == "m/s" and units["variant"] is None
    und, non = (np.flatnonzero(rows["variant"] == v)[0] for v in ("undeformed", "nonlinear"))
    assert 30.0 < rows["V_f"][und] < 36.0 and 40.0 < rows["omega_f"][und] < 60.0 and rows["error"][und] == ""
    assert rows["growth_unstable"][und] > 0 and rows["z_tip_B"][und] == 0.0
    assert rows["alpha"][und] == pytest.approx(np.radians(0.01))
    assert rows["V_trim_fail"][non] == 25.0 and np.isnan(rows["V_f"][non])
    assert "TrimError at 25 m/s" in rows["error"][non] and "flight modes: TrimError" in rows["error"][non]
    modes, _ = read_table(tmp_path / "out" / "flutter_modes.csv")
    assert set(modes["variant"]) == {"undeformed"} and {25.0, 36.0} <= set(modes["V"]) and np.all(modes["omega"] >= 1)
    flight, _ = read_table(tmp_path / "out" / "flight_modes.csv")
    phugoid = np.argmin(np.abs(flight["omega"] - 0.67))  # the coarse undeformed aircraft's lightly damped pair
    assert abs(flight["omega"][phugoid] - 0.67) < 0.05 and np.all(flight["rigid"] > 0.5)
    assert (tmp_path / "out" / "paraview" / flight["file"][phugoid]).exists()
    pvd = tmp_path / "out" / "paraview" / "flutter_mode_sigma0p3_undeformed.pvd"
    times, points = _series(pvd)
    assert len(times) == 16 and all(p.shape == (case.structure.n_nodes, 3) for p in points)
    assert times[1] == pytest.approx(2 * np.pi / 16 / rows["omega_f"][und], rel=0.05)
    assert result.files["flutter_plot"].exists() and result.files["flutter_vg_plot"].exists()


@pytest.fixture(scope="module")
def undeformed(coarse):
    """The coarse HALE about the undeformed reference at 25 m/s, and a reference state pitched by
    0.1 rad and moved in G (the mode shape maps a to G by it)."""
    case = coarse[1]
    ref = undeformed_reference(case, 25.0, 0.3)
    state = replace(ref.state, frame=FrameState(quat=pitch_quat(0.1)), p_G=np.array([1.0, 2.0, 3.0]))
    return case, aircraft_model(case, ref, 0.02), state


def test_attitude_mode_is_a_rigid_rotation(tmp_path, undeformed):
    """theta_a only: every frame is the reference rotated by scale * Re(theta_a e^{i phase}) (to
    second order in the amplitude)."""
    case, system, state = undeformed
    x = np.zeros(system.n_states, complex)
    theta = np.array([0.3, 1.0, -0.2]) + 1j * np.array([0.0, 0.5, 0.1])
    x[system.beam.slices["theta_a"]] = theta
    C, R = quat_to_rotation(state.frame.quat), state.R_a
    errors = []
    for amplitude in (1e-3, 2e-3):
        pvd = write_mode_shape(system, x, 2.0, state, case.structure.connectivity, tmp_path / f"rot{amplitude}",
                               n_frames=4, amplitude=amplitude)
        times, points = _series(pvd)
        assert times == pytest.approx(np.pi / 4 * np.arange(4))
        scale = amplitude * np.ptp(R, axis=0).max() / np.abs(np.cross(theta, R)).max()
        for phase, X in zip(np.pi / 2 * np.arange(4), points):
            rotated = Rotation.from_rotvec(scale * (theta * np.exp(1j * phase)).real).apply(R)
            expected = state.p_G + Rotation.from_matrix(C).apply(rotated)
            assert np.abs(X - (state.p_G + R @ C.T)).max() > 0.2 * amplitude * np.ptp(R, axis=0).max()
            errors.append(np.abs(X - expected).max())
    assert max(errors) < 1e-4 * np.ptp(R, axis=0).max()
    assert max(errors[4:]) / max(errors[:4]) == pytest.approx(4.0, rel=0.1)  # second order: a linear rotation


def test_velocity_of_frame_a_translates_the_aircraft(tmp_path, undeformed):
    """v_a only: all nodes move by C^{Ga}_0 Re(v_a / (i omega) e^{i phase}), 0 at phase 0, v_a / omega at pi / 2."""
    case, system, state = undeformed
    x = np.zeros(system.n_states, complex)
    v_a, omega = np.array([1.0, 0.0, 0.5]), 0.4
    x[system.beam.slices["v_a"]] = v_a
    _, points = _series(write_mode_shape(system, x, omega, state, case.structure.connectivity, tmp_path / "v",
                                         n_frames=4))
    C, X0 = quat_to_rotation(state.frame.quat), state.p_G + state.R_a @ quat_to_rotation(state.frame.quat).T
    d = 0.05 * np.ptp(state.R_a, axis=0).max() * v_a / np.linalg.norm(v_a, np.inf)
    np.testing.assert_allclose(points[0], X0, atol=1e-12)
    np.testing.assert_allclose(points[1] - X0, np.tile(C @ d, (len(X0), 1)), atol=1e-12)


def test_the_eigensolver_step_is_the_step_with_zero_inputs(undeformed):
    """AeroelasticSystem.operator (the step without inputs, their products skipped) is step(x, 0)
    bit for bit, and an input changes the step."""
    _, system, _ = undeformed
    x = np.random.default_rng(1).standard_normal(system.n_states)
    free = system.operator.matvec(x)
    assert np.array_equal(free, system.step(x, np.zeros(system.n_u)))
    assert not np.array_equal(free, system.step(x, np.ones(system.n_u)))


def test_a_mode_shape_needs_a_frequency(tmp_path, undeformed):
    case, system, state = undeformed
    with pytest.raises(ValueError, match="omega: a mode shape over one period needs a frequency > 0"):
        write_mode_shape(system, np.ones(system.n_states), 0.0, state, case.structure.connectivity, tmp_path / "m")


def test_shipped_figure_10_case():
    s = load_case(ROOT / "cases" / "hale_flutter.toml").study.flutter
    assert s.speeds == pytest.approx(np.round(25.0 * 1.2 ** np.arange(13), 1))
    assert s.sigma == (0.1, 0.2, 0.3, 0.4, 0.5) and s.variants == ("undeformed", "linear", "nonlinear")
    assert s.newmark_alpha == 0.02 and s.which == "LM" and s.omega_min == 1.0


@pytest.mark.slow
def test_cli_runs_the_points_in_worker_processes(tmp_path, coarse):
    """sharpfmu flutter --workers 2: the points in spawned processes, the same table."""
    case = _case(tmp_path, coarse, STUDY)
    p = subprocess.run([sys.executable, "-m", "sharpfmu.master.cli", "flutter", str(case.path), "--out", str(tmp_path / "out"),
                        "--workers", "2", "--quiet"], capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert p.returncode == 0, p.stderr
    rows, _ = read_table(tmp_path / "out" / "flutter.csv")
    assert sorted(rows["variant"]) == ["nonlinear", "undeformed"]
    assert 30.0 < rows["V_f"][rows["variant"] == "undeformed"][0] < 36.0


@pytest.mark.slow
def test_a_trim_continued_from_the_previous_speed_equals_a_fresh_one(coarse):
    """Continuation in speed (Aircraft.reference): the trim at 30 m/s started from the 25 m/s one
    (its alpha, delta, T, deformed state and Jacobian scaled by the dynamic pressure) is the
    fresh trim at 30 m/s to the trim tolerance, in fewer static aeroelastic solves (measured on
    this coarse HALE, sigma 0.3: 6 against 10; Newton with a fresh Jacobian per iteration took 13)."""
    from sharpfmu.master.analyses.linear.aircraft import Aircraft, reference
    case = coarse[1]
    at = Aircraft(case, "nonlinear", 0.3)
    at.reference(25.0)
    continued, fresh = at.reference(30.0).trim, reference(case, "nonlinear", 30.0, 0.3).trim
    tol = case.study.trim.tolerance
    assert np.linalg.norm(continued.residual) <= tol and np.linalg.norm(fresh.residual) <= tol
    assert np.degrees(abs(continued.alpha - fresh.alpha)) < 1e-3
    assert np.degrees(abs(continued.delta - fresh.delta)) < 1e-3
    assert continued.T == pytest.approx(fresh.T, rel=2e-3)
    assert continued.z_tip == pytest.approx(fresh.z_tip, rel=1e-4)
    assert continued.evaluations < fresh.evaluations
