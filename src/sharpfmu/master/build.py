"""Build the FMUs of a case: ``build_case(case, out_dir)`` writes out_dir/<unit>.fmu and
out_dir/system.ssp wiring them (sharpfmu.master.cosim.ssp).

Each unit is one entry of ``UNITS`` (name -> builder); a builder writes its model data
(the unit's document at the communication step and stop time, the FMU's DefaultExperiment)
into a folder and returns (slave class, resource files). The FMU's model name, which
names its binary and entry module, is ``<case name>_<unit>`` so that the FMUs of
different cases and units can live in one process (docs/fmi.md).

``<unit>.build.json`` beside each FMU records what it was built from (its model name, a digest
of its data files and of the code it bundles): ``build_case(..., reuse=True)`` rebuilds only
the FMUs whose record changed, so a run reuses the FMUs of an earlier run of the same case and
options and rebuilds them when the case (or a base it merges), ``dt``, ``tip`` or the code changed.
"""
from dataclasses import replace
import hashlib
import json
from pathlib import Path
import re
import shutil
import tempfile

from sharpfmu.beam import fmu as beam_fmu
from sharpfmu.beam import io as beam_io
from sharpfmu.uvlm import fmu as uvlm_fmu
from sharpfmu.uvlm import io as uvlm_io
from sharpfmu.flightdyn import fmu as flightdyn_fmu, io as flightdyn_io
from sharpfmu.common.fmi import build_fmu, source_digests
from sharpfmu.master.case import Case, load_case
from sharpfmu.master.case.flight import flight_params
from sharpfmu.master.cosim.ssp import write_ssp


def _beam(case, data_dir, step, stop, tip=None):
    """Beam FMU: its BeamParams document (sharpfmu.beam.io) at communication step ``step`` and stop
    time ``stop``, tip node ``tip`` (a node reference, default sharpfmu.master.settings.tip_node)."""
    path = data_dir / beam_fmu.PARAMS_FILE
    beam_io.write(replace(case.beam_params(step, tip), stop_time=stop), path)
    return beam_fmu.BeamSlave, [path]


def _uvlm(case, data_dir, step, stop):
    """UVLM FMU: the unit's document (sharpfmu.uvlm.io) at communication step ``step``."""
    path = data_dir / uvlm_fmu.DOCUMENT_FILE
    uvlm_io.write(replace(case.uvlm_document(step), stop_time=stop), path)
    return uvlm_fmu.UVLMSlave, [path]


def _flightdyn(case, data_dir, step, stop, dynamics=None):
    """flightdyn FMU: its parameter document (sharpfmu.flightdyn.io) at communication step ``step``
    and the mode (``dynamics``, default [flight] dynamics)."""
    params = replace(flight_params(case, step, dynamics), stop_time=stop)
    path = flightdyn_io.write(params, data_dir / flightdyn_fmu.DOCUMENT)
    return flightdyn_fmu.FlightDynamicsSlave, [path]


# unit name -> builder(case, data_dir, step, stop, **options) -> (slave class, resource files)
UNITS = {"beam": _beam, "uvlm": _uvlm, "flightdyn": _flightdyn}
# units that only some cases have: unit name -> predicate on the case
# (a rigid aircraft, [flight] dynamics = "rigid", is uvlm + flightdyn: no beam, whose frame
# outputs v_a, omega_a, quat, p_G would collide with the rigid flightdyn's)
NEEDS = {"beam": lambda case: case.flight.dynamics != "rigid",
         "uvlm": lambda case: bool(case.surfaces),
         "flightdyn": lambda case: case.boundary.free_flight or case.flight.dynamics == "rigid"}


def model_name(case_name: str, unit: str) -> str:
    """Identifier naming the FMU's binary: the case name (non-identifier characters -> _) + unit."""
    name = re.sub(r"\W", "_", f"{case_name}_{unit}")
    return name if name[0].isalpha() else f"case_{name}"


RECORD_SUFFIX = ".build.json"  # <unit>.build.json beside <unit>.fmu: what it was built from


def _record(slave, model, resources) -> dict:
    """What an FMU is built from: its model name, the sha256 of its data files, the digests of the
    code it bundles (sharpfmu.common.fmi.source_digests)."""
    data = hashlib.sha256()
    for path in resources:
        data.update(Path(path).name.encode() + b"\0" + Path(path).read_bytes() + b"\0")
    return {"model": model, "data": data.hexdigest(), "code": source_digests(slave)}


def build_unit(case, unit, out_dir, dt=None, reuse=False, **options) -> Path:
    """Write out_dir/<unit>.fmu for ``case`` at communication step ``dt`` (default:
    communication_step), and beside it what it was built from (<unit>.build.json); options go
    to the unit's builder. ``reuse``: keep the FMU there if it was built from the same."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    path, model = out_dir / f"{unit}.fmu", model_name(case.name, unit)
    record_path = path.with_suffix(RECORD_SUFFIX)
    with tempfile.TemporaryDirectory(prefix=f"sharpfmu_{unit}_") as tmp:
        slave, resources = UNITS[unit](case, Path(tmp), communication_step(case, dt), stop_time(case), **options)
        record = json.dumps(_record(slave, model, resources), indent=1)
        if reuse and path.exists() and record_path.exists() and record_path.read_text() == record:
            return path
        record_path.unlink(missing_ok=True)  # a build that fails half way leaves no record to trust
        shutil.move(build_fmu(slave, model, tmp, resources), path)
    record_path.write_text(record)
    return path


DEFAULT_STEP = 0.01  # s, the communication step of a case without dt, dynamic study or surfaces


def communication_step(case, dt=None):
    """The communication step of a case [s], the one rule every unit and the SSP file follow:
    ``dt``, else [study.simulate] dt, else [study.dynamic] dt, else the aero step (a wake panel
    per chordwise panel), else DEFAULT_STEP."""
    dynamic = case.study.dynamic
    return dt or case.study.simulate.dt or (dynamic.dt if dynamic else None) or \
        (case.aero.step_size(case.surfaces) if case.surfaces else DEFAULT_STEP)


def stop_time(case):
    """The end time of a case's run [s] (every FMU's DefaultExperiment stopTime, the SSP's), the
    one rule: [study.simulate] t_end, else [study.dynamic] t_end, else None."""
    dynamic = case.study.dynamic
    return case.study.simulate.t_end or (dynamic.t_end if dynamic else None)


def build_case(case, out_dir, tip=None, dt=None, reuse=False) -> dict:
    """Build every unit the case (a Case or the path of its file) has into ``out_dir``, at
    communication step ``dt`` (default: communication_step) with the beam's tip node ``tip``
    (sharpfmu.master.settings.tip_node), and the SSP file when there are several; ``reuse``:
    keep the FMUs there that were built from the same (build_unit). Returns {unit: path of its
    FMU} (and "ssp": path of the SSP file)."""
    case = case if isinstance(case, Case) else load_case(case)
    options = {"beam": {"tip": tip}}
    built = {unit: build_unit(case, unit, out_dir, dt, reuse, **options.get(unit, {}))
             for unit in UNITS if NEEDS[unit](case)}
    if len(built) > 1:
        built["ssp"] = write_ssp(Path(out_dir) / "system.ssp", built, communication_step(case, dt),
                                 name=case.name, stop_time=stop_time(case))
    return built
