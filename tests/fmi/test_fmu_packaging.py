"""What an FMU carries and how it meets a host (docs/fmi.md "Use these FMUs in your FMI tool"):
the unit's code bundled and run without sharpfmu installed, a missing dependency named in one
message without debug logging, a wrong GUID refused, a resource path with non-ASCII characters,
and a process that instantiates an FMU again and again exits cleanly (pythonfmu 0.7.0 used to
corrupt the heap there: entry_point.give_back_references)."""
import json
from pathlib import Path
import subprocess
import sys
import sysconfig
import zipfile

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
import numpy as np
import pytest

from fmi_helpers import LogCapture
from sharpfmu.common.fmi import entry_point, loader
from sharpfmu.master.build import build_case

ROOT = Path(__file__).resolve().parents[2]
SITE = Path(sysconfig.get_paths()["purelib"])
STEPS = 3


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    return build_case(ROOT / "cases" / "wing_tail.toml", tmp_path_factory.mktemp("packaging"))


def python_without(tmp_path, *hidden):
    """(argv prefix, env) of this interpreter seeing the packages of this environment but
    ``hidden`` ones and sharpfmu: -S skips site (and so the editable install's .pth files),
    PYTHONPATH is a folder of links to everything else in site-packages."""
    view = tmp_path / "site"
    view.mkdir()
    for entry in SITE.iterdir():
        name = entry.name.split("-")[0].lower()
        if entry.suffix != ".pth" and not entry.name.startswith("__editable__") and name not in hidden:
            (view / entry.name).symlink_to(entry)
    return [sys.executable, "-S"], {"PYTHONPATH": str(view), "PATH": "/usr/bin:/bin"}


_RUN = """
import json, sys
from fmpy import simulate_fmu
names = json.loads(sys.argv[3])
r = simulate_fmu(sys.argv[1], stop_time=float(sys.argv[2]), output=names)
print(json.dumps({"values": [float(r[n][-1]) for n in names],
                  "sharpfmu": [m.__path__[0] for k, m in sys.modules.items() if k == "sharpfmu"]}))
"""


def test_record_lists_the_bundled_code_its_digest_and_the_guid(built):
    with zipfile.ZipFile(built["uvlm"]) as z:
        record = json.loads(z.read(f"resources/{entry_point.RECORD}"))
        names = set(z.namelist())
        guid = read_model_description(built["uvlm"]).guid
        config = z.read(f"{loader.PLATFORM}/{loader.CONFIG}").decode()
    assert record["packages"] == ["common", "uvlm"] and record["guid"] == guid
    assert f"guid={guid}" in config.splitlines()
    assert "resources/python/sharpfmu/uvlm/lattice.py" in names and "resources/python/sharpfmu/common/ports.py" in names
    assert not any(n.startswith(("resources/python/sharpfmu/master", "resources/python/sharpfmu/beam")) for n in names)
    assert {"resources/requirements.txt", "documentation/index.html", f"{loader.PLATFORM}/{loader.IMPL}"} <= names
    assert record["digests"] == entry_point.code_digests(ROOT / "src" / "sharpfmu", record["packages"])


def test_fmu_runs_its_bundled_code_without_sharpfmu_installed(built, tmp_path):
    names = ["F_total_G[3]", "M_total_G[2]"]
    prefix, env = python_without(tmp_path)
    run = subprocess.run([*prefix, "-c", "import sharpfmu"], env=env, capture_output=True, text=True)
    assert run.returncode != 0 and "No module named 'sharpfmu'" in run.stderr
    run = subprocess.run([*prefix, "-c", _RUN, str(built["uvlm"]), "0.015", json.dumps(names)], env=env,
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    isolated = json.loads(run.stdout.splitlines()[-1])
    assert isolated["sharpfmu"][0].endswith("resources/python/sharpfmu")  # the FMU's own copy
    run = subprocess.run([sys.executable, "-c", _RUN, str(built["uvlm"]), "0.015", json.dumps(names)],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    installed = json.loads(run.stdout.splitlines()[-1])
    assert installed["sharpfmu"][0] == str(ROOT / "src" / "sharpfmu")  # same digest: the installed code
    assert isolated["values"] == installed["values"] and np.all(np.abs(installed["values"]) > 0)


_UNITS_IN_ONE_PROCESS = """
import json, math, sys
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
finite = {}
for path in sys.argv[1:]:
    md = read_model_description(path)
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), instanceName=md.modelName,
                      modelIdentifier=md.coSimulation.modelIdentifier)
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    slave.doStep(0.0, 0.005)
    outputs = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    finite[md.modelName] = all(math.isfinite(x) for x in slave.getReal(outputs))
print(json.dumps({"finite": finite, "files": {k: m.__file__ for k, m in sys.modules.items()
                                               if k in ("sharpfmu", "sharpfmu.common", "sharpfmu.beam", "sharpfmu.uvlm")}}))
"""


@pytest.mark.slow
def test_the_units_of_one_build_share_a_process_without_sharpfmu_installed(built, tmp_path):
    """The beam and the uvlm FMU in one Python without sharpfmu: the first bundle imported is the
    process's sharpfmu (and common); the uvlm, which that bundle lacks, comes from its own. Slow:
    both bundles compile their numba kernels (about 4 min on the busy machine)."""
    prefix, env = python_without(tmp_path)
    run = subprocess.run([*prefix, "-c", _UNITS_IN_ONE_PROCESS, str(built["beam"]), str(built["uvlm"])], env=env,
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    got = json.loads(run.stdout.splitlines()[-1])
    assert set(got["finite"].values()) == {True}, got
    beam_root, uvlm_root = (Path(got["files"][f"sharpfmu.{unit}"]).parent.parent for unit in ("beam", "uvlm"))
    assert got["files"]["sharpfmu.common"].startswith(str(beam_root))  # the beam's bundle came first
    assert beam_root != uvlm_root and str(uvlm_root).endswith("resources/python/sharpfmu")


def test_a_missing_dependency_is_named_without_debug_logging(built, tmp_path):
    prefix, env = python_without(tmp_path, "numba")
    script = ("import sys\nfrom fmpy import simulate_fmu\nsimulate_fmu(sys.argv[1], stop_time=0.01, "
              "logger=lambda *a: print('LOG', a[2], a[4].decode().replace(chr(10), ' | ')))")
    run = subprocess.run([*prefix, "-c", script, str(built["uvlm"])], env=env, capture_output=True, text=True,
                         timeout=300)
    assert run.returncode != 0 and "Failed to instantiate" in run.stderr
    logged = [line for line in run.stdout.splitlines() if line.startswith("LOG")]
    assert len(logged) == 1, run.stdout
    assert "Python package 'numba'" in logged[0] and "pip install -r" in logged[0]
    assert logged[0].split()[1] == "4"  # fmi2Fatal


def instantiate(fmu, unzip_dir, guid=None, callbacks=None):
    md = read_model_description(fmu)
    slave = FMU2Slave(guid=guid or md.guid, unzipDirectory=str(unzip_dir), instanceName="probe",
                      modelIdentifier=md.coSimulation.modelIdentifier)
    slave.instantiate(callbacks=callbacks)
    return slave


def test_a_wrong_guid_is_refused_with_a_message(built):
    log = LogCapture()
    with pytest.raises(Exception, match="Failed to instantiate"):
        instantiate(built["uvlm"], extract(built["uvlm"]), guid="{00000000-0000-0000-0000-000000000000}",
                    callbacks=log.callbacks)
    assert len(log.messages) == 1 and "GUID '{00000000" in log.messages[0]
    assert read_model_description(built["uvlm"]).guid in log.messages[0]


def test_fmu_unpacked_under_a_non_ascii_path_runs(built, tmp_path):
    folder = tmp_path / "vol d'essai é ü 試験"
    extract(built["uvlm"], str(folder))
    slave = instantiate(built["uvlm"], folder)  # fmpy passes a percent-encoded file URI
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    slave.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.005)
    slave.terminate()
    slave.freeInstance()


_REPEAT = """
import sys
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
path, n = sys.argv[1], int(sys.argv[2])
md = read_model_description(path)
unzipped = extract(path)
slaves = []
for k in range(n):
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, instanceName=f"i{k}",
                      modelIdentifier=md.coSimulation.modelIdentifier)
    slave.instantiate()
    slaves.append(slave)
for slave in slaves:
    slave.freeInstance()
print("done")
"""


@pytest.mark.slow
def test_a_process_instantiating_an_fmu_repeatedly_exits_cleanly(built):
    """Three instances of one FMU in a process: with pythonfmu 0.7.0's over-release of the entry
    namespace this ended in "corrupted double-linked list" (exit -6) at every run. Slow, not
    default; a rarer abort remained (once in CI's fresh clone, 0 of about 50 runs here): its
    likely cause, pythonfmu's exit handlers writing into freed memory, is tested in every run
    by test_fmi_exit.py (docs/fmi.md known limits)."""
    for fmu in (built["beam"], built["uvlm"]):
        run = subprocess.run([sys.executable, "-c", _REPEAT, str(fmu), "3"], capture_output=True, text=True,
                             timeout=300)
        assert (run.returncode, run.stdout.strip()) == (0, "done"), run.stderr[-2000:]


def test_loader_decodes_the_uri_checks_the_guid_and_finds_its_python(built):
    """The loader's sharpfmu-loader.txt names the libpython of this interpreter and its site
    directories (what a C/C++ host needs)."""
    text = loader.config_text("g")
    lines = dict(line.split("=", 1) for line in text.splitlines() if not line.startswith("init="))
    assert lines["guid"] == "g" and lines["home"] == sys.base_prefix
    assert Path(lines["libpython"]).exists()
    assert f"site.addsitedir({str(SITE)!r})" in text
