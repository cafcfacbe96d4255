"""A command imports only what it uses (issue 15 item 5, cold start): ``sharpfmu --help`` loads
no physics, reading a beam case neither the plots nor numba's kernels, and the FMUs' modules
neither the master nor fmpy (the units' independence is import-linter's contract).

Each scenario runs in a fresh interpreter and reads its ``sys.modules`` after each stage.
"""
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
# modules that cost seconds to import or to compile and that a beam case never needs
HEAVY = ("matplotlib", "numba", "fmpy", "scipy.fft", "sharpfmu.uvlm.lattice", "sharpfmu.uvlm.kernels",
         "sharpfmu.uvlm.solver", "sharpfmu.beam.kernels", "sharpfmu.common.crv_kernels")


def stages(*codes):
    """The set of modules in sys.modules after each piece of ``codes``, run in order in one
    fresh interpreter."""
    probe = "import json, sys\n" + "".join(f"{code}\nprint(json.dumps(sorted(sys.modules)))\n" for code in codes)
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True, cwd=ROOT)
    return [set(json.loads(line)) for line in out.stdout.splitlines() if line.startswith("[")]


@pytest.fixture(scope="module")
def cli_and_cases():
    """Modules after ``sharpfmu --help``, after reading the Table 1 frame (beams only) and
    importing the run module, and after reading a case with [[surfaces]]."""
    return stages("from sharpfmu.master.cli import main\ntry:\n    main(['--help'])\nexcept SystemExit:\n    pass",
                  f"from sharpfmu.master.case import load_case\nimport sharpfmu.master.run\n"
                  f"load_case({str(ROOT / 'cases' / 'frame_table1.toml')!r})",
                  f"load_case({str(ROOT / 'cases' / 'wing_tail.toml')!r})")


def test_cli_help_loads_no_physics(cli_and_cases):
    physics = ("sharpfmu.beam", "sharpfmu.uvlm", "sharpfmu.flightdyn", "sharpfmu.master.case", "scipy", *HEAVY)
    assert not {m for m in cli_and_cases[0] if m.startswith(physics)}


def test_reading_a_beam_case_loads_no_plots_no_kernels(cli_and_cases):
    assert cli_and_cases[1].isdisjoint(HEAVY), sorted(cli_and_cases[1] & set(HEAVY))


def test_a_case_with_surfaces_loads_the_lattice_on_demand(cli_and_cases):
    """The lazy import still happens where it is needed: the case's lattice is checked."""
    assert "sharpfmu.uvlm.lattice" in cli_and_cases[2] and "matplotlib" not in cli_and_cases[2]


def test_the_fmus_load_neither_the_master_nor_fmpy():
    """pythonfmu's slave base, not its builder: the FMU build (common.fmi.build) is the master's."""
    modules, = stages("import sharpfmu.flightdyn.fmu, sharpfmu.uvlm.fmu, sharpfmu.beam.fmu")
    assert not {m for m in modules if m.startswith(("sharpfmu.master", "fmpy", "matplotlib", "sharpfmu.common.fmi.build",
                                                    "sharpfmu.common.fmi.loader"))}
