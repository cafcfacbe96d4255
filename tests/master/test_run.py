"""sharpfmu run: the structural studies through the Python API and the CLI, results written as they go."""
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sharpfmu.beam.assembly import BeamSystem
from sharpfmu.beam.modal import modal_analysis
from sharpfmu.beam.solver import BeamSolver, NewmarkSettings, NewtonSettings
from sharpfmu.beam.state import BeamState
from sharpfmu.master.case import load_case
from sharpfmu.master.output.results import column_names, read_table
from sharpfmu.master.run import run_case
from sharpfmu.master.studies import dynamic
from sharpfmu.master.studies.context import RunError

CASES = Path(__file__).resolve().parents[2] / "cases"

# the cantilever of cases/cantilever.toml with a short dynamic study from its static state
SHORT_DYNAMIC = (CASES / "cantilever.toml").read_text().replace(
    'run = ["static", "modal"]', 'run = ["static", "modal", "dynamic"]') + """
[study.dynamic]
dt = 0.002
t_end = 0.02
alpha = 0.02
output_every = 2
"""

# a huge tip force switched on in step 4 (t = 0.007 s), 2 Newton iterations allowed: step 4 fails
FAILING = (CASES / "cantilever.toml").read_text().replace(
    'force = [0.0, 0.0, -100.0]', 'force = [0.0, 0.0, -1.0e7]\nhistory = "late"').replace(
    'run = ["static", "modal"]', 'run = ["dynamic"]') + """
[histories.late]
kind = "table"
time = [0.0, 0.0069, 0.007]
factor = [0.0, 0.0, 1.0]

[study.dynamic]
dt = 0.002
t_end = 0.02
tolerance = 1e-12
max_iterations = 2
"""


@pytest.fixture(scope="module")
def short_case(tmp_path_factory):
    path = tmp_path_factory.mktemp("case") / "short.toml"
    path.write_text(SHORT_DYNAMIC)
    return path


@pytest.fixture(scope="module")
def api_run(short_case, tmp_path_factory):
    return run_case(short_case, tmp_path_factory.mktemp("out"), plots=False)


def test_static_and_modal_match_the_library(api_run, short_case):
    """static.csv and modal.csv hold what BeamSolver.static and modal_analysis give directly."""
    case = load_case(short_case)
    s, m = case.study.static, case.study.modal
    solver = BeamSolver(case.beam_model())
    solver.static(case.beam_loads(), s.load_steps, NewtonSettings(s.tolerance, s.max_iterations))
    table, units = read_table(api_run.files["static"])
    assert units["R_a"] == "m" and units["Psi"] == "rad"
    np.testing.assert_allclose(table["R_a"], solver.state.R_a, rtol=0, atol=1e-12)
    np.testing.assert_allclose(table["Psi"], solver.state.Psi, rtol=0, atol=1e-12)
    assert m.about == "reference"
    modes = modal_analysis(BeamSystem(case.beam_model()), BeamState.reference(case.beam_model()), m.n_modes)
    freq, units = read_table(api_run.files["modal"])
    assert units["f"] == "Hz"
    np.testing.assert_allclose(freq["f"], modes.frequency_hz, rtol=1e-10)
    assert np.load(api_run.files["modal_shapes"])["shapes"].shape == (m.n_modes, case.structure.n_nodes, 6)


def test_dynamic_history_matches_the_library(api_run, short_case):
    """dynamic.csv: header with units, one row at t = 0 and one per output step, values of
    BeamSolver stepped from the static state by hand."""
    case = load_case(short_case)
    d = case.study.dynamic
    path = api_run.files["csv"]
    header = path.read_text().splitlines()[0].split(",")
    assert header == column_names(dynamic.COLUMNS)
    assert {"t [s]", "R_tip_G[3] [m]", "v_a[3] [m/s]", "omega_a[2] [rad/s]", "P_G[1] [kg m/s]",
            "H_G[2] [kg m^2/s]", "E_kin [J]", "newton_iterations [1]", "substeps [1]"} <= set(header)
    h, _ = read_table(path)
    assert len(h["t"]) == d.n_steps // d.output_every + 1
    solver = BeamSolver(case.beam_model(), settings=d.newmark())
    solver.static(case.beam_loads(), case.study.static.load_steps,
                  NewtonSettings(case.study.static.tolerance, case.study.static.max_iterations))
    solver.start(case.beam_loads(0.0))
    tip = case.node("beam.end")
    for k in range(1, d.n_steps + 1):
        solver.step(d.dt, case.beam_loads(k * d.dt))
        if k % d.output_every == 0:
            row = k // d.output_every
            assert h["t"][row] == pytest.approx(k * d.dt)
            np.testing.assert_allclose(h["R_tip_G"][row], solver.positions_G()[tip], rtol=0, atol=1e-12)
    assert np.all(h["newton_iterations"][1:] >= 1)


def test_cli_run_writes_results_and_plots(short_case, tmp_path):
    out = tmp_path / "out"
    p = subprocess.run([sys.executable, "-m", "sharpfmu.master.cli", "run", str(short_case), "--out", str(out),
                        "--t-end", "0.008"], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    for name in ("static.csv", "static.png", "modal.csv", "modal_shapes.npz", "modal.png", "dynamic.csv",
                 "dynamic.png", "dynamic_momenta.png", "dynamic_shapes.png", "dynamic_shapes.npz"):
        assert (out / name).stat().st_size > 0, name
    h, _ = read_table(out / "dynamic.csv")
    assert h["t"][-1] == pytest.approx(0.008) and len(h["t"]) == 3


def test_failing_step_exits_nonzero_and_keeps_rows(tmp_path):
    """Step 4 (t = 0.006 s) gets 1e7 N with 2 Newton iterations, also in every half step:
    the run stops naming the step and time, exit status 1, the 3 steps before are kept."""
    case = tmp_path / "failing.toml"
    case.write_text(FAILING)
    assert NewmarkSettings().max_halvings < 10   # halving the step does not rescue it
    out = tmp_path / "out"
    p = subprocess.run([sys.executable, "-m", "sharpfmu.master.cli", "run", str(case), "--out", str(out), "--quiet",
                        "--no-plots"], capture_output=True, text=True, timeout=120)
    assert p.returncode == 1
    assert "dynamic: step 4 of 10 (t = 0.006 s -> 0.008 s) failed" in p.stderr
    assert "Traceback" not in p.stderr
    h, _ = read_table(out / "dynamic.csv")
    np.testing.assert_allclose(h["t"], [0.0, 0.002, 0.004, 0.006])


def test_hdf5_history_equals_csv(api_run):
    """With h5py installed the history is also in dynamic.h5, one (rows, size) dataset per group."""
    h5py = pytest.importorskip("h5py")
    h, units = read_table(api_run.files["csv"])
    with h5py.File(api_run.files["h5"]) as f:
        for name, unit, size in dynamic.COLUMNS:
            assert f[name].attrs["unit"] == unit == units[name]
            np.testing.assert_array_equal(f[name][:].reshape(len(h["t"]), size), h[name].reshape(-1, size))


def test_each_study_returns_its_frozen_result_and_the_static_state_is_handed_on(tmp_path):
    """static -> modal about the static state: the runner hands the static result to the modal study
    (its mode shapes are about the static R_a); without 'static' first the modal study refuses."""
    import dataclasses
    path = tmp_path / "about_static.toml"
    path.write_text((CASES / "cantilever.toml").read_text().replace(
        'modal = { n_modes = 6 }', 'modal = { n_modes = 6, about = "static" }'))
    result = run_case(path, tmp_path / "out", plots=False)
    static, modal = result.results["static"], result.results["modal"]
    table, _ = read_table(static.files["static"])
    np.testing.assert_array_equal(table["R_a"], static.state.R_a)
    np.testing.assert_array_equal(np.load(modal.files["modal_shapes"])["R_a"], static.state.R_a)
    assert np.abs(static.state.R_a - load_case(path).beam_model().R0_a).max() > 1e-6  # a deformed state
    assert result.files == {**static.files, **modal.files}
    with pytest.raises(dataclasses.FrozenInstanceError):
        static.state = None
    with pytest.raises(RunError, match="about = 'static' needs 'static' before 'modal'"):
        run_case(path, tmp_path / "again", plots=False, kinds=("modal",))
