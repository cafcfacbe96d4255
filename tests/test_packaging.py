"""The distribution installs one import namespace, ``sharpfmu``, and nothing generic at top level.

An FMU runs inside someone else's FMI host interpreter: a top-level ``master`` or ``fmus``
package there would shadow (or be shadowed by) the host's own modules.
"""
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_wheel_holds_only_the_sharpfmu_package(tmp_path):
    """The built wheel's top-level entries are the package and its metadata, nothing else
    (built from a copy of the project files, so that the build leaves nothing in the clone)."""
    project = tmp_path / "project"
    shutil.copytree(ROOT / "src", project / "src", ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, project / name)
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", str(project), "-w", str(tmp_path)],
                   check=True, capture_output=True, text=True, cwd=tmp_path)
    wheel, = tmp_path.glob("sharpfmu-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    top = {n.split("/")[0] for n in names}
    assert top == {"sharpfmu", next(t for t in top if t.endswith(".dist-info"))}
    assert "sharpfmu/beam/fmu.py" in names and "sharpfmu/master/cli.py" in names


def test_only_sharpfmu_imports_outside_the_source_tree(tmp_path):
    """From a folder outside the clone: the generic names of the old layout are gone."""
    probe = ("import importlib.util as u, sharpfmu.master.cli, sharpfmu.beam.fmu;"
             "print([u.find_spec(n) is None for n in ('master', 'fmus', 'beam', 'uvlm', 'flightdyn', 'common')])")
    out = subprocess.run([sys.executable, "-c", probe], cwd=tmp_path, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == str([True] * 6)
