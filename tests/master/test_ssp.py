"""sharpfmu.master.cosim.ssp: the SSP file of a case run in libcosim, ecos (their own masters) and
fmpy's simulate_ssp agrees with sharpfmu.master.cosim.system in Jacobi mode (no predictor); libcosim
and ecos read the beam's initial outputs in initialization mode (the FMI base publishes them there),
fmpy starts the connected inputs from their declared start values (seeded, see below)."""
import json
from pathlib import Path
import subprocess
import sys
from xml.etree import ElementTree as ET
import zipfile

import numpy as np
import pytest

from sharpfmu.master.build import build_case
from sharpfmu.master.cosim.system import CoupledSystem
from sharpfmu.master.cosim.unit import Unit
from sharpfmu.master.cosim.ssp import NS, PARAMETER_SET, SSD, step_size, write_ssp

ROOT = Path(__file__).resolve().parents[2]
STEPS = 5
HALE_STEPS = 3


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    return build_case(ROOT / "cases" / "wing_tail.toml", tmp_path_factory.mktemp("ssp"))


_LIBCOSIM_RUN = """
import json, sys
import numpy as np
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver
ssp, step_ns, steps, names = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), json.loads(sys.argv[4])
log_output_level(CosimLogLevel.WARNING)
ex = CosimExecution.from_ssp_file(ssp, step_size=step_ns)
obs = CosimObserver.create_last_value()
ex.add_observer(obs)
assert ex.step(steps)
got = {}
for unit, wanted in names.items():
    index = ex.slave_index_from_instance_name(unit)
    refs = {v.name.decode(): v.reference for v in ex.slave_variables(index)}
    got[unit] = list(obs.last_real_values(index, [refs[n] for n in wanted]))
print(json.dumps(got))
"""


def libcosim_values(ssp, names, steps):
    """{unit: values of names[unit]} after ``steps`` steps of the SSP file in libcosim, run in a
    subprocess (libcosim's teardown with the FMUs' embedded Python can abort a process)."""
    run = subprocess.run([sys.executable, "-c", _LIBCOSIM_RUN, str(ssp), str(int(round(step_size(ssp) * 1e9))),
                          str(steps), json.dumps(names)], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    return {unit: np.array(v) for unit, v in json.loads(run.stdout.strip().splitlines()[-1]).items()}


def test_ssp_holds_the_fmus_links_and_parameters(built):
    with zipfile.ZipFile(built["ssp"]) as z:
        assert set(z.namelist()) == {SSD, "resources/beam.fmu", "resources/uvlm.fmu"}
        text = z.read(SSD).decode()
    assert text.count("<ssd:Connection ") == (4 * 27 * 3 + 3 + 3 + 4 + 3) + 2 * 27 * 3  # beam -> uvlm, uvlm -> beam
    assert 'name="V_inf"' in text and step_size(built["ssp"]) == 0.005
    root = ET.fromstring(text)
    assert root.find("ssd:DefaultExperiment", NS).get("stopTime") == "0.1"  # wing_tail's [study] dynamic t_end
    uvlm = root.find(".//ssd:Component[@name='uvlm']", NS)  # an FMI Enumeration is bound as its Integer
    assert uvlm.find("ssd:Connectors/ssd:Connector[@name='gust_kind']/ssc:Integer", NS) is not None
    assert uvlm.find(".//ssv:Parameter[@name='gust_kind']/ssv:Integer", NS).get("value") == "0"


def test_libcosim_on_the_ssp_agrees_with_the_master_in_jacobi_mode(built):
    names = {"beam": [f"R_a[{i},{j}]" for i in range(1, 28) for j in (1, 2, 3)],
             "uvlm": [f"F_a[{i},{j}]" for i in range(1, 28) for j in (1, 2, 3)]}
    got = libcosim_values(built["ssp"], names, STEPS)
    with CoupledSystem({u: built[u] for u in ("beam", "uvlm")}, "jacobi", predictor=False) as system:
        for k in range(STEPS):
            system.step(k * 0.005, 0.005)
        out = system.outputs()
    np.testing.assert_allclose(got["beam"], out["beam"]["R_a"].ravel(), rtol=0, atol=1e-12)
    np.testing.assert_allclose(got["uvlm"], out["uvlm"]["F_a"].ravel(), rtol=1e-10, atol=1e-10 * np.abs(got["uvlm"]).max())


_ECOS_RUN = """
import ctypes, json, os, sys
tbb = os.path.join(sys.prefix, "lib", "libtbb.so.12")  # pip's tbb (test extra) for ecospy's libecosc.so
if os.path.exists(tbb):
    ctypes.CDLL(tbb, mode=ctypes.RTLD_GLOBAL)
from ecospy import EcosLib, EcosSimulation
ssp, dt, steps, parameter_set, names = sys.argv[1], float(sys.argv[2]), int(sys.argv[3]), sys.argv[4] or None, \\
    json.loads(sys.argv[5])
EcosLib.set_log_level("warn")
sim = EcosSimulation(ssp_path=ssp, step_size=dt)
assert sim.init(parameter_set=parameter_set), EcosLib.get_last_error()
if steps:
    sim.step(steps)
print(json.dumps({unit: [sim.get_real(f"{unit}::{n}") for n in wanted] for unit, wanted in names.items()}))
"""


def ecos_values(ssp, names, steps, parameter_set=None):
    """{unit: values of names[unit]} after ``steps`` steps of the SSP file in ecos (ecospy), initialised
    with the parameter set ``parameter_set`` (None: none), run in a subprocess."""
    run = subprocess.run([sys.executable, "-c", _ECOS_RUN, str(ssp), repr(step_size(ssp)), str(steps),
                          parameter_set or "", json.dumps(names)], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    return {unit: np.array(v) for unit, v in json.loads(run.stdout.strip().splitlines()[-1]).items()}


def test_ecos_applies_the_parameter_set_when_named_and_agrees_with_the_master(built, tmp_path):
    """The SSP with the uvlm's alpha bound to 0.05 rad (its start: the case's 4 deg): ecos applies
    it when told PARAMETER_SET and then equals the master in Jacobi mode bit for bit; without the name
    ecos 0.7.2 applies no set (it has no default) and the FMU keeps its start value."""
    ssp = write_ssp(tmp_path / "alpha.ssp", {u: built[u] for u in ("beam", "uvlm")}, 0.005,
                    start={"uvlm": {"alpha": 0.05}})
    names = {"beam": [f"R_a[{i},{j}]" for i in range(1, 28) for j in (1, 2, 3)],
             "uvlm": ["alpha"] + [f"F_a[{i},{j}]" for i in range(1, 28) for j in (1, 2, 3)]}
    got = ecos_values(ssp, names, STEPS, PARAMETER_SET)
    assert got["uvlm"][0] == 0.05
    with CoupledSystem({u: built[u] for u in ("beam", "uvlm")}, "jacobi", predictor=False,
                       start={"uvlm": {"alpha": 0.05}}) as system:
        for k in range(STEPS):
            system.step(k * 0.005, 0.005)
        out = system.outputs()
    np.testing.assert_array_equal(got["beam"], out["beam"]["R_a"].ravel())  # ecos steps by dt as given
    np.testing.assert_array_equal(got["uvlm"][1:], out["uvlm"]["F_a"].ravel())
    assert ecos_values(ssp, {"uvlm": ["alpha"]}, 0)["uvlm"][0] == 0.06981317007977318  # wing_tail.toml: 4 deg


@pytest.fixture(scope="module")
def hale(tmp_path_factory):
    """{unit: path} of cases/hale_doublet.toml's beam, uvlm, flightdyn FMUs and its system.ssp."""
    return build_case(ROOT / "cases" / "hale_doublet.toml", tmp_path_factory.mktemp("hale"))


def _ssd(ssp):
    with zipfile.ZipFile(ssp) as z:
        return ET.fromstring(z.read(SSD))


def test_hale_inputs_start_at_the_initial_outputs_of_their_sources(hale):
    """The HALE SSP binds every parameter at its FMU start value, and every connected input starts
    (declared start) at the initial output of its source there: quat the identity, R_a the
    reference, zero loads, the trim commands (delta_elevator, thrust[k]). A master that starts from
    the declared start values takes the first step of ours (which passes the initial outputs on)."""
    root = _ssd(hale["ssp"])
    units = {u: Unit(hale[u], u) for u in ("flightdyn", "uvlm", "beam")}
    try:
        for comp in root.iterfind(".//ssd:Component", NS):
            variables = units[comp.get("name")].variables
            for p in comp.iterfind(".//ssv:Parameter", NS):
                value = p[0].get("value")
                start = variables[p.get("name")].start
                assert value == start or float(value) == float(start), (comp.get("name"), p.get("name"))
        for u in units.values():
            u.enter_initialization()
        links = {}
        for c in root.iterfind(".//ssd:Connection", NS):
            links.setdefault((c.get("startElement"), c.get("endElement")), []).append(c.get("startConnector"))
        assert set(links) == {("flightdyn", "uvlm"), ("flightdyn", "beam"), ("uvlm", "beam"), ("beam", "flightdyn"),
                              ("beam", "uvlm")}
        for (src, dst), names in links.items():
            starts = np.array([float(units[dst].variables[n].start) for n in names])
            np.testing.assert_array_equal(units[src].get(units[src].refs(names)), starts, err_msg=f"{src} -> {dst}")
    finally:
        for u in units.values():
            u.close()


def test_fmpy_simulate_ssp_runs_the_hale_from_the_declared_starts_as_the_master(hale, monkeypatch):
    """fmpy's simulate_ssp starts every connector at 0.0 and sets each connected input to it in the
    first doStep, reading neither start values nor initial outputs (so the uvlm refuses quat = 0 and
    the run stops at t = 0). Seeded with the inputs' declared start values (what an FMU uses for an
    input never set, FMI 2.0), its Jacobi steps equal the master's in Jacobi mode without predictor."""
    import fmpy.ssp.simulation as fmpy_ssp
    instantiate = fmpy_ssp.instantiate_fmu

    def seeded(component, *args, **kwargs):
        instantiate(component, *args, **kwargs)
        for connector in component.connectors:
            if connector.kind == "input":
                var = component.variables[connector.name]
                connector.value = float(var.start) if var.type == "Real" else int(var.start)

    monkeypatch.setattr(fmpy_ssp, "instantiate_fmu", seeded)
    dt = step_size(hale["ssp"])
    result = fmpy_ssp.simulate_ssp(str(hale["ssp"]), stop_time=(HALE_STEPS - 0.5) * dt, step_size=dt)
    assert len(result) == HALE_STEPS  # a row per step, the outputs at its end
    with CoupledSystem({u: hale[u] for u in ("beam", "uvlm", "flightdyn")}, "jacobi", predictor=False) as system:
        for k in range(HALE_STEPS):
            system.step(k * dt, dt)
        compared = 0
        for name, unit in system.units.items():
            outputs = [n for n in unit.names("output") if f"{name}.{n}" in result.dtype.names]
            got = np.array([result[f"{name}.{n}"][-1] for n in outputs])
            assert np.all(np.isfinite(got))
            np.testing.assert_array_equal(got, unit.get(unit.refs(outputs)), err_msg=name)
            compared += len(outputs)
    connections = _ssd(hale["ssp"]).iterfind(".//ssd:Connection", NS)
    sources = {(c.get("startElement"), c.get("startConnector")) for c in connections}
    assert compared == len(sources) == 18 * 54 + 18  # connected outputs: R_a ... Psi_dot, frame, F_a, M_a, commands and rate, rho
