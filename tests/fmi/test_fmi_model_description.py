"""The base's declarations and modelDescription: structured names, SI units, fmpy validation."""
import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from sharpfmu.common.fmi.units import base_exponents
from sharpfmu.common.fmi.variables import Declaration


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
