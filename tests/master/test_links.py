"""sharpfmu.master.cosim.links and .start: units linked port by port (sharpfmu.common.ports), the
start parameters set by the ports' names, the coupling defaults in one settings dataclass."""
import inspect
from types import SimpleNamespace

import numpy as np
import pytest

from sharpfmu.common import ports
from sharpfmu.master.cli import parser
from sharpfmu.master.cosim import SCHEMES, StrongCoupling
from sharpfmu.master.cosim.links import Connection, connections, declared_ports, port_connections
from sharpfmu.master.cosim.start import start_values
from sharpfmu.master.cosim.system import CoupledSystem, _no_strong_coupling
from sharpfmu.master.settings import SCHEME_NAMES, SimulateSettings, tip_node
from sharpfmu.master.studies.simulate import simulate


class FakeUnit:
    """``name`` and ``names(causality)``: what port_connections reads of a unit."""

    def __init__(self, name, inputs=(), outputs=()):
        self.name, self._names = name, {"input": list(inputs), "output": list(outputs)}

    def names(self, causality):
        return self._names[causality]


def names(*port_list, **sizes):
    return [n for p in port_list for n in p.names(**sizes)]


def test_ports_link_in_the_order_the_input_side_declares_and_other_names_do_not():
    beam = FakeUnit("beam", inputs=names(ports.F_a, ports.M_a, n_nodes=2) + ["CL[1]"],
                    outputs=names(ports.R_a, ports.v_a, n_nodes=2) + ["CL[1]"])
    uvlm = FakeUnit("uvlm", inputs=names(ports.v_a) + ["delta_elevator", "delta_dot_elevator"]
                    + names(ports.R_a, n_nodes=2) + ["CL[1]"], outputs=names(ports.M_a, ports.F_a, n_nodes=2) + ["CL[1]"])
    flightdyn = FakeUnit("flightdyn", outputs=["delta_dot_elevator", "delta_elevator", "delta_trim[1]"])
    found = {(src.name, dst.name): n for src, dst, n in port_connections([beam, uvlm, flightdyn])}
    assert found == {("beam", "uvlm"): tuple(names(ports.v_a) + names(ports.R_a, n_nodes=2)),
                     ("uvlm", "beam"): tuple(names(ports.F_a, ports.M_a, n_nodes=2)),
                     ("flightdyn", "uvlm"): ("delta_elevator", "delta_dot_elevator")}
    assert declared_ports(flightdyn, "output") == {ports.control_rate("elevator"): ["delta_dot_elevator"],
                                                   ports.control("elevator"): ["delta_elevator"]}


@pytest.mark.parametrize("declared, message", [
    (names(ports.R_a, n_nodes=2)[:-1], r"port R_a of shape \(2, 3\) declared in part \(missing R_a\[2,3\]"),
    (names(ports.v_a) + ["v_a[4]"], r"port v_a of shape \(3,\) declared in part \(not of the port v_a\[4\]"),
    (["quat"], r"port quat of shape \(4,\) is declared with other than 1 indices"),
])
def test_a_port_declared_in_part_is_refused(declared, message):
    with pytest.raises(ValueError, match=f"uvlm: input {message}"):
        declared_ports(FakeUnit("uvlm", inputs=declared), "input")


def test_a_port_of_other_sizes_on_the_two_sides_is_refused():
    beam = FakeUnit("beam", outputs=names(ports.R_a, n_nodes=3))
    uvlm = FakeUnit("uvlm", inputs=names(ports.R_a, n_nodes=2))
    with pytest.raises(ValueError, match="port R_a: beam outputs 9 variables, uvlm inputs 6"):
        port_connections([beam, uvlm])


def free_case(controls=("elevator", "rudder"), free=True, dynamics="flexible"):
    """What start_values reads of a case."""
    return SimpleNamespace(name="fake", controls=controls, boundary=SimpleNamespace(free_flight=free),
                           flight=SimpleNamespace(dynamics=dynamics, attitude=np.array([0.1, 0.0, -0.2]),
                                                  controls=[SimpleNamespace(name=c, trim=0.01 * k)
                                                            for k, c in enumerate(controls)]))


def test_a_trimmed_start_sets_the_start_ports_by_their_names():
    R = np.arange(6.0).reshape(2, 3)
    v = start_values(free_case(), ("flightdyn", "uvlm", "beam"),
                     {"alpha": 0.05, "delta_rudder": -0.3, "thrust": [4.0, 5.0], "R_a": R, "Psi": -R})
    assert set(v["beam"]) == set(ports.quat_0.names() + ports.R_a_0.names(n_nodes=2) + ports.Psi_0.names(n_nodes=2))
    assert v["beam"]["R_a_0[2,1]"] == 3.0 and v["beam"]["Psi_0[1,2]"] == -1.0
    np.testing.assert_allclose([v["beam"][n] for n in ports.quat_0.names()],
                               [np.cos(0.025), 0.0, np.sin(0.025), 0.0], rtol=0, atol=1e-15)
    assert v["flightdyn"] == {"delta_trim[1]": 0.0, "delta_trim[2]": -0.3, "thrust_trim[1]": 4.0, "thrust_trim[2]": 5.0}
    assert v["uvlm"] == {"alpha": 0.0, "steady_start": True}
    rigid = start_values(free_case(dynamics="rigid"), ("flightdyn", "uvlm"), {"alpha": 0.05})
    assert rigid["flightdyn"] == {"attitude_0[1]": 0.1, "attitude_0[2]": 0.05, "attitude_0[3]": -0.2}
    clamped = start_values(free_case(free=False), ("uvlm", "beam"), {"alpha": 0.05, "delta_elevator": 0.2,
                                                                   "thrust": [3.0]})
    assert clamped == {"uvlm": {"alpha": 0.05, "steady_start": True, "delta_elevator": 0.2}, "beam": {"thrust[1]": 3.0}}


def test_an_explicit_array_start_needs_a_port_name():
    v = start_values(free_case(), ("beam",), start={"beam": {"R_a_0": np.ones((2, 3)), "sigma": 0.5}})
    assert v["beam"]["R_a_0[2,3]"] == 1.0 and v["beam"]["sigma"] == 0.5
    with pytest.raises(KeyError, match="beam 'stiffness' is given an array but is no port"):
        start_values(free_case(), ("beam",), start={"beam": {"stiffness": [1.0, 2.0]}})


def test_the_coupling_defaults_are_those_of_simulate_settings():
    s = SimulateSettings()
    assert tuple(SCHEMES) == SCHEME_NAMES
    args = parser().parse_args(["simulate", "case.toml"])
    assert (args.scheme, args.tol, args.max_passes, not args.no_predictor, args.vtk_every) == \
        (s.scheme, s.tolerance, s.max_passes, s.predictor, s.vtk_every)
    for function, keys in ((CoupledSystem.__init__, ("scheme", "tol", "max_passes", "predictor")),
                           (simulate, ("scheme", "tol", "max_passes", "predictor", "vtk_every")),
                           (StrongCoupling.__init__, ("tol", "max_passes"))):
        defaults = {k: p.default for k, p in inspect.signature(function).parameters.items()}
        expected = {"scheme": s.scheme, "tol": s.tolerance, "max_passes": s.max_passes, "predictor": s.predictor,
                    "vtk_every": s.vtk_every}
        assert {k: defaults[k] for k in keys} == {k: expected[k] for k in keys}, function


def test_the_tip_node_rule():
    loaded = SimpleNamespace(loads=[SimpleNamespace(node=4)], structure=SimpleNamespace(n_nodes=9),
                             node=lambda ref: {"wing.mid": 2}[ref])
    assert tip_node(loaded) == 4 and tip_node(loaded, "wing.mid") == 2
    assert tip_node(SimpleNamespace(loads=[], structure=SimpleNamespace(n_nodes=9))) == 8


def test_an_input_fed_by_two_units_is_refused_where_the_links_are_made():
    """A rigid flightdyn and a beam both output v_a: port_connections (used by the coupled system
    and the SSP export alike) refuses the uvlm input with two sources, naming both."""
    beam = FakeUnit("beam", outputs=names(ports.v_a))
    flightdyn = FakeUnit("flightdyn", outputs=names(ports.v_a))
    uvlm = FakeUnit("uvlm", inputs=names(ports.v_a))
    with pytest.raises(ValueError, match=r"uvlm input 'v_a\[1\]' is an output of both beam and flightdyn"):
        port_connections([beam, flightdyn, uvlm])


def test_explicit_connections_join_the_port_links_of_their_pair():
    """A controller of its own names: its Connections to and from flightdyn, after the ports of
    the same pair (flightdyn -> uvlm: delta_elevator by port, none explicit)."""
    flightdyn = FakeUnit("flightdyn", inputs=["delta_input[1]"], outputs=["delta_elevator", "altitude", "euler[2]"])
    uvlm = FakeUnit("uvlm", inputs=["delta_elevator"])
    controller = FakeUnit("controller", inputs=["h", "theta"], outputs=["u"])
    explicit = [Connection("flightdyn", "altitude", "controller", "h"),
                Connection("controller", "u", "flightdyn", "delta_input[1]"),
                Connection("flightdyn", "euler[2]", "controller", "theta")]
    found = {(src.name, dst.name): (a, b) for src, dst, a, b in connections([controller, flightdyn, uvlm], explicit)}
    assert found == {("flightdyn", "uvlm"): (("delta_elevator",), ("delta_elevator",)),
                     ("flightdyn", "controller"): (("altitude", "euler[2]"), ("h", "theta")),
                     ("controller", "flightdyn"): (("u",), ("delta_input[1]",))}


@pytest.mark.parametrize("connection, message", [
    (Connection("pid", "u", "flightdyn", "delta_input[1]"),
     r"connection pid.u -> flightdyn.delta_input\[1\]: no unit 'pid' \(units: controller, flightdyn, uvlm\)"),
    (Connection("controller", "y", "flightdyn", "delta_input[1]"), "controller has no Real output 'y'"),
    (Connection("controller", "u", "flightdyn", "altitude"), "flightdyn has no Real input 'altitude'"),
    (Connection("controller", "u", "uvlm", "delta_elevator"),
     "uvlm input 'delta_elevator' is fed by flightdyn already"),
])
def test_a_bad_explicit_connection_is_refused_naming_it(connection, message):
    flightdyn = FakeUnit("flightdyn", inputs=["delta_input[1]"], outputs=["delta_elevator", "altitude"])
    units = [FakeUnit("controller", inputs=["h"], outputs=["u"]), flightdyn,
             FakeUnit("uvlm", inputs=["delta_elevator"])]
    with pytest.raises(ValueError, match=message):
        connections(units, [connection])
    twice = [Connection("controller", "u", "flightdyn", "delta_input[1]")] * 2
    with pytest.raises(ValueError, match=r"flightdyn input 'delta_input\[1\]' is fed by controller already"):
        connections(units, twice)


def test_strong_coupling_needs_every_unit_to_roll_back_and_the_loads_link():
    """A further FMU without fmi2GetFMUstate (canGetAndSetFMUstate false) cannot be coupled
    strongly, nor units without the loads link uvlm -> beam (a rigid case): the reason names it
    (the strong scheme is refused with it before any unit is initialised; a loose one is not
    redone strong)."""
    def unit(name, can):
        return SimpleNamespace(name=name, md=SimpleNamespace(coSimulation=SimpleNamespace(canGetAndSetFMUstate=can)))
    loads = {("uvlm", "beam"): None}
    assert _no_strong_coupling([unit("beam", True), unit("uvlm", True)], loads) is None
    assert _no_strong_coupling([unit("controller", False), unit("beam", True)], loads).startswith(
        "controller cannot get and set its FMU state")
    assert "no such link" in _no_strong_coupling([unit("uvlm", True), unit("flightdyn", True)], {})


def test_structured_names_round_trip():
    """ports.structured_names writes what ports.split_name reads (1-based, row-major)."""
    names_ = ports.structured_names("R_a", (2, 3))
    assert names_[:2] == ["R_a[1,1]", "R_a[1,2]"] and names_[-1] == "R_a[2,3]"
    assert [ports.split_name(n) for n in names_[:2]] == [("R_a", (1, 1)), ("R_a", (1, 2))]
    assert ports.structured_names("rho", ()) == ["rho"] and ports.split_name("rho") == ("rho", ())
    with pytest.raises(ValueError, match="not a structured variable name"):
        ports.split_name("R_a[1,]")
