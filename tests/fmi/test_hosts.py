"""The HALE FMUs (cases/hale_doublet.toml) in other FMI hosts (docs/fmi.md, table of hosts):
the ecos command-line simulator, a C++ program with no Python inside, runs the SSP to 1 s with
no LD_PRELOAD or PYTHONHOME and gives our master's Jacobi results to 1e-12 (``--noParallel``:
the same bits as its parallel mode, docs/fmi.md known limits); libcosim
and fmpy processes running the SSP all exit 0 (slow)."""
import csv
from pathlib import Path
import subprocess
import sys

import numpy as np
import pytest

from fmi_helpers import ecos_command
from sharpfmu.master.build import build_case
from sharpfmu.master.cosim.ssp import PARAMETER_SET, step_size, write_ssp
from sharpfmu.master.cosim.system import CoupledSystem

ROOT = Path(__file__).resolve().parents[2]
UNITS = ("beam", "uvlm", "flightdyn")
T_END = 1.0


@pytest.fixture(scope="module")
def hale(tmp_path_factory):
    return build_case(ROOT / "cases" / "hale_doublet.toml", tmp_path_factory.mktemp("hale"))


def rows(path):
    with open(path) as f:
        table = list(csv.reader(f))
    return table[0], np.array(table[1:], dtype=float)


@pytest.mark.slow  # about 25 s idle; the closed-loop ecos test (tests/master/test_closed_loop.py) runs the same command line by default
def test_ecos_command_line_runs_the_hale_ssp_as_our_master(hale, tmp_path):
    dt = step_size(hale["ssp"])
    fmus = {u: hale[u] for u in UNITS}
    ssp = write_ssp(tmp_path / "hale.ssp", fmus, dt,
                    start={u: {"results_csv": str(tmp_path / "ecos" / f"{u}.csv")} for u in UNITS})
    ecos, env = ecos_command(tmp_path)
    run = subprocess.run([str(ecos), "simulate", "--path", str(ssp), "--stopTime", repr(T_END + dt / 2), "--stepSize",
                          repr(dt), "--noCsv", "--noParallel", "--parameterSet", PARAMETER_SET, "-l", "warn"],
                         cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, (run.stdout + run.stderr)[-3000:]
    steps = int(round(T_END / dt))
    times = rows(tmp_path / "ecos" / "beam.csv")[1][:, 0]  # ecos counts time in integer nanoseconds
    np.testing.assert_allclose(times, np.arange(steps + 1) * dt, rtol=0, atol=1e-12)
    with CoupledSystem(fmus, "jacobi", predictor=False,
                       start={u: {"results_csv": str(tmp_path / "master" / f"{u}.csv")} for u in UNITS}) as system:
        for t in times[:-1]:  # the same communication points (k * dt differs in the last bit)
            system.step(t, dt)
    for unit in UNITS:
        names, by_ecos = rows(tmp_path / "ecos" / f"{unit}.csv")
        names_master, by_master = rows(tmp_path / "master" / f"{unit}.csv")
        assert names == names_master and by_ecos.shape == (steps + 1, len(names))
        scale = np.maximum(np.abs(by_master).max(axis=0), 1.0)
        np.testing.assert_allclose(by_ecos / scale, by_master / scale, rtol=0, atol=1e-12, err_msg=unit)
    assert np.abs(by_master[-1, 1:]).max() > 0


_LIBCOSIM = """
import sys
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
log_output_level(CosimLogLevel.ERROR)
ex = CosimExecution.from_ssp_file(sys.argv[1], step_size=int(sys.argv[2]))
assert ex.step(int(sys.argv[3]))
print("done")
"""

_FMPY = """
import sys
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
dt, steps = float(sys.argv[2]), int(sys.argv[3])
slaves = []
for path in sys.argv[1].split(","):
    md = read_model_description(path)
    s = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), instanceName=md.modelName,
                  modelIdentifier=md.coSimulation.modelIdentifier)
    s.instantiate(); s.setupExperiment(startTime=0.0); s.enterInitializationMode(); s.exitInitializationMode()
    slaves.append(s)
for k in range(steps):
    for s in slaves:
        s.doStep(currentCommunicationPoint=k * dt, communicationStepSize=dt)
for s in slaves:
    s.terminate(); s.freeInstance()
print("done")
"""


def run_processes(hale, n):
    dt = step_size(hale["ssp"])
    commands = [[sys.executable, "-c", _LIBCOSIM, str(hale["ssp"]), str(int(round(dt * 1e9))), "2"],
                [sys.executable, "-c", _FMPY, ",".join(str(hale[u]) for u in UNITS), repr(dt), "2"]]
    for command in commands:
        codes = [subprocess.run(command, capture_output=True, text=True, timeout=300) for _ in range(n)]
        assert [(c.returncode, c.stdout.strip()[-4:]) for c in codes] == [(0, "done")] * n, \
            [c.stderr[-500:] for c in codes if c.returncode]


@pytest.mark.slow
def test_ten_libcosim_and_ten_fmpy_processes_exit_cleanly(hale):
    """Issue 11: 3 of 14 libcosim runs of the HALE SSP used to abort at exit (exit 134). Slow,
    not default (20 processes); the likely cause of the rarer abort that remained, pythonfmu's
    exit handlers writing into freed memory, is tested in every run by test_fmi_exit.py
    (docs/fmi.md, known limits)."""
    run_processes(hale, 10)
