"""Case sections [[surfaces]] and [aero] (with [aero.turbulence]): lattice on the beam nodes,
frames, per-node values, controls, the UVLM step size; bad input names its key."""
from pathlib import Path

import numpy as np
import pytest

from sharpfmu.uvlm import UVLM, UVLMInputs
from sharpfmu.uvlm.lattice import deflected_xi
from sharpfmu.master.case import Case, CaseError, load_case
from sharpfmu.uvlm import io as uvlm_io

CASES = Path(__file__).resolve().parents[2] / "cases"

BASE = """
[sections.s]
stiffness = { EA = 1e9, GA_y = 1e9, GA_z = 1e9, GJ = 1e6, EI_y = 2e6, EI_z = 3e6 }
mass_per_length = 2.0
inertia = 0.1

[points]
root = [0.0, 0.0, 0.0]

[beams.left]
start = "root"
end = [0.0, -4.0, 0.0]
n_elem = 4
section = "s"
y_ref = [1.0, 0.0, 0.0]

[beams.right]
start = "root"
end = [0.0, 4.0, 0.0]
n_elem = 4
section = "s"
y_ref = [-1.0, 0.0, 0.0]

[boundary]
kind = "clamped"
nodes = ["root"]

[[surfaces]]
name = "wing"
nodes = ["left.end", "root", "right.end"]
chord = 1.0
elastic_axis = 0.25
M = 4

[aero]
V_inf = 20.0
"""


def case_from(replace=(), append=""):
    text = BASE
    for old, new in replace:
        assert old in text, old
        text = text.replace(old, new, 1)
    return Case.from_string(text + append)


def test_node_path_runs_tip_to_tip_with_the_leading_edge_forward():
    case = case_from()
    (wing,) = case.surfaces
    R = case.structure.R0_a[wing.node_indices]
    assert np.all(np.diff(R[:, 1]) > 0) and wing.node_indices.size == 9  # root shared once
    np.testing.assert_allclose(wing.xi_a[:, 0], [[-0.25, 0.0, 0.0]] * 9, atol=1e-15)   # LE at -x_a
    np.testing.assert_allclose(wing.xi_a[:, -1], [[0.75, 0.0, 0.0]] * 9, atol=1e-15)
    assert (wing.M, wing.N, wing.control_index, case.controls) == (4, 8, -1, ())
    assert case.aero.step_size(case.surfaces) == pytest.approx(1.0 / 4 / 20.0)
    params = case.uvlm_params()
    inputs = UVLMInputs.at_rest(params)
    out = UVLM(params, inputs).solve_steady(inputs, 0.0125)
    assert out.CL[0] == 0.0  # alpha 0, flat
    out = UVLM(p := case_from(append="alpha = 0.05\n").uvlm_params(), UVLMInputs.at_rest(p)).solve_steady(
        UVLMInputs.at_rest(p), 0.0125)
    assert 0.1 < out.CL[0] < 0.05 * 2 * np.pi and out.F_total_a[2] > 0  # lift up (z_a)


def test_per_node_chord_twist_camber_control_and_a_single_beam():
    chord = [2.0, 1.5, 1.0, 0.5, 0.25]
    case = case_from(append=f"""
[[surfaces]]
name = "half"
beam = "right"
chord = {chord}
elastic_axis = 0.5
twist = 0.1
camber = {{ max = 0.04, position = 0.5 }}
M = 8
spacing = "cosine"
control = {{ name = "aileron", chord_fraction = 0.25 }}
ref_area = 3.0
ref_chord = 0.8
""")
    half = case.surfaces[1]
    c = np.linalg.norm(half.xi_a[:, -1] - half.xi_a[:, 0], axis=-1)
    np.testing.assert_allclose(c, chord, rtol=1e-12)  # camber is zero at both ends
    le, te = half.xi_a[0, 0], half.xi_a[0, -1]
    assert np.arctan2(le[2] - te[2], te[0] - le[0]) == pytest.approx(0.1)  # nose up
    e_c = (te - le) / chord[0]
    x_c = (half.xi_a[0] - le) @ e_c / chord[0]  # chord fractions of the lattice points
    # hinge: the chordwise point nearest 75 % chord, cosine point 5 at 69 % (point 6 is at 85 %), moved
    # onto 75 %; points 0-5 stretched by 0.75 / 0.691 (point 4 from mid chord to 54.3 %), 5-8 compressed
    s = 0.5 * (1 - np.cos(np.pi * np.arange(9) / 8))
    np.testing.assert_allclose(x_c, np.where(s <= s[5], s * 0.75 / s[5], 0.75 + (s - s[5]) * 0.25 / (1 - s[5])),
                               atol=1e-12)
    assert (half.hinge_index, half.control_index, case.controls) == (5, 0, ("aileron",))
    x = x_c[4]  # NACA mean line aft of its maximum (0.04 c at 50 %)
    z = np.linalg.norm(half.xi_a[0, 4] - (le + x * (te - le)))
    assert z == pytest.approx(0.04 / 0.25 * (2 * 0.5 * x - x ** 2) * 2.0, rel=1e-12)
    assert (half.ref_area, half.ref_chord) == (3.0, 0.8)
    assert case.aero.step_size(case.surfaces) == pytest.approx(np.mean(chord) / 8 / 20.0)


def test_all_moving_control_rotates_the_whole_section_about_its_hinge():
    """``kind = "all_moving"``: no lattice line is needed at the hinge (uniform M = 4 lattice kept); the
    deflection turns the whole section rigidly about the line at x/c = hinge (it stays at rest)."""
    case = case_from(replace=[("M = 4", 'M = 4\ncontrol = { name = "stab", kind = "all_moving", hinge = 0.3 }')])
    wing = case.surfaces[0]
    assert (wing.control_kind, wing.hinge_fraction, wing.control_index, case.controls) == (
        "all_moving", 0.3, 0, ("stab",))
    x_c = (wing.xi_a[0, :, 0] - wing.xi_a[0, 0, 0]) / 1.0
    np.testing.assert_allclose(x_c, np.linspace(0, 1, 5), atol=1e-15)
    hinge = wing.xi_a[:, 0] + 0.3 * (wing.xi_a[:, -1] - wing.xi_a[:, 0])
    xi = deflected_xi(wing, 0.2, case.structure.R0_a)
    r0, r1 = wing.xi_a - hinge[:, None], xi - hinge[:, None]
    np.testing.assert_allclose(np.linalg.norm(r1, axis=-1), np.linalg.norm(r0, axis=-1), atol=1e-14)
    le_to_te = xi[:, -1] - xi[:, 0]
    assert np.all(np.isclose(np.arctan2(-le_to_te[:, 2], np.abs(le_to_te[:, 0])), 0.2))  # trailing edge down


def test_shipped_cases_have_surfaces():
    hale, goland, wt = (load_case(CASES / f"{n}.toml") for n in ("hale_wing", "goland", "wing_tail"))
    assert [s.N for s in hale.surfaces] == [32] and hale.aero.step_size(hale.surfaces) == pytest.approx(0.005)
    assert goland.surfaces[0].xi_a[0, 0, 0] == pytest.approx(-0.33 * 1.8288)
    assert [s.name for s in wt.surfaces] == ["wing", "tail"] and wt.controls == ("elevator",)
    assert wt.surfaces[1].hinge_index == 3 and wt.aero.step_size(wt.surfaces) == pytest.approx(0.005)


@pytest.mark.parametrize("replace, append, key", [
    ([("chord = 1.0", "chord = 0.0")], "", "surfaces[0].chord: must be > 0"),
    ([("chord = 1.0", "chord = -1.0")], "", "surfaces[0].chord: must be > 0"),
    ([("chord = 1.0", "chord = [1.0, 2.0]")], "", "surfaces[0].chord: expected numbers of shape (9,)"),
    ([("M = 4", "M = 4\nchrod = 1.0")], "", "surfaces[0]: unknown key 'chrod' (did you mean 'chord'?)"),
    ([('"left.end", "root"', '"lft.end", "root"')], "", "surfaces[0].nodes[0]: unknown beam 'lft'"),
    ([('"left.end", "root"', '"left.9", "root"')], "", "surfaces[0].nodes[0]: beam 'left' has no node '9'"),
    ([('"left.end", "root", "right.end"', '"left.end", "right.end"')], "",
     "surfaces[0].nodes: 'left.end' and 'right.end' are not distinct nodes of one beam"),
    ([('nodes = ["left.end", "root", "right.end"]', 'beam = "middle"')], "", "surfaces[0].beam: unknown beam 'middle'"),
    ([('nodes = ["left.end", "root", "right.end"]', 'nodes = ["left.end", "root", "right.end"]\nbeam = "left"')],
     "", "surfaces[0]: give exactly one of 'beam'"),
    ([("elastic_axis = 0.25", "elastic_axis = 1.5")], "", "surfaces[0].elastic_axis: must lie in [0, 1]"),
    ([("M = 4", "M = 0")], "", "surfaces[0].M: must be >= 1"),
    ([("M = 4", 'M = 4\nspacing = "log"')], "", "surfaces[0].spacing: must be one of"),
    ([("M = 4", "M = 4\nleading_edge = [0.0, 1.0, 0.0]")], "", "surfaces[0].leading_edge: must not be parallel"),
    ([("M = 4", "M = 4\ntwist = [0.0, 0.1]")], "", "surfaces[0].twist: expected numbers of shape (9,)"),
    ([("M = 4", 'M = 4\ncontrol = { name = "flap", chord_fraction = 1.2 }')], "",
     "surfaces[0].control.chord_fraction: must lie in (0, 1)"),
    ([("M = 4", 'M = 4\ncontrol = { name = "flap 1", chord_fraction = 0.25 }')], "",
     "surfaces[0].control.name: must be an identifier"),
    ([("M = 4", 'M = 4\ncontrol = { name = "e", kind = "canard", chord_fraction = 0.25 }')], "",
     "surfaces[0].control.kind: must be one of 'flap', 'all_moving', got 'canard'"),
    ([("M = 4", 'M = 4\ncontrol = { name = "e", kind = "all_moving" }')], "",
     "surfaces[0].control.hinge: missing required key"),
    ([("M = 4", 'M = 4\ncontrol = { name = "e", kind = "all_moving", hinge = 25.0 }')], "",
     "surfaces[0].control.hinge: must lie in [0, 1]"),
    ([("M = 4", 'M = 4\ncontrol = { name = "e", kind = "all_moving", hinge = 0.25, chord_fraction = 0.3 }')],
     "", "surfaces[0].control.chord_fraction: is for kind = 'flap'"),
    ([("M = 4", 'M = 4\ncontrol = { name = "e", chord_fraction = 0.25, hinge = 0.75 }')], "",
     "surfaces[0].control.hinge: is for kind = 'all_moving'"),
    ([("M = 4", 'M = 1\ncontrol = { name = "e", chord_fraction = 0.25 }')], "",
     "surfaces[0].control.chord_fraction: a flap needs M >= 2 chordwise panels, got M = 1"),
    ([("M = 4", "M = 4\ntwist = [0.0, 0.0, 0.0, 0.0, 3.0, 0.0, 0.0, 0.0, 0.0]")], "",
     "surfaces[0]: reference lattice refused"),
    ([], '[[surfaces]]\nname = "wing"\nbeam = "left"\nchord = 1.0\nelastic_axis = 0.0\nM = 2\n',
     "surfaces[1].name: duplicate surface name 'wing'"),
    ([("V_inf = 20.0", "V_inf = 0.0")], "", "aero.V_inf: must be > 0"),
    ([("V_inf = 20.0", "V_inf = 20.0\nepsilon = 2.0")], "", "aero.epsilon: must lie in [0, 1]"),
    ([("V_inf = 20.0", "V_inf = 20.0\nwake_rows = 0")], "", "aero.wake_rows: must be >= 1"),
    ([("V_inf = 20.0", "V_inf = 20.0\nfree_wake = 1")], "", "aero.free_wake: expected true or false"),
    ([("V_inf = 20.0", 'V_inf = 20.0\nload_form = "joukowski"')], "",
     "aero.load_form: must be one of 'kutta_joukowski', 'pressure', got 'joukowski'"),
    ([("V_inf = 20.0", 'V_inf = 20.0\nwake_summation = "fmm"')], "",
     "aero.wake_summation: must be one of 'auto', 'direct', 'tree', got 'fmm'"),
    ([("V_inf = 20.0", 'V_inf = 20.0\nsteady_wake = "horseshoe"')], "",
     "aero.steady_wake: must be one of 'finite', 'semi_infinite', got 'horseshoe'"),
    ([("V_inf = 20.0", "V_inf = 20.0\nVinf = 2.0")], "", "aero: unknown key 'Vinf'"),
    ([("V_inf = 20.0", 'V_inf = 20.0\ngust = { kind = "step", amplitude = 1.0 }')], "", "aero.gust.kind: must be one of"),
    ([("V_inf = 20.0", 'V_inf = 20.0\ngust = { length = -1.0, amplitude = 1.0 }')], "", "aero.gust.length: must be > 0"),
    ([("[aero]\nV_inf = 20.0", "")], "", "aero: missing required table"),
])
def test_bad_input_names_the_key(replace, append, key):
    with pytest.raises(CaseError) as err:
        case_from(replace=replace, append=append)
    assert key in str(err.value)


def test_gust_and_settings_reach_the_uvlm_params():
    case = case_from(append='alpha = 0.1\nbeta = 0.02\nrho = 0.5\nwake_rows = 7\nfree_wake = true\n'
                            'core_radius = 0.01\nepsilon = 0.5\ndt = 0.002\nload_form = "pressure"\n'
                            'steady_wake = "semi_infinite"\nwake_summation = "tree"\n'
                            'gust = { kind = "sharp", amplitude = 2.0, x0 = 3.0, direction = [0.0, 0.0, 2.0] }\n')
    p = case.uvlm_params()
    assert (p.alpha, p.beta, p.rho, p.wake_rows, p.free_wake, p.core_radius, p.epsilon, p.load_form) == (
        0.1, 0.02, 0.5, 7, True, 0.01, 0.5, "pressure")
    assert case.uvlm_document(0.01).params.load_form == "pressure"  # what the uvlm FMU carries
    assert case.uvlm_document(0.01).params.steady_wake == "semi_infinite"
    assert case.uvlm_document(0.01).params.wake_summation == "tree"
    assert case_from().uvlm_params().load_form == "kutta_joukowski"  # the default
    assert case_from().uvlm_params().steady_wake == "finite"
    assert case_from().uvlm_params().wake_summation == "auto"
    assert (p.gust.kind, p.gust.amplitude, p.gust.x0, p.gust.direction_G) == ("sharp", 2.0, 3.0, (0.0, 0.0, 1.0))
    assert case.aero.step_size(case.surfaces) == 0.002


# ---- [aero.turbulence]: defaults (MIL-F-8785C medium/high altitude, the grid across the lattice), the
# low-altitude model, the uvlm document round trip, bad input named by its key
def turbulent(keys):
    return case_from(append="\n[aero.turbulence]\n" + keys + "\n")


def test_defaults_are_the_medium_high_altitude_scales_on_a_grid_across_the_lattice():
    t = turbulent("sigma = 1.5\nseed = 3").uvlm_params().turbulence
    assert (t.spectrum, t.sigma, t.seed) == ("von_karman", (1.5,) * 3, 3)
    assert t.length_scale == pytest.approx((2500 * 0.3048,) * 3)  # 2500 ft
    assert t.dx == pytest.approx(1.0)  # 4 chordwise panels (M = 4, c = 1 m): four wake panels V dt
    assert t.n_x * t.dx >= 10 * t.length_scale[0] and t.n_x & (t.n_x - 1) == 0
    # span 8 m: 0.8 m margins, dy = span / 16 = 0.5 m; the flat lattice: z within +-0.8 m
    assert t.y_range == pytest.approx((-4.8, 4.8)) and t.n_y == 21
    assert t.z_range == pytest.approx((-0.8, 0.8)) and t.n_z == 5
    assert turbulent('spectrum = "dryden"\nsigma = 1.0').aero.turbulence.length_scale == pytest.approx(
        (1750 * 0.3048,) * 3)
    assert case_from().uvlm_params().turbulence is None


def test_low_altitude_model_and_explicit_keys():
    t = turbulent("altitude = 30.48\nW20 = 7.72").aero.turbulence  # 100 ft, 15 kt
    a = 0.177 + 0.000823 * 100
    np.testing.assert_allclose(t.length_scale, [100 / a ** 1.2 * 0.3048] * 2 + [30.48])
    np.testing.assert_allclose(t.sigma, [0.772 / a ** 0.4] * 2 + [0.772])
    t = turbulent("sigma = [1.0, 2.0, 3.0]\nlength_scale = [10.0, 20.0, 30.0]\ndx = 0.5\nperiod = 100.0\n"
                  "y_range = [-1.0, 1.0]\ndy = 1.0\nz_range = [0.0, 0.0]").aero.turbulence
    assert (t.sigma, t.length_scale, t.dx, t.n_x, t.n_y, t.n_z) == ((1.0, 2.0, 3.0), (10.0, 20.0, 30.0), 0.5, 256,
                                                                    3, 1)


def test_the_uvlm_document_carries_the_turbulence(tmp_path):
    doc = turbulent("sigma = 1.5\nseed = 3").uvlm_document(0.0125)
    uvlm_io.write(doc, tmp_path / "uvlm.json")
    assert uvlm_io.read(tmp_path / "uvlm.json").params.turbulence == doc.params.turbulence


@pytest.mark.parametrize("keys, message", [
    ("seed = 1", "aero.turbulence.sigma: missing required key"),
    ("sigma = -1.0", "aero.turbulence.sigma: must be >= 0"),
    ("sigma = 1.0\nlength_scale = [1.0, 2.0]", "aero.turbulence.length_scale: expected numbers of shape (3,)"),
    ('sigma = 1.0\nspectrum = "karman"', "aero.turbulence.spectrum: must be one of"),
    ("altitude = 30.0", "aero.turbulence.W20: missing required key"),
    ("altitude = 400.0\nsigma = 1.0", "aero.turbulence.altitude: 400 m lies between"),
    ("altitude = 1000.0\nW20 = 5.0", "aero.turbulence.W20: only for the low-altitude model"),
    ("sigma = 1.0\nperiod = 100.0", "aero.turbulence: turbulence period"),
    ("sigma = 1.0\ny_range = [1.0, -1.0]", "aero.turbulence.y_range: must be [min, max]"),
    ("sigma = 1.0\nsigmas = 1.0", "aero.turbulence: unknown key 'sigmas'"),
])
def test_bad_turbulence_keys_are_named(keys, message):
    with pytest.raises(CaseError) as err:
        turbulent(keys)
    assert message in str(err.value)
