"""Case-file loader: shipped cases load with the expected model; bad input names its key."""
from pathlib import Path

import numpy as np
import pytest

from sharpfmu.beam.histories import HISTORY_KINDS
from sharpfmu.beam.loads import BeamLoads
from sharpfmu.beam.model import BeamModel
from sharpfmu.master.case import Case, CaseError, load_case
from sharpfmu.master.case.case import AERO_STUDIES
from sharpfmu.master.case.histories import PARSERS
from sharpfmu.master.case.sections import rectangle_torsion_constant

CASES = Path(__file__).resolve().parents[2] / "cases"

BASE = """
[sections.s]
stiffness = { EA = 1e9, GA_y = 1e9, GA_z = 1e9, GJ = 1e6, EI_y = 2e6, EI_z = 3e6 }
mass_per_length = 2.0
inertia = [0.1, 0.05, 0.05]

[beams.wing]
start = [0.0, 0.0, 0.0]
end = [0.0, 4.0, 0.0]
n_elem = 4
section = "s"
y_ref = [-1.0, 0.0, 0.0]
points = { mid = 0.5 }

[boundary]
kind = "clamped"
nodes = ["wing.start"]

[[loads]]
node = "wing.end"
frame = "a"
force = [0.0, 0.0, 10.0]
"""


def case_from(text=BASE, replace=(), append=""):
    for old, new in replace:
        assert old in text, old
        text = text.replace(old, new, 1)
    return Case.from_string(text + append)


def test_every_shipped_case_loads_into_library_objects():
    paths = sorted(CASES.glob("*.toml"))
    assert {p.stem for p in paths} >= {"cantilever", "circle", "geradin_cardona", "frame_table1", "hale_wing", "goland"}
    for path in paths:
        case = load_case(path)
        if set(case.study.run) <= set(AERO_STUDIES):  # aero-only: the beams are reference lines
            assert case.surfaces and case.structure.lines_only and case.boundary.kind == "none", path.name
            with pytest.raises(CaseError, match=r"^beams\.\w+\.section: missing: the beam model needs it"):
                case.beam_model()
        else:
            assert isinstance(case.beam_model(), BeamModel)
        assert isinstance(case.beam_loads(), BeamLoads)
        assert path.read_text().startswith("#"), f"{path.name}: header comment citing the source"


def test_cantilever_counts_mass_and_stiffness():
    case = load_case(CASES / "cantilever.toml")
    model = case.beam_model()
    assert (model.n_nodes, model.n_elem, model.nodes_per_element) == (21, 20, 2)
    assert case.total_mass() == pytest.approx(10.0 * 5.0)
    np.testing.assert_allclose(np.diag(model.S[0]), [1e9, 1e9, 1e9, 1e6, 1e6, 1e6])
    assert model.clamped == (0,)
    loads = case.beam_loads()
    np.testing.assert_allclose(loads.dead_a[case.node("beam.end")], [0, 0, -100, 0, 0, 0])
    assert case.study.run == ("static", "modal") and case.study.modal.n_modes == 6


def test_circle_follower_moment_closes_the_circle():
    case = load_case(CASES / "circle.toml")
    model = case.beam_model()
    assert (model.n_nodes, model.n_elem, model.nodes_per_element) == (41, 20, 3)
    L = np.linalg.norm(model.R0_a[-1] - model.R0_a[0])
    moment = case.beam_loads().follower_B[case.node("beam.end"), 3:]
    assert np.linalg.norm(moment) == pytest.approx(2 * np.pi * model.S[0, 4, 4] / L, rel=1e-12)


def test_frame_table1_geometry_material_and_hat_ramp():
    case = load_case(CASES / "frame_table1.toml")
    model = case.beam_model()
    assert (model.n_elem, model.n_nodes) == (24, 25)  # 16 + 4 + 4 elements, two joints
    lengths = np.linalg.norm(model.R0_a[model.connectivity[:, 1]] - model.R0_a[model.connectivity[:, 0]], axis=1)
    np.testing.assert_allclose(lengths, 1.25)
    assert lengths.sum() == pytest.approx(20.0 + 2 * 5.0)
    s = case.structure
    assert s.beam_nodes["L1"][0] == case.node("left.mid") and s.beam_nodes["L1"][-1] == case.node("right.mid")
    assert case.boundary.free_flight and model.clamped == (case.node("L1.mid"),)
    np.testing.assert_allclose(model.R0_a[case.node("L1.mid")], 0.0, atol=1e-12)
    A, E, G, rho = 0.1 * 0.05, 70e9, 70e9 / 2.6, 2700.0
    assert case.total_mass() == pytest.approx(rho * A * 30.0)
    np.testing.assert_allclose(np.diag(model.S[0])[[0, 1, 4, 5]],
                               [E * A, 5 / 6 * G * A, E * 0.1 * 0.05**3 / 12, E * 0.05 * 0.1**3 / 12])
    assert model.S[0, 3, 3] == pytest.approx(G * 0.1 * 0.05**3 * 0.2287, rel=1e-3)
    for t, factor in [(0.0, 0.0), (1.25, 0.5), (2.5, 1.0), (3.75, 0.5), (5.0, 0.0), (9.0, 0.0)]:
        np.testing.assert_allclose(case.beam_loads(t).dead_G[case.node("left.end"), 2], 1000.0 * factor)
    total = case.beam_loads(2.5).dead_G
    moment_y = np.sum(np.cross(model.R0_a, total[:, :3])[:, 1])
    assert total[:, 2].sum() == pytest.approx(2000.0) and moment_y == pytest.approx(-5000.0)
    dyn = case.study.dynamic
    assert (dyn.dt, dyn.t_end, dyn.n_steps, dyn.newmark().gamma, dyn.newmark().beta) == (0.01, 10.0, 1000, 0.5, 0.25)


def test_hale_wing_mass_and_sigma_scaling():
    case = load_case(CASES / "hale_wing.toml")
    assert case.total_mass() == pytest.approx(0.75 * 32.0)
    assert case.beam_model().n_elem == 32 and case.beam_model().n_nodes == 33
    S = case.beam_model(sigma=0.5).S[0]
    assert (S[3, 3], S[4, 4], S[5, 5]) == pytest.approx((2e4, 4e4, 8e6))
    assert case.beam_model().M_cs[0, 3, 3] == pytest.approx(0.1)
    np.testing.assert_allclose(case.beam_loads().gravity_G, [0, 0, -9.80665])


def test_goland_cg_offset_in_mass_matrix():
    case = load_case(CASES / "goland.toml")
    M = case.beam_model().M_cs[0]
    assert case.total_mass() == pytest.approx(35.71 * 6.096)
    # Eq. (20): upper-right block -m skew(xi); xi = (0, -0.18288, 0) -> M[0, 5] = -m*xi_y
    assert M[0, 5] == pytest.approx(35.71 * 0.18288) and M[3, 3] == pytest.approx(8.64)


def test_rectangle_torsion_constant_series():
    assert rectangle_torsion_constant(1.0, 1.0) == pytest.approx(0.1406, rel=1e-3)  # square: 0.1406 a^4
    assert rectangle_torsion_constant(1.0, 0.01) == pytest.approx(0.01**3 / 3, rel=1e-2)


def test_three_node_elements_and_named_points():
    case = case_from(append="[structure]\nelement_nodes = 3\n")
    assert case.beam_model().connectivity.shape == (4, 3)
    assert case.node("wing.mid") == 4 and case.node("wing.8") == case.node("wing.end")


def test_lumped_mass_and_shared_point_joint():
    extra = """
[points]
hub = [0.0, 4.0, 0.0]

[beams.tail]
start = "wing.end"
end = [3.0, 4.0, 0.0]
n_elem = 3
section = "s"
y_ref = [0.0, 1.0, 0.0]

[[lumped_masses]]
node = "tail.end"
mass = 5.0
offset = [0.0, 0.0, 0.1]
inertia = [1.0, 2.0, 3.0]
"""
    case = case_from(append=extra, replace=[('end = [0.0, 4.0, 0.0]', 'end = "hub"')])
    model = case.beam_model()
    assert model.n_nodes == 5 + 3 and case.node("hub") == case.node("wing.end") == case.node("tail.start")
    assert case.total_mass() == pytest.approx(2.0 * 4 + 2.0 * 3 + 5.0)
    assert model.lumped[0].node == case.node("tail.end")


@pytest.mark.parametrize("replace, append, key", [
    ([("EI_y = 2e6", "EI_y = 2e6, EIy2 = 1")], "", "sections.s.stiffness: unknown key 'EIy2'"),
    ([("n_elem = 4", "n_elem = 4\ntwist = 0")], "", "beams.wing: unknown key 'twist'"),
    ([], "[wind]\nV = 1\n", "case file: unknown key 'wind'"),
    ([("end = [0.0, 4.0, 0.0]", "end = [0.0, 4.0]")], "", "beams.wing.end: expected numbers of shape (3,)"),
    ([("inertia = [0.1, 0.05, 0.05]", "inertia = [[1, 0], [0, 1]]")], "", "sections.s.inertia"),
    ([("mass_per_length = 2.0", "mass_per_length = nan")], "", "sections.s.mass_per_length: must be finite"),
    ([("end = [0.0, 4.0, 0.0]", "end = [0.0, inf, 0.0]")], "", "beams.wing.end: contains NaN or inf"),
    ([("GJ = 1e6", "GJ = -1e6")], "", "sections.s.stiffness.GJ: must be > 0"),
    ([("mass_per_length = 2.0", "mass_per_length = -1.0")], "", "sections.s.mass_per_length: must be >= 0"),
    ([("end = [0.0, 4.0, 0.0]", "end = [0.0, 0.0, 0.0]")], "", "beams.wing.end: zero-length beam"),
    ([("n_elem = 4", "n_elem = 0")], "", "beams.wing.n_elem: must be >= 1"),
    ([("n_elem = 4", 'n_elem = "4"')], "", "beams.wing.n_elem: expected an integer"),
    ([('node = "wing.end"', 'node = "wing.tip"')], "", "loads[0].node: beam 'wing' has no node 'tip'"),
    ([('node = "wing.end"', 'node = "wng.end"')], "", "loads[0].node: unknown beam 'wng'"),
    ([('nodes = ["wing.start"]', 'nodes = ["hub"]')], "", "boundary.nodes[0]: unknown point 'hub'"),
    ([("y_ref = [-1.0, 0.0, 0.0]\n", "")], "", "beams.wing.y_ref: missing required key"),
    ([('kind = "clamped"', 'kind = "pinned"')], "", "boundary.kind: must be one of"),
    ([('frame = "a"', 'frame = "b"')], "", "loads[0].frame: must be one of"),
    ([('section = "s"', 'section = "t"')], "", "beams.wing.section: unknown section 't'"),
    ([("y_ref = [-1.0, 0.0, 0.0]", "y_ref = [0.0, 2.0, 0.0]")], "", "beams.wing.y_ref: must not be zero or parallel"),
    ([("y_ref = [-1.0, 0.0, 0.0]", "y_ref = [0.0, 0.0, 0.0]")], "", "beams.wing.y_ref: must not be zero or parallel"),
    ([("points = { mid = 0.5 }", "points = { p = 0.3 }")], "", "beams.wing.points.p: fraction 0.3"),
    ([("inertia = [0.1, 0.05, 0.05]", "inertia = [0.1, 0.05, 0.05]\ncg = [0.5, 0.0]")], "",
     "sections.s.inertia: inertia about the reference line"),
    ([], '[study]\nrun = ["dynamic"]\n', "study.dynamic: missing required table"),
    ([], "[study.dynamic]\ndt = 0.0\nt_end = 1.0\n", "study.dynamic.dt: must be > 0"),
    ([], "[study.dynamic]\ndt = 0.1\nt_end = 1.0\nalpha = 0.5\n", "study.dynamic.alpha: Newmark damping"),
    ([], "[study.static]\nload_steps = true\n", "study.static.load_steps: expected an integer"),
    ([], "[study.simulate]\nredo_strong = 1\n", "study.simulate.redo_strong: expected true or false"),
    ([], "[study.simulate]\nload_jump = 0.0\n", "study.simulate.load_jump: must be > 0"),
    ([], '[case]\nunits = "imperial"\n', "case.units: must be one of 'SI'"),
    ([], '[histories.h]\nkind = "ramp"\n', "histories.h.duration: missing required key"),
    ([('force = [0.0, 0.0, 10.0]', 'force = [0.0, 0.0, 10.0]\nhistory = "h"')], "",
     "loads[0].history: unknown history 'h'"),
    ([], '[histories.h]\nkind = "table"\ntime = [0.0, 0.0]\nfactor = [0.0, 1.0]\n',
     "histories.h.time: times must be strictly increasing"),
    ([], '[gravity]\ng = [0.0, 0.0, "down"]\n', "gravity.g: expected numbers"),
    ([("[boundary]", "[boundaryy]")], "", "case file: unknown key 'boundaryy' (did you mean 'boundary'?)"),
])
def test_bad_input_names_the_key(replace, append, key):
    with pytest.raises(CaseError) as err:
        case_from(replace=replace, append=append)
    assert key in str(err.value)


def test_missing_boundary_and_bad_rectangle():
    no_boundary = [('[boundary]\nkind = "clamped"\nnodes = ["wing.start"]', "")]
    with pytest.raises(CaseError, match=r"^boundary: missing: the beam model needs it"):
        case_from(replace=no_boundary).beam_model()  # loads: no beam study asked for
    with pytest.raises(CaseError, match=r"^boundary: missing: study.run has 'static', which solves the beam"):
        case_from(replace=no_boundary, append='[study]\nrun = ["static"]\n')
    rect = 'solid_rectangle = { E = 7e10, nu = 0.3, G = 2e10, rho = 2700.0, width = 0.1, height = 0.05 }'
    with pytest.raises(CaseError, match=r"sections.r.solid_rectangle.G: give exactly one"):
        case_from(append=f"[sections.r]\n{rect}\n")
    with pytest.raises(CaseError, match=r"sections.s: give exactly one of"):
        case_from(replace=[("stiffness = {", "stiffness_matrix = [[1.0]]\nstiffness = {")])


def test_circular_beam_references_rejected():
    text = BASE.replace("start = [0.0, 0.0, 0.0]", 'start = "wing.end"')
    with pytest.raises(CaseError, match=r"beams.wing.start: circular beam references"):
        Case.from_string(text)


def test_invalid_toml_is_a_case_error():
    with pytest.raises(CaseError, match="not valid TOML"):
        Case.from_string("[beams\n")


def test_docs_example_loads():
    doc = (CASES.parent / "docs" / "case-file.md").read_text()
    example = doc.split("```toml\n")[-1].split("```")[0]
    case = Case.from_string(example)
    assert case.study.dynamic.alpha == 0.01 and case.beam_loads(0.5).dead_G[-1, 2] == pytest.approx(25.0)


def test_history_kinds():
    extra = """
[histories.s]
kind = "step"
start = 1.0
[histories.r]
kind = "ramp"
start = 1.0
duration = 2.0
[histories.c]
kind = "one_minus_cos"
start = 1.0
duration = 2.0
"""
    h = case_from(append=extra).histories
    t = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    np.testing.assert_allclose(h["s"].factor(t), [0, 1, 1, 1, 1])
    np.testing.assert_allclose(h["r"].factor(t), [0, 0, 0.5, 1, 1])
    np.testing.assert_allclose(h["c"].factor(t), [0, 0, 0.5, 1, 1], atol=1e-15)
    np.testing.assert_allclose(h["constant"].factor(t), 1.0)
    assert list(PARSERS) == list(HISTORY_KINDS)  # a parser for each history kind of the library


def test_beam_params_of_a_case():
    """Case.beam_params: the unscaled model, the case's loads, histories, engines and settings."""
    case = load_case(CASES / "frame_table1.toml")
    p = case.beam_params(0.01)
    assert p.free_flight and p.name == "frame_table1" and p.step_size == 0.01
    assert p.tip_node == case.loads[0].node == 4  # settings.tip_node: the first load's node
    assert p.loads == case.loads and p.histories is case.histories and p.sigma == case.structure.stiffness_scale
    np.testing.assert_array_equal(p.model.scaled(p.sigma).S, case.beam_model().S)
    assert p.newmark == case.study.dynamic.newmark()
    wing = load_case(CASES / "hale_wing.toml")
    q = wing.beam_params(0.02, tip="right_wing.end")
    assert q.tip_node == wing.node("right_wing.end") and not q.free_flight and not q.static_start.enabled
    assert (q.static_start.load_steps, q.static_start.newton.tol) == (wing.study.static.load_steps,
                                                                      wing.study.static.tolerance)
    assert q.newmark.newton.max_iter == 20  # [study.dynamic] defaults without one


def test_engine_thrust_is_a_follower_force_with_offset_moment():
    """An engine adds T d at its node and the moment offset x T d, in the node triad (follower)."""
    from sharpfmu.master.case import Case
    text = (CASES / "cantilever.toml").read_text() + """
[[engines]]
name = "prop"
node = "beam.end"
direction = [0.0, 2.0, 0.0]
offset = [0.0, 0.0, 0.5]
thrust = 10.0
"""
    case = Case.from_string(text)
    tip = case.node("beam.end")
    np.testing.assert_allclose(case.beam_loads(thrust=[20.0]).follower_B[tip], [0, 20, 0, -10, 0, 0])
    np.testing.assert_allclose(case.beam_loads().follower_B[tip], [0, 10, 0, -5, 0, 0])
    with pytest.raises(ValueError, match="direction"):
        Case.from_string(text.replace("[0.0, 2.0, 0.0]", "[0.0, 0.0, 0.0]"))
    with pytest.raises(ValueError, match="engines"):
        Case.from_string(text.replace('name = "prop"', 'name = "prop"\nrpm = 3'))


def test_base_case_is_merged_under_the_case(tmp_path):
    """``[case] base``: tables merge key by key, values and arrays of tables replace."""
    (tmp_path / "base.toml").write_text(BASE)
    (tmp_path / "derived.toml").write_text(
        '[case]\nbase = "base.toml"\nname = "derived"\n\n[sections.s]\nmass_per_length = 3.0\n\n'
        '[[loads]]\nnode = "wing.mid"\nframe = "a"\nforce = [0.0, 0.0, 5.0]\n')
    base, derived = load_case(tmp_path / "base.toml"), load_case(tmp_path / "derived.toml")
    assert derived.name == "derived"
    assert np.allclose(derived.beam_model().S, base.beam_model().S)                   # stiffness kept
    assert np.isclose(derived.beam_model().M_cs[0, 0, 0], 3.0)                        # mass replaced
    assert [load.node for load in derived.loads] == [derived.node("wing.mid")]        # loads replaced


def test_base_cycle_and_missing_base_are_case_errors(tmp_path):
    (tmp_path / "a.toml").write_text('[case]\nbase = "b.toml"\n')
    (tmp_path / "b.toml").write_text('[case]\nbase = "a.toml"\n')
    with pytest.raises(CaseError, match="cycle"):
        load_case(tmp_path / "a.toml")
    (tmp_path / "c.toml").write_text('[case]\nbase = "missing.toml"\n')
    with pytest.raises(CaseError, match="missing.toml: cannot read"):
        load_case(tmp_path / "c.toml")


def test_hale_doublet_cases_are_the_hale_with_the_figure_11_doublet():
    """hale_doublet.toml = hale.toml + the elevator doublet (5 deg, T = 1 s) + a trimmed
    simulate study; hale_doublet_rigid.toml = the same as a rigid body whose mass, cg and
    inertia are those of the beam model (regenerate with sharpfmu.master.analyses.mass_properties if it changes)."""
    from sharpfmu.master.analyses.mass_properties import mass_properties
    hale, doublet, rigid = (load_case(CASES / f"{n}.toml") for n in ("hale", "hale_doublet", "hale_doublet_rigid"))
    assert np.array_equal(doublet.structure.R0_a, hale.structure.R0_a)
    assert all(np.array_equal(a.xi_a, b.xi_a) for a, b in zip(doublet.surfaces, hale.surfaces))
    elevator = doublet.flight.controls[0].schedule
    assert (elevator.kind, elevator.start, elevator.duration) == ("doublet", 0.5, 1.0)
    assert np.isclose(np.degrees(elevator.amplitude), 5.0)
    assert doublet.study.run == ("simulate",) and doublet.study.simulate.start == "trim"
    props = mass_properties(hale.beam_model())
    body = rigid.flight.rigid_body
    assert rigid.flight.dynamics == "rigid" and rigid.study.simulate.start == "linear_trim"
    assert np.isclose(body.mass, props.mass) and np.allclose(body.cg_a, props.cg_a)
    assert np.allclose(body.J_cg_a, props.J_cg_a)
