"""examples/: the plain-fmpy coupling script and the libcosim SSP script run on a freshly
built case; the fmpy script (staggered, no predictor) agrees with sharpfmu.master.cosim.system."""
from pathlib import Path
import re
import subprocess
import sys

import numpy as np
import pytest

from sharpfmu.master.build import build_case
from sharpfmu.master.cosim.system import CoupledSystem

ROOT = Path(__file__).resolve().parents[2]
STEPS = 6


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    return build_case(ROOT / "cases" / "wing_tail.toml", tmp_path_factory.mktemp("examples"))


def run_example(script, *args):
    """stdout of an example script; its R_tip_G line as an array."""
    run = subprocess.run([sys.executable, str(ROOT / "examples" / script), *map(str, args)], capture_output=True,
                         text=True, timeout=120, cwd=ROOT)
    assert run.returncode == 0, run.stderr[-2000:]
    return np.array([float(x) for x in re.search(r"R_tip_G = \[(.*)\]", run.stdout)[1].split(",")])


def test_fmpy_script_agrees_with_the_master(built):
    tip = run_example("fmpy_coupling.py", Path(built["beam"]).parent, "--steps", STEPS)
    with CoupledSystem({u: built[u] for u in ("beam", "uvlm")}, "gauss-seidel", predictor=False) as system:
        for k in range(STEPS):
            system.step(k * 0.005, 0.005)
        expected = system.outputs()["beam"]["R_tip_G"]
    np.testing.assert_allclose(tip, expected, rtol=1e-12, atol=1e-14)


def test_libcosim_script_runs_the_ssp_file(built):
    tip = run_example("libcosim_ssp.py", built["ssp"], "--steps", STEPS)
    assert np.all(np.isfinite(tip)) and abs(tip[2]) > 1e-6


def test_libcosim_runs_all_three_fmus_of_the_hale(tmp_path):
    """beam, uvlm and flightdyn of the free-flying HALE in one libcosim process from its SSP file."""
    built = build_case(ROOT / "cases" / "hale.toml", tmp_path)
    assert {"beam", "uvlm", "flightdyn", "ssp"} <= set(built)
    run = subprocess.run([sys.executable, str(ROOT / "examples" / "libcosim_ssp.py"), str(built["ssp"]),
                          "--steps", "3"], capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert run.returncode == 0, run.stderr[-2000:]
    tip = np.array([float(x) for x in re.search(r"R_tip_G = \[(.*)\]", run.stdout)[1].split(",")])
    v_G = np.array([float(x) for x in re.search(r"v_G = \[(.*)\]", run.stdout)[1].split(",")])
    assert np.all(np.isfinite(tip)) and np.all(np.isfinite(v_G))
