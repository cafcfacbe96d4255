"""What the entry module of every sharpfmu FMU runs: the choice of the code, the slave class.

``sharpfmu.common.fmi.build`` copies this file into the FMU's resources/ beside the entry
module (the module pythonfmu imports: one call of ``entry_class``). The FMU carries the code of
its unit in resources/python/sharpfmu (``sharpfmu/__init__.py``, ``common`` and the unit's
package; ``sharpfmu.json`` lists them with a digest of their sources). At instantiation:

* a ``sharpfmu`` already imported in the process, or installed, whose sources of those
  packages have the recorded digest is the same code: it is used (its numba cache is warm);
* otherwise the bundled copy is put first on sys.path and imported;
* a process that already imported a *different* sharpfmu keeps it (one package of a name
  per process): the FMU then logs a warning naming both versions.

A missing dependency (numpy, scipy, numba, ...) fails fmi2Instantiate with one message that
names the package and the pip command for resources/requirements.txt. This module imports
nothing of sharpfmu itself: it runs before the choice. A front module takes the entry module's
place for pythonfmu (``front_module``).
"""
import ctypes
import hashlib
from importlib import import_module, util
import json
from pathlib import Path
import sys
from types import ModuleType

RECORD = "sharpfmu.json"  # in resources/: version, packages, digest, guid
BUNDLE = "python"  # resources/python/sharpfmu: the bundled code
REQUIREMENTS = "requirements.txt"
RESERVE = 8  # references of the front's namespace pythonfmu may take (2 per instantiation)


def code_digest(root: Path, packages) -> str:
    """sha256 of the Python sources of ``packages`` (sub-packages of the sharpfmu package at
    ``root``) and of ``root/__init__.py``, with their relative paths."""
    files = [root / "__init__.py"] + sorted(f for p in packages for f in (root / p).rglob("*.py"))
    h = hashlib.sha256()
    for f in files:
        if f.is_file():
            h.update(f.relative_to(root).as_posix().encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()


def choose_code(resources: Path) -> list:
    """Make ``import sharpfmu`` give this FMU's code; returns the warnings to log."""
    record = json.loads((resources / RECORD).read_text())
    packages, digest = record["packages"], record["digest"]
    loaded = sys.modules.get("sharpfmu")
    if loaded is not None:
        root = Path(loaded.__path__[0])
        if code_digest(root, packages) == digest:
            return []
        return [f"this process already imported sharpfmu from {root}, whose code differs from the code this FMU "
                f"was built with (sharpfmu {record['version']}, bundled in resources/{BUNDLE}); the FMU runs the "
                f"imported one: load it in a process of its own to run its own code"]
    spec = util.find_spec("sharpfmu")
    if spec is None or code_digest(Path(spec.submodule_search_locations[0]), packages) != digest:
        sys.path.insert(0, str(resources / BUNDLE))
    return []


def entry_class(namespace: dict, module: str, name: str, model: str):
    """The FMU's slave class: a subclass ``model`` of ``module.name`` (any pythonfmu Fmi2Slave) of
    the chosen code, with ``model_name`` and ``entry_warnings`` set and an __init__ that gives
    back what pythonfmu took (``give_back_references``).

    At the import of the entry module (``namespace`` its globals) the code is chosen from the
    resources/ beside it and a front module takes the entry module's place (``front_module``);
    pythonfmu's later runs of the entry source (in the front's namespace, at every
    fmi2Instantiate, possibly from another unpacked copy of the FMU) get the front's class."""
    if namespace.get("FRONT_OF"):
        return namespace[namespace["MODEL"]]
    resources = Path(namespace["__file__"]).parent
    try:
        warnings = choose_code(resources)
        base = getattr(import_module(module), name)
    except ModuleNotFoundError as missing:
        raise ModuleNotFoundError(
            f"this FMU needs the Python package {missing.name!r}, which the Python environment of the host "
            f"({sys.prefix}) lacks: pip install -r {resources / REQUIREMENTS}") from None
    entry = namespace["__name__"]

    def __init__(self, **kwargs):
        give_back_references(sys.modules[entry])
        base.__init__(self, **kwargs)

    cls = type(model, (base,), {"model_name": model, "entry_warnings": warnings, "__module__": entry,
                                "__init__": __init__})
    front_module(namespace, cls)
    return cls


def front_module(namespace: dict, cls):
    """Put a front module holding only ``cls`` in sys.modules in place of the entry module.

    pythonfmu 0.7.0 imports the entry module at every fmi2Instantiate, runs its source again in
    the module's namespace and then releases references to that namespace it never owned (two
    per instantiation, measured). On this one the namespace would be freed while still in use
    (heap corruption, seen at process exit). The front's namespace is referenced by the front
    and by RESERVE references kept for pythonfmu to take; every instance gives back what was
    taken (``give_back_references``), so the namespace outlives every instance (it is never
    freed)."""
    front = ModuleType(namespace["__name__"], namespace.get("__doc__"))
    front.__file__, front.FRONT_OF, front.MODEL = namespace["__file__"], namespace["__name__"], cls.__name__
    setattr(front, cls.__name__, cls)
    sys.modules[namespace["__name__"]] = front
    for _ in range(RESERVE):
        ctypes.pythonapi.Py_IncRef(ctypes.py_object(vars(front)))


def give_back_references(front: ModuleType):
    """Restore the count of the front's namespace to the front's reference and the RESERVE
    (run by the slave class's __init__, which pythonfmu calls right after findClass took its
    references): whatever it lacks now was taken, and is given back."""
    namespace = vars(front)
    held = 3 + RESERVE  # by the front module, the reserve, `namespace` and getrefcount's argument
    for _ in range(held - sys.getrefcount(namespace)):
        ctypes.pythonapi.Py_IncRef(ctypes.py_object(namespace))
