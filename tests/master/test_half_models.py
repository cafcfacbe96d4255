"""Half models (``[aero] symmetry = true``, docs/case-file.md "Half models") against the full models.

Reference: the full model of the same symmetric vehicle in symmetric flight, whose solution is
symmetric about y_a = 0; the half model (half the lattice with its vortex images, half the beam
with symmetric boundary conditions, the members on the plane cut in half) must reproduce it on
y_a >= 0 to round-off. Cases: the HALE wing clamped at its root (cases/hale_wing.toml, coarse),
the free-flying coarse HALE (tests/master/coarse_cases.py) and its half (cases/hale_half.toml).
"""
import copy
import tomllib
from pathlib import Path

import numpy as np
import pytest

from sharpfmu.beam.assembly import BeamSystem
from sharpfmu.beam.solver import BeamSolver, NewmarkSettings, NewtonSettings
from sharpfmu.beam.state import BeamState
from sharpfmu.master.analyses.aeroelastic import AeroelasticSettings, case_uvlm, solve_static_aeroelastic, with_aero
from sharpfmu.master.analyses.trim import TrimProblem, trim
from sharpfmu.master.case import Case, CaseError, load_case
from sharpfmu.master.case.case import read_document
from coarse_cases import COARSE_HALE, COARSE_HALF_HALE

ROOT = Path(__file__).resolve().parents[2]
RTOL = 1e-10


def coarse_wing():
    """cases/hale_wing.toml with 4 elements a side, M = 4 and 10 wake rows, as a parsed document."""
    data = read_document(ROOT / "cases" / "hale_wing.toml")
    for side in ("left_wing", "right_wing"):
        data["beams"][side]["n_elem"] = 4
    data["surfaces"][0]["M"] = 4
    data["aero"]["wake_rows"] = 10
    return data


def half_wing(data):
    """The right half of the coarse wing document: no left beam, the surface from the root, symmetry."""
    data = copy.deepcopy(data)
    del data["beams"]["left_wing"]
    data["surfaces"][0]["nodes"] = ["root", "right_wing.end"]
    data["aero"]["symmetry"] = True
    return data


def right_nodes(case):
    """The root and the right wing's nodes, from the root out."""
    return [case.node("root")] + list(case.structure.beam_nodes["right_wing"][1:])


def test_clamped_static_aeroelastic_half_equals_full():
    """The HALE wing clamped at its root under gravity and the steady UVLM (nonlinear beam, sigma = 1:
    a 16 m semi-span bent by about 1 m): beam state, CL and lift of the half = the full's."""
    data = coarse_wing()
    out = []
    for case in (Case.from_dict(copy.deepcopy(data)), Case.from_dict(half_wing(data))):
        model = case.beam_model()
        uvlm, dt = case_uvlm(case)
        sol = solve_static_aeroelastic(BeamSystem(model), uvlm, case.beam_loads(), BeamState.reference(model), [], dt,
                                       AeroelasticSettings(load_steps=1, tolerance=1e-12, max_iterations=50))
        out.append((sol, sol.state.q[right_nodes(case)]))
    (full, q_full), (half, q_half) = out
    assert np.abs(q_full[:, 2] - q_full[0, 2]).max() > 0.5  # a bent wing, not the undeformed one
    assert np.abs(q_half - q_full).max() <= RTOL * np.abs(q_full).max()
    assert half.aero.CL[0] == pytest.approx(full.aero.CL[0], rel=RTOL)
    np.testing.assert_allclose(half.aero.F_total_G, full.aero.F_total_G, rtol=0,
                               atol=RTOL * np.abs(full.aero.F_total_G).max())


@pytest.fixture(scope="module")
def hale_pair(tmp_path_factory):
    """(full, half) coarse HALE cases: COARSE_HALE and COARSE_HALF_HALE."""
    folder = tmp_path_factory.mktemp("hale_pair")
    cases = []
    for name, text in (("full", COARSE_HALE), ("half", COARSE_HALF_HALE)):
        (folder / f"{name}.toml").write_text(text)
        cases.append(load_case(folder / f"{name}.toml"))
    return tuple(cases)


def test_half_hale_cuts_the_plane_members_in_half(hale_pair):
    """The half's mass is half the full's (the payload at the nose, nose, fuselage and fin on the
    plane halved); its beam keeps u_y, Psi_x, Psi_z of the plane nodes and v_y, omega_x, omega_z fixed."""
    full, half = hale_pair
    assert half.total_mass() == pytest.approx(0.5 * full.total_mass(), rel=1e-14)
    system = BeamSystem(half.beam_model(), free_flight=True)
    plane = half.beam_model().plane_nodes
    assert plane.size == 1 + 1 + 2 + 1  # root, nose, fuselage (2 elements), fin top
    n = half.structure.n_nodes
    assert system.n_dof == 6 * (n - 1) - 3 * (plane.size - 1) + 3


def test_free_flight_dynamics_half_equals_full(hale_pair):
    """The free HALE (sigma = 0.5) under gravity, 3 N of thrust per propeller and 50 N up at each wing
    tip, released from rest: 5 Newmark steps of 0.02 s of the beam alone (the rigid-body rows of
    Eq. 31 with the symmetric DOFs only): displacements and rotations of the half's nodes, v_a,
    omega_a and quat = the full's. Newton to 1e-9, so that the full's antisymmetric residue
    (omega_x, omega_z) is below RTOL: at the default 1e-6 it is what the iterations left,
    7e-11 (full Newton from each step) or 1.9e-10 (modified Newton from the previous step's
    tangent) of omega_y, measured."""
    states, names = [], ("root", "right_wing.end", "right_tail.end", "nose", "fin_top")
    settings = NewmarkSettings(newton=NewtonSettings(tol=1e-9))
    for case in hale_pair:
        solver = BeamSolver(case.beam_model(0.5), free_flight=True, settings=settings)
        tips = np.zeros((case.structure.n_nodes, 6))
        tips[[case.node(f"{side}_wing.end") for side in ("left", "right") if f"{side}_wing" in case.structure.beam_nodes], 2] = 50.0
        loads = with_aero(case.beam_loads(thrust=[3.0] * len(case.engines)), tips)
        solver.start(loads)
        for _ in range(5):
            solver.step(0.02, loads)
        nodes = [case.node(r) for r in names]
        u = solver.state.q[nodes] - np.hstack([case.structure.R0_a[nodes], np.zeros((len(nodes), 3))])
        states.append((u, solver.state.frame))
    (u_full, f), (u_half, h) = states
    assert np.abs(u_full[1, 2] - u_full[0, 2]) > 0.01  # the wing bends
    assert np.abs(u_half - u_full).max() <= RTOL * np.abs(u_full).max()
    for name in ("v_a", "omega_a", "quat"):
        a, b = getattr(f, name), getattr(h, name)
        assert np.abs(a).max() > 0 and np.abs(a - b).max() <= RTOL * np.abs(a).max(), name


def test_trim_residual_of_the_half_equals_the_full(hale_pair):
    """The trim's residual (net load of the free aircraft over the whole weight) and static
    aeroelastic state at the same (alpha, delta, T), nonlinear beam at sigma = 0.5: the half's = the
    full's (the full's fin, in the plane, carries no load in symmetric flight)."""
    full, half = hale_pair
    x = np.array([0.13, -0.35, 3.5])
    tight = AeroelasticSettings(tolerance=1e-12, load_steps=1, max_iterations=50)  # converged to round-off
    out = [TrimProblem(case, 0.5, case.study.trim, tight).evaluate(x, linear=False) for case in hale_pair]
    (R_full, s_full), (R_half, s_half) = out
    assert np.abs(R_full).max() > 1e-3  # off the trim: a residual to compare
    np.testing.assert_allclose(R_half, R_full, rtol=0, atol=RTOL * np.abs(R_full).max())
    tip = full.node("right_wing.end"), half.node("right_wing.end")
    assert s_half.state.q[tip[1]] == pytest.approx(s_full.state.q[tip[0]], rel=RTOL, abs=RTOL)
    assert s_half.aero.CL[0] == pytest.approx(s_full.aero.CL[0], rel=RTOL)


@pytest.mark.slow
def test_trim_of_the_half_equals_the_full(hale_pair):
    """Nonlinear trims at sigma = 0.5 (tolerance 1e-5 of the weight): alpha, elevator, thrust, CL,
    lift and weight of the half = the full's to the trim tolerance (measured: 2e-9, 2e-9, 1e-7,
    1.4e-9, 1.4e-9, 1.5e-16 relative)."""
    results = [trim(TrimProblem(case, 0.5, case.study.trim, case.study.static_aeroelastic)) for case in hale_pair]
    full, half = results
    for name in ("alpha", "delta", "T", "CL", "lift", "weight", "z_tip"):
        assert getattr(half, name) == pytest.approx(getattr(full, name), rel=1e-6), name


@pytest.mark.parametrize("edit, match", [
    (lambda d: d["aero"].update(beta=0.01), "aero.symmetry: beta"),
    (lambda d: (d.update(coarse_wing()), d["aero"].update(symmetry=True)), "surface 'wing' reaches y_a"),
    (lambda d: d["beams"].update(left_wing={"start": "root", "end": [0.0, -1.0, 0.0], "n_elem": 1,
                                            "section": "wing", "y_ref": [1.0, 0.0, 0.0]}), "node .* < 0"),
    (lambda d: d["boundary"].update(nodes=["right_wing.end"]), "clamped node"),
    (lambda d: d.update(loads=[{"node": "root", "frame": "a", "force": [0.0, 5.0, 0.0]}]), "lateral part"),
    (lambda d: d["gravity"].update(g=[0.0, 1.0, -9.8]), "gravity"),
    (lambda d: d["aero"].update(gust={"amplitude": 1.0, "direction": [0.0, 1.0, 1.0]}), "gust"),
    (lambda d: d["study"].update(aero_steady={"beta": [0.0, 0.1]}), "aero_steady.beta"),
    (lambda d: d["study"].update(aero_unsteady={"t_end": 1.0, "pitch": {"amplitude": 0.01, "frequency": 1.0,
                                                                        "axis": [1.0, 0.0, 0.0]}}), "pitch"),
    (lambda d: d["study"].update(run=["flutter"], flutter={"speeds": [10.0, 20.0]}), "flutter"),
])
def test_bad_half_model_is_one_line_naming_the_key(edit, match):
    data = half_wing(coarse_wing())
    edit(data)
    with pytest.raises(CaseError, match=match) as info:
        Case.from_dict(data)
    assert str(info.value).startswith("aero.symmetry: ") and "\n" not in str(info.value)


def test_shipped_half_hale_reads():
    case = load_case(ROOT / "cases" / "hale_half.toml")
    assert case.symmetry and [s.name for s in case.surfaces] == ["wing", "tail"]
    assert tomllib.loads((ROOT / "cases" / "hale_half.toml").read_text())["aero"]["symmetry"] is True


SIMULATE = '''steady_start = true
alpha = 0.1
free_wake = true
[controls.elevator]
schedule = "doublet"
amplitude = 0.05
duration = 0.06
[study]
simulate = { dt = 0.02, t_end = 0.1 }
dynamic = { dt = 0.02, t_end = 0.1, tolerance = 1e-11 }
'''


@pytest.mark.slow
def test_simulate_through_the_fmus_half_equals_full(tmp_path):
    """`sharpfmu simulate`'s study on the built FMUs (beam, uvlm, flightdyn read the key from their
    documents): the coarse HALE released at alpha = 0.1 from the free-wake steady start with an
    elevator doublet, 5 Gauss-Seidel steps of 0.02 s: frame motion, resultants and the right-side nodes
    of the half = the full's (Newton to 1e-11; at dt = 0.1 s the full and the half halve their
    Newmark steps differently, 8 vs 9 substeps, and differ by that discretisation, 3 % in v_a)."""
    from sharpfmu.master.output.results import read_table
    from sharpfmu.master.studies.simulate import simulate
    rows = []
    for name, text in (("full", COARSE_HALE), ("half", COARSE_HALF_HALE)):
        path = tmp_path / f"{name}.toml"
        path.write_text(text.replace("[aero]\n", "[aero]\n" + SIMULATE.split("[controls")[0], 1)
                        + "[controls" + SIMULATE.split("[controls")[1])
        case = load_case(path)
        history, _ = read_table(simulate(path, tmp_path / name, plots_on=False, vtk_every=0).files["csv"])
        nodes = [case.node(r) for r in ("root", "right_wing.end", "right_tail.end", "nose")]
        rows.append((history, history["R_a"].reshape(len(history["t"]), -1, 3)[:, nodes]))
    (full, R_full), (half, R_half) = rows
    assert np.abs(R_full[-1] - R_full[0]).max() > 0.01 and np.abs(full["omega_a"][:, 1]).max() > 0.1
    assert np.abs(R_half - R_full).max() <= RTOL * np.abs(R_full).max()
    for name in ("F_total_G", "M_total_G", "v_a", "omega_a", "quat", "p_G", "CL"):
        scale = np.abs(full[name][:, :half[name].shape[1]]).max()
        assert np.abs(half[name] - full[name][:, :half[name].shape[1]]).max() <= RTOL * scale, name

