"""FMI 2.0 co-simulation modelDescription.xml from the declared variables (passes fmpy validate).

ModelStructure: every output is listed in Outputs with its direct feedthrough (``depends_on``,
none by default) and in InitialUnknowns without a ``dependencies`` attribute, which FMI 2.0
reads as "depends on all knowns" (every parameter and input): the initial outputs are what
``initialize()`` computes from all of them. Listing them instead made the lists quadratic in
the number of variables (1.75 of 2.06 MB of the HALE beam's modelDescription).
"""
import datetime
from xml.etree.ElementTree import Element, SubElement

from .units import base_exponents

CAPABILITIES = {
    "needsExecutionTool": "true",  # a Python interpreter
    "canHandleVariableCommunicationStepSize": "true",
    "canInterpolateInputs": "false",
    "canBeInstantiatedOnlyOncePerProcess": "false",
    "canNotUseMemoryManagementFunctions": "true",
    "canGetAndSetFMUstate": "true",
    "canSerializeFMUstate": "true",
}


def _start_text(type_: str, value) -> str:
    if type_ == "Real":
        return repr(float(value))
    if type_ == "Boolean":
        return "true" if value else "false"
    if type_ == "String":
        return str(value)
    return str(int(value))


def _variables(tables) -> list[tuple]:
    """(declaration, scalar name, value reference, start value) in ModelVariables order."""
    rows = []
    for table in tables:
        for decl, off in zip(table.declarations, table.offsets):
            starts = table.buffer[off:off + decl.size]
            for k, name in enumerate(decl.scalar_names()):
                rows.append((decl, name, off + k, starts[k]))
    return rows


def _unit_definitions(root: Element, tables):
    units = sorted({d.unit for t in tables for d in t.declarations if d.unit is not None})
    if units:
        defs = SubElement(root, "UnitDefinitions")
        for unit in units:
            exps = base_exponents(unit)
            SubElement(SubElement(defs, "Unit", name=unit), "BaseUnit", {b: str(e) for b, e in exps.items()})


def _type_definitions(root: Element, tables):
    """A SimpleType per Enumeration the declarations use, items valued 0, 1, ..."""
    enums = {d.enumeration.name: d.enumeration for t in tables for d in t.declarations if d.enumeration}
    if enums:
        defs = SubElement(root, "TypeDefinitions")
        for enum in enums.values():
            el = SubElement(SubElement(defs, "SimpleType", name=enum.name, description=enum.description),
                            "Enumeration")
            for value, item in enumerate(enum.items):
                text = {"description": enum.descriptions[value]} if enum.descriptions else {}
                SubElement(el, "Item", name=item, value=str(value), **text)


def _model_variables(root: Element, rows):
    mv = SubElement(root, "ModelVariables")
    for decl, name, vr, start in rows:
        attrs = dict(name=name, valueReference=str(vr), description=decl.description,
                     causality=decl.causality, variability=decl.variability)
        if decl.causality != "input":  # inputs take no initial attribute (implied "exact")
            attrs["initial"] = "calculated" if decl.causality == "output" else "exact"
        sv = SubElement(mv, "ScalarVariable", attrs)
        typed = {} if decl.unit is None else {"unit": decl.unit}
        if decl.enumeration is not None:  # an Integer in the value references and get/set calls
            typed["declaredType"] = decl.enumeration.name
        if decl.causality != "output":
            typed["start"] = _start_text(decl.type, start)
        SubElement(sv, "Enumeration" if decl.enumeration else decl.type, typed)


def _model_structure(root: Element, rows):
    index = {}  # declaration name -> 1-based indices of its scalars
    for i, (decl, *_rest) in enumerate(rows, start=1):
        index.setdefault(decl.name, []).append(i)
    ms = SubElement(root, "ModelStructure")
    outputs = [(i, d) for i, (d, *_r) in enumerate(rows, start=1) if d.causality == "output"]
    if outputs:
        out_el = SubElement(ms, "Outputs")
        for i, d in outputs:
            deps = sorted(j for name in d.depends_on for j in index[name])
            SubElement(out_el, "Unknown", index=str(i), dependencies=" ".join(map(str, deps)))
        init_el = SubElement(ms, "InitialUnknowns")
        for i, _d in outputs:  # no dependencies: on all knowns (module docstring)
            SubElement(init_el, "Unknown", index=str(i))


def model_description(slave, tables) -> Element:
    """The <fmiModelDescription> element of `slave` (a SharpSlave) over its allocated `tables`."""
    cls = type(slave)
    attrs = dict(fmiVersion="2.0", modelName=slave.modelName, guid=str(slave.guid),
                 description=cls.description or slave.modelName,
                 generationTool="sharpfmu.fmus.common.fmi (pythonfmu 0.7.0)",
                 generationDateAndTime=datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
                 variableNamingConvention="structured", numberOfEventIndicators="0")
    root = Element("fmiModelDescription", attrs)
    SubElement(root, "CoSimulation", dict(modelIdentifier=slave.modelName, **CAPABILITIES))
    _unit_definitions(root, tables)
    _type_definitions(root, tables)
    cats = SubElement(root, "LogCategories")
    for name, text in slave.log_categories.items():
        SubElement(cats, "Category", name=name, description=text)
    stop = {} if cls.stop_time is None else {"stopTime": repr(float(cls.stop_time))}
    SubElement(root, "DefaultExperiment", dict(startTime="0.0", **stop, stepSize=repr(float(cls.step_size))))
    rows = _variables(tables)
    _model_variables(root, rows)
    _model_structure(root, rows)
    return root
