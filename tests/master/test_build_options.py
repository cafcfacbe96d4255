"""What a command builds its FMUs from (sharpfmu.master.build): ``sharpfmu simulate --dt`` and
``--tip`` reach the FMUs (their DefaultExperiment step, the uvlm's wake panels, the beam's R_tip
node); FMUs built from the same case and options are reused, from anything else rebuilt; a
command reads its case file once."""
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description

from sharpfmu.master import cli
from sharpfmu.master.build import build_case
from sharpfmu.master.case import case as case_module, load_case
from sharpfmu.master.output.results import read_table

ROOT = Path(__file__).resolve().parents[2]
WING_TAIL = ROOT / "cases" / "wing_tail.toml"
CANTILEVER = ROOT / "cases" / "cantilever.toml"
TIP = "left_wing.end"  # not the case's default R_tip node (no loads: the last node)


def step_size(fmu):
    return float(read_model_description(str(fmu)).defaultExperiment.stepSize)


def simulate(out, *options):
    status = cli.main(["simulate", str(WING_TAIL), "--out", str(out), "--fmus", str(out.parent / "fmus"),
                       "--t-end", "0.01", "--quiet", "--no-plots", *options])
    assert status == 0
    return read_table(out / "simulation.csv")[0]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Three simulate runs into one FMU folder: --dt 0.0025 --tip TIP, the same again, then the
    case's own dt and tip; the FMUs' step sizes and modification times after each."""
    where = tmp_path_factory.mktemp("options")
    fmus = where / "fmus"
    seen = []
    for k, options in enumerate((("--dt", "0.0025", "--tip", TIP), ("--dt", "0.0025", "--tip", TIP), ())):
        table = simulate(where / f"run{k}", *options)
        seen.append({"table": table, "folder": fmus, "steps": {u: step_size(fmus / f"{u}.fmu") for u in ("beam", "uvlm")},
                     "mtimes": {u: (fmus / f"{u}.fmu").stat().st_mtime_ns for u in ("beam", "uvlm")}})
    return seen


def test_dt_reaches_the_fmus(runs):
    """The FMUs run with --dt were built with it (DefaultExperiment; 4 steps to 0.01 s); without it,
    with the case's [study.dynamic] dt = 0.005."""
    assert runs[0]["steps"] == {"beam": 0.0025, "uvlm": 0.0025}
    assert len(runs[0]["table"]["t"]) == 5
    assert runs[2]["steps"] == {"beam": 0.005, "uvlm": 0.005}


def test_tip_reaches_the_beam_fmu(runs):
    """R_tip at t = 0 is the named node's undeformed position, not the default node's."""
    case = load_case(WING_TAIL)
    R0 = case.structure.R0_a
    for run, node in ((runs[0], case.node(TIP)), (runs[2], case.structure.n_nodes - 1)):
        R_tip = run["table"]["R_tip_a"][0]
        np.testing.assert_allclose(R_tip, R0[node], atol=1e-12)
    assert case.node(TIP) != case.structure.n_nodes - 1


def test_fmus_built_from_the_same_are_reused_and_others_rebuilt(runs):
    assert runs[1]["mtimes"] == runs[0]["mtimes"]
    assert all(runs[2]["mtimes"][u] != runs[0]["mtimes"][u] for u in ("beam", "uvlm"))


def test_a_changed_case_rebuilds_only_the_units_it_changes(runs, tmp_path):
    """Into the FMU folder of the runs (last built from wing_tail as it is): a case that merges
    wing_tail as its base and changes only the air density rebuilds the uvlm and keeps the beam."""
    fmus = runs[2]["folder"]
    case = tmp_path / "denser.toml"
    case.write_text(f'[case]\nbase = "{WING_TAIL.as_posix()}"\nname = "wing_tail"\n'
                    f'[aero]\nrho = {1.1 * load_case(WING_TAIL).aero.rho!r}\n')
    build_case(case, fmus, reuse=True)
    after = {u: (fmus / f"{u}.fmu").stat().st_mtime_ns for u in ("beam", "uvlm")}
    assert after["beam"] == runs[2]["mtimes"]["beam"] and after["uvlm"] != runs[2]["mtimes"]["uvlm"]


def test_a_command_reads_its_case_file_once(tmp_path, monkeypatch):
    reads = []
    read = case_module.read_document
    monkeypatch.setattr(case_module, "read_document", lambda path, *a: reads.append(path) or read(path, *a))
    assert cli.main(["build", str(CANTILEVER), "--out", str(tmp_path), "--tip", "beam.end"]) == 0
    assert reads == [CANTILEVER]
