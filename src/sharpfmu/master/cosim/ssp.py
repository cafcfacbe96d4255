"""SSP 1.0 export: the case's FMUs wired as our master wires them, in one ``.ssp`` archive.

``write_ssp(path, fmus, dt, start)`` writes ``SystemStructure.ssd`` (one Component per FMU
with resources/<unit>.fmu as source, a Connector per connected variable and parameter, a
Connection per variable of a port one FMU outputs and another inputs and per explicit
``Connection`` of a further FMU (``sharpfmu.master.cosim.links.connections``),
ParameterBindings with every parameter's value) and the FMUs under resources/. The step
is in the DefaultExperiment's OSP annotation (libcosim's fixed-step algorithm), the stop time
its ``stopTime``.

The bindings form one parameter set per component, all named ``PARAMETER_SET``. libcosim
applies a component's first set by default; ecos (0.7.2) applies a set only when named
(``EcosSimulation.init(parameter_set=PARAMETER_SET)``, ``ecos simulate --parameterSet
initialValues``): it has no default set, inline or in an .ssv file alike. fmpy's
``simulate_ssp`` applies none (only its ``parameter_set`` argument). Without ``start``
values the bound values are the FMUs' start values, so every importer runs the same system.
"""
from pathlib import Path
from xml.etree import ElementTree as ET
import zipfile

from fmpy import read_model_description

from sharpfmu.master.cosim.links import connections as unit_connections
from sharpfmu.master.cosim.unit import real_names

NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
      "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations"}
SSD = "SystemStructure.ssd"
PARAMETER_SET = "initialValues"  # the name of every component's parameter set


class _Model:
    """An FMU's modelDescription with the ``name``/``names`` of a Unit (for ``connections``)."""

    def __init__(self, name, path):
        self.name, self.path = name, Path(path)
        self.variables = {v.name: v for v in read_model_description(str(path)).modelVariables}

    def names(self, causality):
        return real_names(self.variables, causality)


def _q(tag):
    prefix, name = tag.split(":")
    return f"{{{NS[prefix]}}}{name}"


def _type(var):
    """The SSP type of an FMI variable: its own, Integer for an Enumeration (the type it is set by;
    ecos and libcosim read no ssv:Enumeration)."""
    return "Integer" if var.type == "Enumeration" else var.type


def _value(parent, var, value):
    """ssv:Real / ssv:Integer / ssv:Boolean / ssv:String with ``value`` (or the variable's start)."""
    value = var.start if value is None else value
    text = {"Real": lambda v: repr(float(v)), "Integer": lambda v: str(int(v)),
            "Boolean": lambda v: "true" if v in (True, 1, "true", "1") else "false",
            "String": lambda v: "" if v is None else str(v)}[_type(var)](value)
    ET.SubElement(parent, _q(f"ssv:{_type(var)}"), value=text)


def ssd(name, models, dt, start=None, stop_time=None, connections=()):
    """The SystemStructureDescription element of ``models`` [_Model]; ``start`` {unit: {name: value}};
    ``stop_time`` [s] the DefaultExperiment's (None: none); ``connections``: explicit Connections
    besides the ports'."""
    for prefix, uri in NS.items():
        ET.register_namespace(prefix, uri)
    start = start or {}
    root = ET.Element(_q("ssd:SystemStructureDescription"), name=name, version="1.0")
    system = ET.SubElement(root, _q("ssd:System"), name=name)
    elements = ET.SubElement(system, _q("ssd:Elements"))
    links = unit_connections(models, connections)
    for m in models:
        connected = {n: "output" for src, _, names, _ in links if src is m for n in names}
        connected.update({n: "input" for _, dst, _, names in links if dst is m for n in names})
        bound = {n: v for n, v in m.variables.items() if v.causality == "parameter"}
        bound.update({n: m.variables[n] for n in start.get(m.name, {})})
        comp = ET.SubElement(elements, _q("ssd:Component"), name=m.name, source=f"resources/{m.path.name}",
                             type="application/x-fmu-sharedlibrary")
        connectors = ET.SubElement(comp, _q("ssd:Connectors"))
        for n, kind in {**{n: v.causality for n, v in bound.items()}, **connected}.items():
            c = ET.SubElement(connectors, _q("ssd:Connector"), name=n, kind=kind)
            ET.SubElement(c, _q(f"ssc:{_type(m.variables[n])}"))
        values = ET.SubElement(ET.SubElement(ET.SubElement(comp, _q("ssd:ParameterBindings")),
                                             _q("ssd:ParameterBinding")), _q("ssd:ParameterValues"))
        params = ET.SubElement(ET.SubElement(values, _q("ssv:ParameterSet"), version="1.0", name=PARAMETER_SET),
                               _q("ssv:Parameters"))
        for n, var in bound.items():
            _value(ET.SubElement(params, _q("ssv:Parameter"), name=n), var, start.get(m.name, {}).get(n))
    conns = ET.SubElement(system, _q("ssd:Connections"))
    for src, dst, src_names, dst_names in links:
        for a, b in zip(src_names, dst_names):
            ET.SubElement(conns, _q("ssd:Connection"), startElement=src.name, startConnector=a,
                          endElement=dst.name, endConnector=b)
    stop = {} if stop_time is None else {"stopTime": repr(float(stop_time))}
    experiment = ET.SubElement(root, _q("ssd:DefaultExperiment"), startTime="0.0", **stop)
    annotation = ET.SubElement(ET.SubElement(experiment, _q("ssd:Annotations")), _q("ssc:Annotation"),
                               type="com.opensimulationplatform")
    ET.SubElement(ET.SubElement(annotation, _q("osp:Algorithm")), _q("osp:FixedStepAlgorithm"), baseStepSize=repr(dt))
    return root


def write_ssp(path, fmus, dt, start=None, name=None, stop_time=None, connections=()):
    """``path`` (.ssp): SystemStructure.ssd and resources/<unit>.fmu of ``fmus`` {unit: path}
    in the stepping order given; ``dt`` [s] the communication step; ``start`` {unit: {name: value}};
    ``stop_time`` [s] the end of the DefaultExperiment (None: none); ``connections``: explicit
    Connections of further FMUs (a controller)."""
    path = Path(path)
    models = [_Model(u, p) for u, p in fmus.items()]
    tree = ET.ElementTree(ssd(name or path.stem, models, dt, start, stop_time, connections))
    ET.indent(tree)
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr(SSD, ET.tostring(tree.getroot(), xml_declaration=True, encoding="utf-8"))
        for m in models:
            z.write(m.path, f"resources/{m.path.name}")
    return path


def step_size(path):
    """The communication step [s] written in the .ssp file ``path``."""
    with zipfile.ZipFile(path) as z:
        root = ET.fromstring(z.read(SSD))
    return float(root.find(".//osp:FixedStepAlgorithm", NS).get("baseStepSize"))
