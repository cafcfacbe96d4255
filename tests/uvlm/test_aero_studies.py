"""The aero-only studies (sharpfmu.master.studies.aero_steady, aero_unsteady: the UVLM alone on the
rigid lattice of a case, the unsteady one through the uvlm FMU) against published numbers,
classical theory and symmetry.

Strip: the flat plate of cases/plate_pitch.toml, AR 1000 (the 2-D limit), M = 8 chordwise panels
(4 spanwise here: the strip's result is the same to 1e-4, measured with 8), U dt = one chordwise
panel; s = 2 U t / c in semichords. Theodorsen's and Wagner's functions are those of
test_unsteady.py (the library's own tests, where the motion is of the beam nodes; here it is of
frame a).
"""
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sharpfmu.common.rotations import quat_to_rotation
from sharpfmu.master.analyses.prescribed_motion import FrameMotion
from sharpfmu.master.case import Case, CaseError
from sharpfmu.master.case.aero_studies import Pitch, Plunge
from sharpfmu.master.output.results import read_table
from sharpfmu.master.run import run_case
from sharpfmu.master.studies.aero_unsteady import first_harmonic
from sharpfmu.master.studies.context import RunError
from test_unsteady import theodorsen_CL, wagner_jones

CASES = Path(__file__).resolve().parents[2] / "cases"
U, B = 10.0, 0.5  # free stream [m/s], semichord [m]
DT = 1.0 / (8 * U)  # c / (M U)


def strip(study, alpha=0.0, n_elem=4, wake_rows=120, span=1000.0, M=8):
    """Case text: a flat plate of chord 1 m along y_a (beam at the quarter chord, the origin of a there:
    a reference line, no section, no [boundary]), ``n_elem`` spanwise and ``M`` chordwise panels,
    V 10 m/s, then the ``study`` tables."""
    return f"""
[case]
name = "strip"
[beams.wing]
start = [0.0, {-span / 2}, 0.0]
end = [0.0, {span / 2}, 0.0]
n_elem = {n_elem}
y_ref = [-1.0, 0.0, 0.0]
[[surfaces]]
name = "plate"
beam = "wing"
chord = 1.0
elastic_axis = 0.25
M = {M}
[aero]
V_inf = {U}
alpha = {alpha}
wake_rows = {wake_rows}
steady_wake = "semi_infinite"  # the steady references (thin aerofoil, peers) have an infinite wake
{study}
"""


def run_text(tmp_path, text, name="case", plots=False):
    path = tmp_path / f"{name}.toml"
    path.write_text(text)
    return run_case(path, tmp_path / name, plots=plots)


def test_steady_plate_through_the_cli_against_peers_and_symmetry(tmp_path):
    """cases/plate_steady.toml through ``sharpfmu aero`` (subprocess): the AR 8 flat plate, 8 x 32 panels.
    At 5 deg CL = 0.40725 (PteraSoftware 5.1's steady ring VLM on the same lattice, docs/uvlm.md;
    measured 0.407235) and CD = CDi = 0.006591 (PteraSoftware and SHARPy, issue 12; measured
    0.0065913); printed with 7 digits. The plate is symmetric about y = 0: CY, Cl, Cn vanish to
    round-off; reversing alpha flips CL and Cm and keeps CD; alpha = 0 gives no load at all."""
    out = tmp_path / "steady"
    done = subprocess.run([sys.executable, "-m", "sharpfmu.master.cli", "aero", str(CASES / "plate_steady.toml"),
                           "--out", str(out), "--no-plots"], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert "4.072350e-01" in done.stdout and "6.591313e-03" in done.stdout, done.stdout
    h, units = read_table(out / "aero_steady.csv")
    assert units["CL"] == "1" and units["alpha"] == "rad"
    np.testing.assert_allclose(np.degrees(h["alpha"]), [-5.0, 0.0, 5.0], rtol=1e-12)
    assert h["CL"][2] == pytest.approx(0.40725, rel=2e-4)
    assert h["CD"][2] == pytest.approx(0.006591, rel=1e-3)
    for name in ("CY", "Cl", "Cn"):
        assert np.abs(h[name]).max() < 1e-12, (name, h[name])
    assert h["CL"][0] == pytest.approx(-h["CL"][2], rel=1e-12)
    assert h["Cm"][0] == pytest.approx(-h["Cm"][2], rel=1e-12)
    assert h["CD"][0] == pytest.approx(h["CD"][2], rel=1e-12)
    assert np.all(np.abs(h["F_G"][1]) == 0.0)


def test_steady_sideslip_mirror_and_strip_moment(tmp_path):
    """Mirror symmetry in y: beta -> -beta flips CY, Cl, Cn and keeps CL, CD, Cm (AR 8 plate, 4 x 8
    panels, alpha 5 deg, beta +-5 deg; to 1e-10 relative). Thin-aerofoil theory in the strip limit
    (AR 1000, alpha 5 deg): CL = 2 pi alpha (measured -0.3 %, as the library's test, tolerance 1 %) with
    the centre of pressure at the quarter chord, so about the leading edge (moment_point) Cm = -CL
    cos(alpha) / 4, nose down (the normal force at c/4; measured 3e-5, tolerance 1e-3)."""
    a, b = np.radians(5.0), np.radians(5.0)
    mirror = run_text(tmp_path, strip(f"[study]\nrun = ['aero_steady']\n[study.aero_steady]\nbeta = [{-b}, {b}]",
                                      alpha=a, n_elem=8, span=8.0, M=4, wake_rows=40), "mirror")
    low, high = mirror.results["aero_steady"].rows
    for name in ("CL", "CD", "Cm"):
        assert low[name] == pytest.approx(high[name], rel=1e-10), name
    for name in ("CY", "Cl", "Cn"):
        assert low[name] == pytest.approx(-high[name], rel=1e-10), name
        assert abs(high[name]) > 1e-6, name  # a real lateral load, not round-off
    text = strip("[study]\nrun = ['aero_steady']\n[study.aero_steady]\nmoment_point = [-0.25, 0.0, 0.0]", alpha=a)
    (row,) = run_text(tmp_path, text, "strip").results["aero_steady"].rows
    assert row["CL"] == pytest.approx(2 * np.pi * a, rel=0.01)
    assert row["Cm"] == pytest.approx(-row["CL"] * np.cos(a) / 4, rel=1e-3)


def test_impulsive_start_through_the_fmu_follows_wagner(tmp_path):
    """Impulsive start at 2 deg (Wagner's problem), the uvlm FMU alone, to s = 12: CL / CL_steady (CL_steady
    from the aero_steady study of the same case) follows Wagner's function (R. T. Jones' approximation,
    NACA Report 681) within 0.01 from the third step on (the library's test: measured 0.0058), positive
    at every step; the step after the start carries the apparent-mass impulse (CL(dt) >> CL_steady)."""
    alpha = np.radians(2.0)
    text = strip(f"""[study]
run = ["aero_steady", "aero_unsteady"]
[study.aero_unsteady]
t_end = {48 * DT}
threads = 1""", alpha=alpha, wake_rows=60)
    result = run_text(tmp_path, text, "wagner", plots=True)
    assert result.results["aero_unsteady"].files["aero_unsteady_plot"].stat().st_size > 0
    CL_ss = result.results["aero_steady"].rows[0]["CL"]
    h, _ = read_table(result.results["aero_unsteady"].files["aero_unsteady_csv"])
    assert h["t"].size == 49 and h["CL"][0] == 0.0
    CL, s = h["CL"][1:], 2 * U * h["t"][1:]
    err = CL / CL_ss - wagner_jones(s)
    assert np.all(CL > 0) and CL[0] > 2 * CL_ss
    assert np.abs(err[2:]).max() < 0.01, np.abs(err[2:]).max()
    assert np.all(h["theta"] == 0.0) and np.all(h["h"] == 0.0)


def test_steady_start_through_the_fmu_is_the_steady_study(tmp_path):
    """``start = "steady"``: the FMU's initial outputs are the steady solution, the coefficients of
    aero_steady on the same case to 1e-12 (both UVLM.solve_steady; the FMU's through its steady_start
    parameter, which the study sets)."""
    text = strip(f"""[study]
run = ["aero_steady", "aero_unsteady"]
[study.aero_unsteady]
t_end = {DT}
start = "steady"
threads = 1""", alpha=np.radians(3.0), wake_rows=20)
    result = run_text(tmp_path, text, "steady_start")
    steady = result.results["aero_steady"].rows[0]
    h, _ = read_table(result.results["aero_unsteady"].files["aero_unsteady_csv"])
    for name in ("CL", "CD", "Cm"):
        assert h[name][0] == pytest.approx(steady[name], rel=1e-12), name


def theodorsen_Cm_quarter_chord(k, h0, theta0):
    """Complex Cm amplitude (of sin w t) about the quarter chord, Theodorsen (NACA Report 496; Bisplinghoff,
    Ashley & Halfman 1955, Eq. 5-311 with a = -1/2, where the circulatory moment vanishes): M = pi rho b^2
    [(b/2) h_ddot - U b theta_dot - (3/8) b^2 theta_ddot], h up, theta nose up; Cm = M / (rho U^2 c^2 / 2)."""
    iw = 1j * k * U / B
    M_by_rho = np.pi * B ** 2 * (B / 2 * iw ** 2 * h0 - U * B * iw * theta0 - 3 / 8 * B ** 2 * iw ** 2 * theta0)
    return M_by_rho / (0.5 * U ** 2 * (2 * B) ** 2)


def harmonic_run(tmp_path, k, pitch=0.0, plunge=0.0, plunge_phase=0.0, periods=3, wake_rows=120):
    """The strip in pitch (amplitude [rad], about c/4) and plunge ([m], phase [rad]) at reduced frequency k
    from an impulsive start: the complex CL and Cm amplitudes of sin(w t) over the last period."""
    tables = [f"pitch = {{ amplitude = {pitch}, reduced_frequency = {k} }}" if pitch else "",
              f"plunge = {{ amplitude = {plunge}, reduced_frequency = {k}, phase = {plunge_phase} }}" if plunge else ""]
    t_end = periods * 2 * np.pi * B / (k * U)
    text = strip(f"""[study]
run = ["aero_unsteady"]
[study.aero_unsteady]
t_end = {t_end}
threads = 1
{chr(10).join(tables)}""", wake_rows=wake_rows)
    result = run_text(tmp_path, text, f"harmonic_{k}").results["aero_unsteady"]
    h, _ = read_table(result.files["aero_unsteady_csv"])
    omega = k * U / B
    assert result.harmonics[("pitch" if pitch else "plunge"), "CL"] == pytest.approx(
        first_harmonic(h["t"], h["CL"], omega, 0.0 if pitch else plunge_phase), rel=1e-12)
    return first_harmonic(h["t"], h["CL"], omega), first_harmonic(h["t"], h["Cm"], omega)


def test_pitch_and_plunge_through_the_fmu_vs_theodorsen(tmp_path):
    """Pitch 1 deg about the quarter chord with plunge 0.05 c a quarter period ahead, k = 0.5, frame a
    moved (the uvlm FMU's frame inputs), three periods from an impulsive start: the CL amplitude within
    5 % and its phase within 5 deg of Theodorsen's (measured +2.2 %, 1.1 deg; the M = 8 error of the
    library's tests, +1.7 to +2.0 % at k = 0.5), and the quarter-chord Cm, Theodorsen's non-circulatory
    moment, within 5 % and 5 deg (measured -2.9 %, -1.2 deg)."""
    k, theta0, h0, phase = 0.5, np.radians(1.0), 0.05, np.pi / 2
    CL, Cm = harmonic_run(tmp_path, k, pitch=theta0, plunge=h0, plunge_phase=phase)
    CL_ref = theodorsen_CL(k, h0=h0 * np.exp(1j * phase), theta0=theta0, a=-0.5)
    Cm_ref = theodorsen_Cm_quarter_chord(k, h0 * np.exp(1j * phase), theta0)
    assert abs(CL) == pytest.approx(abs(CL_ref), rel=0.05)
    assert abs(np.degrees(np.angle(CL / CL_ref))) < 5.0
    assert abs(Cm) == pytest.approx(abs(Cm_ref), rel=0.05)
    assert abs(np.degrees(np.angle(Cm / Cm_ref))) < 5.0


@pytest.mark.slow  # two FMUs built and run: 11 s on busy cores
def test_all_moving_control_through_the_fmu_is_the_frame_pitch(tmp_path):
    """The strip made all-moving about its quarter chord (the hinge on the beam) and turned by its control,
    delta = 1 deg sin(w t) at k = 0.5 (the FMU's inputs delta_plate, delta_dot_plate), two periods from an
    impulsive start, M = 4: the CL and Cm histories of the same pitch of frame a to round-off (measured
    4e-15 of the largest value; the library's test, tests/uvlm/test_controls.py, compares both with
    Theodorsen)."""
    k, theta0, M = 0.5, np.radians(1.0), 4
    t_end = 2 * 2 * np.pi * B / (k * U)
    histories = {}
    for name, motion in (("frame", f"pitch = {{ amplitude = {theta0}, reduced_frequency = {k} }}"),
                         ("control", f"control = {{ name = 'plate', amplitude = {theta0}, reduced_frequency = {k} }}")):
        text = strip(f"[study]\nrun = ['aero_unsteady']\n[study.aero_unsteady]\nt_end = {t_end}\nthreads = 1\n{motion}",
                     n_elem=1, wake_rows=15 * M, M=M)
        hinge = "control = { name = 'plate', kind = 'all_moving', hinge = 0.25 }"
        text = text.replace(f"M = {M}\n", f"M = {M}\n{hinge}\n", 1)
        result = run_text(tmp_path, text, name).results["aero_unsteady"]
        histories[name], _ = read_table(result.files["aero_unsteady_csv"])
    frame, control = histories["frame"], histories["control"]
    np.testing.assert_allclose(control["delta"], frame["theta"], rtol=0, atol=1e-15)
    for c in ("CL", "Cm"):
        scale = np.abs(frame[c]).max()
        np.testing.assert_allclose(control[c], frame[c], rtol=0, atol=1e-12 * scale, err_msg=c)
    assert abs(control["CL"]).max() > 0.05


def test_shipped_all_moving_case_is_plate_pitch_by_its_control():
    """cases/plate_allmoving.toml is cases/plate_pitch.toml with the frame pitch replaced by the same
    harmonic of its all-moving control about the same axis (the hinge on the beam at c/4, the pitch point
    the origin of a there): the same lattice, wake, flight condition and motion."""
    moving, pitched = (Case.from_toml(CASES / f"{n}.toml") for n in ("plate_allmoving", "plate_pitch"))
    a, b = moving.study.aero_unsteady, pitched.study.aero_unsteady
    assert moving.controls == ("plate",) and moving.surfaces[0].control_kind == "all_moving"
    assert moving.surfaces[0].hinge_fraction == 0.25  # the elastic axis: the beam, the pitch point
    np.testing.assert_array_equal(moving.surfaces[0].xi_a, pitched.surfaces[0].xi_a)
    assert moving.uvlm_params().wake_rows == pitched.uvlm_params().wake_rows and a.t_end == b.t_end
    assert (a.control.amplitude, a.control.reduced_frequency) == (b.pitch.amplitude, b.pitch.reduced_frequency)
    assert b.pitch.point == (0.0, 0.0, 0.0) and b.pitch.axis == (0.0, 1.0, 0.0) and a.pitch is None


@pytest.mark.slow
@pytest.mark.parametrize("k", [0.1, 0.25, 0.5])
@pytest.mark.parametrize("motion", ["pitch", "plunge"])
def test_pitch_or_plunge_vs_theodorsen_over_k(tmp_path, motion, k):
    """Pitch 1 deg about c/4 or plunge 0.05 c alone, k = 0.1, 0.25, 0.5 (wake 240 rows: 30 chords, a
    wavelength 2 pi b / k at k = 0.1): CL amplitude within 5 %, phase within 5 deg of Theodorsen."""
    theta0, h0 = (np.radians(1.0), 0.0) if motion == "pitch" else (0.0, 0.05)
    CL, _ = harmonic_run(tmp_path, k, pitch=theta0, plunge=h0, wake_rows=240)
    ref = theodorsen_CL(k, h0=h0, theta0=theta0, a=-0.5)
    assert abs(CL) == pytest.approx(abs(ref), rel=0.05)
    assert abs(np.degrees(np.angle(CL / ref))) < 5.0


def test_prescribed_motion_moves_frame_a_rigidly():
    """FrameMotion: a lattice point X_a at X_G = p_G + C^{Ga} X_a (Eq. 29) turns by theta about the axis
    through the pitch point, which moves only by the plunge h d, and its velocity C^{Ga} (v_a + omega_a x X_a)
    is the time derivative of X_G (central difference, 1e-7); quat is the unit rotation by theta about the axis."""
    motion = FrameMotion(Pitch(amplitude=0.3, frequency=1.0, phase=0.4, axis=(0.0, 0.6, 0.8), point=(0.25, 0.0, 0.1)),
                         Plunge(amplitude=0.2, frequency=0.7, direction=(0.0, 0.0, 1.0)), 2 * np.pi, 1.4 * np.pi)
    X_a, t, eps = np.array([1.0, 2.0, -0.3]), 0.37, 1e-5

    def X_G(time):
        state = motion.at(time)
        return state["p_G"] + quat_to_rotation(state["quat"]) @ X_a

    state = motion.at(t)
    C = quat_to_rotation(state["quat"])
    assert np.linalg.norm(state["quat"]) == pytest.approx(1.0, rel=1e-14)
    np.testing.assert_allclose(C @ [0.0, 0.6, 0.8], [0.0, 0.6, 0.8], atol=1e-14)
    assert np.arccos((np.trace(C) - 1) / 2) == pytest.approx(abs(state["theta"]), rel=1e-12)
    np.testing.assert_allclose(state["p_G"] + C @ [0.25, 0.0, 0.1], [0.25, 0.0, 0.1 + state["h"]], atol=1e-14)
    np.testing.assert_allclose(C @ (state["v_a"] + np.cross(state["omega_a"], X_a)),
                               (X_G(t + eps) - X_G(t - eps)) / (2 * eps), rtol=1e-7)


def test_half_plate_equals_the_full(tmp_path):
    """Half model ([aero] symmetry = true, docs/case-file.md "Half models"): aero_steady on the AR 8 plate
    (4 x 8 panels, 5 deg) and on its half (4 x 4, beam from the plane) with the default references (the
    half's S_ref, b_ref are the whole plate's, 8 m2 and 8 m): CL, CD, Cm equal to 1e-10, CY, Cl, Cn zero."""
    study = "[study]\nrun = ['aero_steady']"
    full = strip(study, alpha=np.radians(5.0), n_elem=8, span=8.0, M=4, wake_rows=40)
    half = strip("symmetry = true\n" + study, alpha=np.radians(5.0), n_elem=4, span=8.0, M=4, wake_rows=40)
    half = half.replace("start = [0.0, -4.0, 0.0]", "start = [0.0, 0.0, 0.0]")
    (f,), (h,) = (run_text(tmp_path, text, name).results["aero_steady"].rows
                  for text, name in ((full, "full"), (half, "half")))
    assert f["CL"] > 0.3
    for name in ("CL", "CD", "Cm"):
        assert h[name] == pytest.approx(f[name], rel=1e-10), name
    for name in ("CY", "Cl", "Cn"):
        assert h[name] == 0.0 and abs(f[name]) <= 1e-10 * f["CL"], name


def test_reference_defaults_are_the_main_wing():
    """Without S_ref, b_ref, c_ref: the first surface's panel area, extent along y_a and S/b (AR 8 plate:
    8 m2, 8 m, 1 m, a 0.5 m tail second does not count), or its ref_area, ref_chord when given."""
    tail = """
[beams.tail]
start = [4.0, -1.0, 0.0]
end = [4.0, 1.0, 0.0]
n_elem = 2
y_ref = [-1.0, 0.0, 0.0]
[[surfaces]]
name = "tail"
beam = "tail"
chord = 0.5
elastic_axis = 0.25
M = 2
"""
    for extra, expected in (("", (8.0, 1.0, 8.0)), ("ref_area = 10.0\nref_chord = 1.2\n", (10.0, 1.2, 8.0))):
        text = strip("", n_elem=8, span=8.0, M=4).replace("M = 4\n", f"M = 4\n{extra}") + tail
        case = Case.from_string(text)
        got = case.study.aero_steady.reference.resolved(case.surfaces, case.structure.R0_a)
        np.testing.assert_allclose(got, expected, rtol=1e-12)


@pytest.mark.parametrize("table, message", [
    ("[study.aero_unsteady]\nt_end = 1.0\npitch = { amplitude = 0.1 }",
     "study.aero_unsteady.pitch: give exactly one of 'frequency' [Hz] or 'reduced_frequency'"),
    ("[study.aero_unsteady]\nt_end = 1.0\nplunge = { amplitude = 0.1, frequency = 1.0, reduced_frequency = 0.2 }",
     "study.aero_unsteady.plunge: give exactly one of"),
    ("[study.aero_unsteady]\nt_end = 1.0\npitch = { amplitude = 0.1, frequency = 1.0, axis = [0, 0, 0] }",
     "study.aero_unsteady.pitch.axis: must not be the zero vector"),
    ("[study.aero_unsteady]\nt_end = 1.0\npitch = { amplitude = 0.1, frequency = 1.0, pivot = [0, 0, 0] }",
     "study.aero_unsteady.pitch: unknown key 'pivot'"),
    ("[study.aero_unsteady]\nt_end = 1.0\nstart = 'rest'", "study.aero_unsteady.start: must be one of 'impulsive', 'steady'"),
    ("[study.aero_unsteady]\nt_end = 0.01\ndt = 0.1", "study.aero_unsteady.t_end: must be >= dt"),
    ("[study]\nrun = ['aero_unsteady']", "study.aero_unsteady: missing required table"),
    ("[study.aero_steady]\nalpha = 0.1", "study.aero_steady.alpha: expected a non-empty list of angles [rad]"),
    ("[study.aero_steady]\nS_ref = -1.0", "study.aero_steady.S_ref: must be > 0"),
    ("[study.aero_steady]\nmoment_point = [0.0, 0.0]", "study.aero_steady.moment_point: expected numbers of shape (3,)"),
])
def test_bad_aero_study_keys_are_named(table, message):
    with pytest.raises(CaseError) as e:
        Case.from_string(strip(table))
    assert message in str(e.value) and "\n" not in str(e.value)


SECTION = """
[sections.line]
stiffness = { EA = 1.0, GA_y = 1.0, GA_z = 1.0, GJ = 1.0, EI_y = 1.0, EI_z = 1.0 }
mass_per_length = 0.0
"""


@pytest.mark.parametrize("kind", ["static", "modal", "simulate", "trim"])
@pytest.mark.parametrize("given, missing", [("", "beams.wing.section"),
                                            (SECTION + "[beams.wing]\nsection = 'line'", "boundary")])
def test_aero_only_case_refuses_a_beam_study_naming_the_missing_key(tmp_path, kind, given, missing):
    """The strip (surfaces and the study only) is a case; a beam study of it is refused in one line naming
    the first missing key (the beam's section, then [boundary]), from the file and from run_case's kinds."""
    case = Case.from_string(strip("[study]\nrun = ['aero_steady']"))
    assert case.structure.lines_only == ("wing",) and case.boundary.kind == "none"
    text = strip(f"[study]\nrun = ['{kind}']")
    if given:  # the section through a base file: [beams.wing] is merged key by key
        (tmp_path / "base.toml").write_text(strip(""))
        text = f"[case]\nbase = 'base.toml'\n{given}\n[study]\nrun = ['{kind}']\n"
    path = tmp_path / "case.toml"
    path.write_text(text)
    with pytest.raises(CaseError) as e:
        run_case(path, tmp_path / "out", plots=False)
    assert str(e.value).startswith(f"{missing}: missing: study.run has '{kind}', which solves the beam")
    assert "\n" not in str(e.value)


def test_aero_study_needs_surfaces(tmp_path):
    """A case without [[surfaces]]: a RunError naming the study, before anything is run."""
    path = tmp_path / "beam.toml"
    path.write_text((CASES / "cantilever.toml").read_text())
    with pytest.raises(RunError, match="aero_steady: needs a case with \\[\\[surfaces\\]\\]"):
        run_case(path, tmp_path / "out", kinds=("aero_steady",), plots=False)
