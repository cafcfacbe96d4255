"""The base's declarations and modelDescription: structured names, SI units, fmpy validation,
InitialUnknowns on all knowns, stopTime, Enumeration types."""
import zipfile
from xml.etree import ElementTree as ET

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from fmi_helpers import Instance
from sharpfmu.common.fmi.units import base_exponents
from sharpfmu.common.fmi.variables import Declaration, Enumeration
from toy_models import LAG_METHODS


def test_structured_names_are_row_major_and_one_based():
    d = Declaration("R_a", (2, 3), "Real", "output", "nodal positions", unit="m")
    assert d.scalar_names()[:4] == ["R_a[1,1]", "R_a[1,2]", "R_a[1,3]", "R_a[2,1]"]
    assert d.size == 6


def test_units_parse_to_si_base_exponents():
    assert base_exponents("N.m") == {"kg": 1, "m": 2, "s": -2}
    assert base_exponents("m/s2") == {"m": 1, "s": -2}
    assert base_exponents("kg.m2") == {"kg": 1, "m": 2}
    assert base_exponents("rad/s") == {"s": -1, "rad": 1}
    assert base_exponents("1") == {}
    with pytest.raises(ValueError, match="furlong"):
        base_exponents("furlong/s")


@pytest.mark.parametrize("kwargs, message", [
    (dict(unit=None), "needs a unit"),
    (dict(description=""), "description"),
    (dict(start=np.nan), "finite"),
    (dict(name="R a"), "identifier"),
    (dict(type="Integer", unit=None, start=2, enumeration=Enumeration("Mode", "mode", ("a", "b"))),
     "start \\[2, 2\\] is not a value of Mode"),
    (dict(enumeration=Enumeration("Mode", "mode", ("a", "b"))), "an Enumeration is an Integer"),
])
def test_bad_declarations_name_the_variable(kwargs, message):
    fields = dict(name="F_a", shape=(2,), type="Real", causality="input", description="load",
                  unit="N", start=0.0) | kwargs
    with pytest.raises(ValueError, match=message):
        Declaration(**fields)


@pytest.mark.parametrize("name", ["chain", "lag"])
def test_fmpy_validate_is_clean(fmus, name):
    assert validate_fmu(str(fmus[name])) == []


def test_metadata(fmus):
    md = read_model_description(fmus["chain"])
    assert all(v.description for v in md.modelVariables)
    assert all(v.unit for v in md.modelVariables
               if v.type == "Real" and v.causality in ("input", "output", "parameter"))
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    assert md.defaultExperiment.stepSize == "0.01"
    names = [v.name for v in md.modelVariables]
    assert names[:2] == ["stiffness_scale", "damping"] and "x[3]" in names
    outputs = {v.name for v in md.modelVariables if v.causality == "output"}
    assert {u.variable.name for u in md.initialUnknowns} == outputs
    assert all(u.dependencies == [] for u in md.outputs)  # no direct feedthrough
    units = {u.name: u.baseUnit for u in md.unitDefinitions}
    assert (units["N"].kg, units["N"].m, units["N"].s) == (1, 1, -2)


def _xml(fmu):
    with zipfile.ZipFile(fmu) as z:
        return ET.fromstring(z.read("modelDescription.xml"))


def test_initial_unknowns_depend_on_all_knowns(fmus):
    """FMI 2.0: an InitialUnknown without ``dependencies`` depends on all knowns (parameters and
    inputs); Outputs keep their (empty: no feedthrough) lists."""
    root = _xml(fmus["chain"])
    initial = root.findall("ModelStructure/InitialUnknowns/Unknown")
    assert initial and all("dependencies" not in u.attrib for u in initial)
    assert all(u.get("dependencies") == "" for u in root.findall("ModelStructure/Outputs/Unknown"))
    assert all(u.dependencies is None for u in read_model_description(fmus["chain"]).initialUnknowns)


def test_stop_time_is_written_when_the_slave_has_one(fmus):
    assert read_model_description(fmus["lag"]).defaultExperiment.stopTime == "2.0"
    assert read_model_description(fmus["chain"]).defaultExperiment.stopTime is None


def test_enumeration_parameter_is_declared_typed_and_set_as_an_integer(fmus):
    md = read_model_description(fmus["lag"])
    method = {v.name: v for v in md.modelVariables}["method"]
    assert method.type == "Enumeration" and method.declaredType.name == "LagMethod"
    assert [(i.name, int(i.value)) for i in method.declaredType.items] == [("exact", 0), ("euler", 1)]
    assert method.start == "0"
    u = Instance(fmus["lag"], start={"method": LAG_METHODS.index("euler")})
    assert u.slave.getInteger([u.vr["method"]]) == [1]
    u.step(0.05)
    assert u.real("y") == [0.05 / 0.3]  # one explicit Euler step of tau y' = 1 - y from y = 0
    u.close()
