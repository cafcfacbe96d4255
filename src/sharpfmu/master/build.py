"""Build the FMUs of a case: ``build_case(case_path, out_dir)`` writes out_dir/<unit>.fmu and
out_dir/<case name>.ssp wiring them (sharpfmu.master.cosim.ssp).

Each unit is one entry of ``UNITS`` (name -> builder); a builder writes its model data
into a folder and returns (slave class, resource files). The FMU's model name, which
names its binary and entry module, is ``<case name>_<unit>`` so that the FMUs of
different cases and units can live in one process (docs/fmi.md).
"""
import json
from pathlib import Path
import re
import shutil
import tempfile

from sharpfmu.beam import fmu as beam_fmu
from sharpfmu.uvlm import fmu as uvlm_fmu
from sharpfmu.flightdyn import fmu as flightdyn_fmu
from sharpfmu.common.fmi import build_fmu
from sharpfmu.master.case import load_case
from sharpfmu.master.case.case import write_document
from sharpfmu.master.cosim.ssp import write_ssp


def _beam(case, case_path, data_dir, tip=None):
    """Beam FMU: the case document (bases merged) and the resolved tip node."""
    tip_node = case.structure.n_nodes - 1 if tip is None else case.node(tip)
    write_document(case_path, data_dir / beam_fmu.CASE_FILE)
    (data_dir / beam_fmu.SETTINGS_FILE).write_text(json.dumps({"case": case.name, "tip_node": tip_node}))
    return beam_fmu.BeamSlave, [data_dir / beam_fmu.CASE_FILE, data_dir / beam_fmu.SETTINGS_FILE]


def _uvlm(case, case_path, data_dir):
    """UVLM FMU: the case document (its [[surfaces]] and [aero])."""
    write_document(case_path, data_dir / uvlm_fmu.CASE_FILE)
    return uvlm_fmu.UVLMSlave, [data_dir / uvlm_fmu.CASE_FILE]


def _flightdyn(case, case_path, data_dir, dynamics=None):
    """flightdyn FMU: the case document and the mode (``dynamics``, default [flight] dynamics)."""
    write_document(case_path, data_dir / flightdyn_fmu.CASE_FILE)
    mode = dynamics or case.flight.dynamics
    (data_dir / flightdyn_fmu.SETTINGS_FILE).write_text(json.dumps({"case": case.name, "dynamics": mode}))
    return flightdyn_fmu.FlightDynamicsSlave, [data_dir / flightdyn_fmu.CASE_FILE, data_dir / flightdyn_fmu.SETTINGS_FILE]


# unit name -> builder(case, case_path, data_dir, **options) -> (slave class, resource files)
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


def build_unit(case, case_path, unit, out_dir, **options) -> Path:
    """Write out_dir/<unit>.fmu for ``case`` (read from ``case_path``); options go to the unit's builder."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=f"sharpfmu_{unit}_") as tmp:
        slave, resources = UNITS[unit](case, case_path, Path(tmp), **options)
        built = build_fmu(slave, model_name(case.name, unit), tmp, resources)
        return Path(shutil.move(built, out_dir / f"{unit}.fmu"))


def communication_step(case, dt=None):
    """``dt``, else [study.simulate] dt, else [study.dynamic] dt, else the aero step [s] (None if none)."""
    dynamic = case.study.dynamic
    return dt or case.study.simulate.dt or (dynamic.dt if dynamic else None) or \
        (case.aero.step_size(case.surfaces) if case.surfaces else None)


def build_case(case_path, out_dir, tip=None) -> dict:
    """Build every unit the case has into ``out_dir``, and the SSP file when there are several;
    returns {unit: path of its FMU} (and "ssp": path of the SSP file)."""
    case = load_case(case_path)
    options = {"beam": {"tip": tip}}
    built = {unit: build_unit(case, case_path, unit, out_dir, **options.get(unit, {})) for unit in UNITS
             if NEEDS.get(unit, lambda _: True)(case)}
    if len(built) > 1:
        built["ssp"] = write_ssp(Path(out_dir) / "system.ssp", built,
                                 communication_step(case), name=case.name)
    return built
