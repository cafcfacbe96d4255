"""The flightdyn FMU of a case (rigid and flexible modes): validated, run in fmpy (FMU2Slave,
simulate_fmu) and libcosim with the result of FlightDynamics called directly, rollback and
serialize bit-exact, NaN refused, the shared conformance checker."""
from dataclasses import replace
from pathlib import Path
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from fmi_helpers import Instance, assert_initialization_refused, assert_step_refused, model_data
from sharpfmu.flightdyn import FlightDynamics, FlightInputs, euler_321_to_quat, io
from sharpfmu.master.build import build_unit, communication_step, stop_time
from sharpfmu.master.case import load_case
from sharpfmu.master.case.flight import flight_params

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "flightdyn"))
from cases import write_case  # noqa: E402

DT, N = 0.005, 12
CHECKER = Path(__file__).resolve().parents[3] / "shared" / "tools" / "fmu_conformance.py"
F_IN, M_IN = np.array([3.0, -1.0, 290.0]), np.array([2.0, -5.0, 1.0])
OUT = ["delta_elevator", "delta_dot_elevator", "thrust[1]", "thrust[2]", "rho", "altitude", "v_G[1]", "v_G[2]", "v_G[3]", "omega_G[1]",
       "omega_G[2]", "omega_G[3]", "euler[1]", "euler[2]", "euler[3]", "gamma"]
FRAME = [f"{v}[{i + 1}]" for v, n in (("v_a", 3), ("omega_a", 3), ("quat", 4), ("p_G", 3)) for i in range(n)]


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """{mode: (case path, flightdyn.fmu)} built with sharpfmu.master.build.build_unit."""
    out = tmp_path_factory.mktemp("flightdyn")
    result = {}
    for mode in ("rigid", "flexible"):
        path = write_case(out, mode)
        case = load_case(path)
        result[mode] = path, build_unit(case, "flightdyn", out / mode)
    return result


def direct(path, n, F_a=F_IN, M_a=M_IN, frame=None):
    """FlightDynamics stepped as the FMU does; ``frame`` (flexible): FlightInputs of every step."""
    params = flight_params(load_case(path), DT)
    inputs = FlightInputs(F_total_a=F_a, M_total_a=M_a) if params.rigid else frame
    lib = FlightDynamics(params, None if params.rigid else frame)
    for k in range(n):
        out = lib.step(k * DT, DT, inputs)
    return out


def flat(out, rigid=True):
    i = out.inertial
    frame = np.r_[out.frame.v_a, out.frame.omega_a, out.frame.quat, out.frame.p_G] if rigid else np.zeros(0)
    return np.r_[frame, out.delta, out.delta_dot, out.thrust, out.rho, out.altitude, i.v_G, i.omega_G, i.euler, i.gamma]


def loads(u):
    for k in range(3):
        u.set(f"F_total_a[{k + 1}]", F_IN[k])
        u.set(f"M_total_a[{k + 1}]", M_IN[k])


@pytest.mark.parametrize("mode", ["rigid", "flexible"])
def test_validates_with_the_partner_names(built, mode):
    path, fmu = built[mode]
    assert validate_fmu(str(fmu)) == []
    u = Instance(fmu)
    assert u.md.coSimulation.modelIdentifier == "wing_tail_flightdyn"
    causality = {v.name: v.causality for v in u.md.modelVariables}
    frame = "output" if mode == "rigid" else "input"
    assert all(causality[v] == frame for v in FRAME) and all(causality[v] == "output" for v in OUT)
    assert ("F_total_a[3]" in causality) == (mode == "rigid") and causality["delta_T[1]"] == "parameter"
    schedule = {v.name: v for v in u.md.modelVariables}["delta_schedule[1]"]  # set by fmi2SetInteger
    assert schedule.type == "Enumeration" and schedule.declaredType.name == "ScheduleKind"
    assert [(i.name, int(i.value)) for i in schedule.declaredType.items] == [
        ("none", 0), ("step", 1), ("ramp", 2), ("doublet", 3)]
    u.close()


def test_rigid_fmu2slave_and_simulate_fmu_match_the_library(built):
    path, fmu = built["rigid"]
    u = Instance(fmu)
    loads(u)
    u.step(DT, N)
    got = u.real(*FRAME, *OUT)
    iterations = u.slave.getInteger([u.vr["midpoint_iterations"]])[0]
    u.close()
    expected = flat(direct(path, N))
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-13)
    assert 1 <= iterations < 20
    start = {f"F_total_a[{k + 1}]": F_IN[k] for k in range(3)} | {f"M_total_a[{k + 1}]": M_IN[k] for k in range(3)}
    res = simulate_fmu(str(fmu), stop_time=N * DT, step_size=DT, output_interval=DT, start_values=start,
                       output=FRAME + OUT)
    np.testing.assert_allclose([res[v][-1] for v in FRAME + OUT], expected, rtol=0, atol=1e-13)
    # the doublet is up at t0 + T/2 = 0.02 s and back to trim at t0 + 2T = 0.05 s; right engine stepped
    np.testing.assert_allclose(res["delta_elevator"][[0, 4, 10]], [0.02, 0.02 + np.radians(5), 0.02], atol=1e-12)
    # its rate: A pi/T at its steepest, t0 + T/4 = 0.015 s, and 0 at the top
    np.testing.assert_allclose(res["delta_dot_elevator"][[0, 3, 4]], [0.0, np.pi * np.radians(5) / 0.02, 0.0],
                               atol=1e-12)
    assert res["thrust[2]"][-1] == 15.0 and res["thrust[1]"][-1] == 12.0


def test_flexible_mode_maps_the_beam_frame(built):
    path, fmu = built["flexible"]
    frame = FlightInputs(np.array([-25.0, 0.1, 1.0]), np.array([0.01, 0.05, -0.02]),
                         euler_321_to_quat([0.1, 0.08, -0.2]), np.array([-3.0, 0.2, 12.0]))
    values = np.r_[frame.v_a, frame.omega_a, frame.quat, frame.p_G]
    u = Instance(fmu, start=dict(zip(FRAME, values)))
    u.step(DT, N)
    got = u.real(*OUT)
    u.close()
    expected = flat(direct(path, N, frame=frame), rigid=False)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-13)
    assert got[OUT.index("altitude")] == 20012.0 and got[OUT.index("euler[1]")] == pytest.approx(0.1)


def test_command_inputs_add_to_trim_and_schedule(built):
    """delta_input[1], thrust_input[k] set before each doStep: the commands after it are trim +
    schedule (the case's doublet and step, written out) + input, and the rigid body moves as
    FlightDynamics stepped with the same inputs."""
    path, fmu = built["rigid"]
    u = Instance(fmu)
    loads(u)
    lib = FlightDynamics(flight_params(load_case(path), DT))
    for k in range(N):
        d_in, T_in = 0.01 * np.sin(k + 1), np.array([0.5 * k, -0.25 * k])
        u.set("delta_input[1]", d_in)
        u.set("thrust_input[1]", T_in[0])
        u.set("thrust_input[2]", T_in[1])
        u.step(DT)
        out = lib.step(k * DT, DT, FlightInputs(F_total_a=F_IN, M_total_a=M_IN, delta_input=[d_in], thrust_input=T_in))
        t, tau = u.t, (u.t - 0.01) / 0.02  # doublet A = 5 deg from t0 = 0.01 s, T = 0.02 s; step of 3 N at 0.02 s
        bump = np.radians(5) * (1 - np.cos(2 * np.pi * tau)) / 2
        doublet = bump if 0 <= tau < 1 else -bump if 1 <= tau < 2 else 0.0
        expected = [0.02 + doublet + d_in, 12.0 + T_in[0], 12.0 + (3.0 if t >= 0.02 - 1e-12 else 0.0) + T_in[1]]
        np.testing.assert_allclose(u.real("delta_elevator", "thrust[1]", "thrust[2]"), expected, rtol=0, atol=1e-12)
        np.testing.assert_allclose(u.real(*FRAME), np.r_[out.frame.v_a, out.frame.omega_a, out.frame.quat,
                                                        out.frame.p_G], rtol=0, atol=1e-13)
    causality = {v.name: v.causality for v in u.md.modelVariables}
    assert causality["delta_input[1]"] == causality["thrust_input[2]"] == "input"
    u.close()


def test_libcosim_equals_fmpy(built):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave
    path, fmu = built["rigid"]
    u = Instance(fmu)
    refs = [u.vr[v] for v in FRAME + OUT]
    inputs = [u.vr[f"{v}[{k + 1}]"] for v in ("F_total_a", "M_total_a") for k in range(3)]
    u.close()
    ex = CosimExecution.from_step_size(step_size=int(DT * 1e9))
    idx = ex.add_local_slave(CosimLocalSlave(fmu_path=str(fmu), instance_name="flightdyn"))
    manipulator = CosimManipulator.create_override()
    ex.add_manipulator(manipulator)
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    manipulator.slave_real_values(idx, inputs, list(np.r_[F_IN, M_IN]))
    assert ex.step(N)
    got = obs.last_real_values(slave_index=idx, variable_references=refs)
    np.testing.assert_allclose(got, flat(direct(path, N)), rtol=1e-12, atol=1e-12)


def test_rollback_and_serialize_are_bit_exact(built):
    u = Instance(built["rigid"][1])
    loads(u)
    u.step(DT, 3)
    state = u.slave.getFMUstate()
    u.step(DT, 5)
    first = u.real(*FRAME, *OUT)
    u.slave.setFMUstate(state)
    u.t = 3 * DT  # the commands depend on time: step on from the restored instant
    u.step(DT, 5)
    assert u.real(*FRAME, *OUT) == first
    u.slave.setFMUstate(u.slave.deSerializeFMUstate(u.slave.serializeFMUstate(state)))
    u.t = 3 * DT
    u.step(DT, 5)
    assert u.real(*FRAME, *OUT) == first
    u.slave.freeFMUstate(state)
    u.close()


@pytest.mark.parametrize("mode", ["rigid", "flexible"])
def test_resources_hold_the_parameter_document_only(built, mode, tmp_path):
    """No case file in the FMU: its document is flight_params of the case at the case's communication
    step and stop time."""
    path, fmu = built[mode]
    case = load_case(path)
    with zipfile.ZipFile(fmu) as z:
        assert [n for n in model_data(z) if n.endswith(".json")] == ["resources/flightdyn.json"]  # no case.json
        (tmp_path / "flightdyn.json").write_bytes(z.read("resources/flightdyn.json"))
    expected = io.write(replace(flight_params(case, communication_step(case)), stop_time=stop_time(case)),
                        tmp_path / "expected.json")
    assert (tmp_path / "flightdyn.json").read_text() == expected.read_text()
    assert io.read(expected).dynamics == mode
    experiment = read_model_description(str(fmu)).defaultExperiment
    assert experiment.stepSize == str(communication_step(case))
    assert experiment.stopTime == "0.1"  # wing_tail's [study] dynamic t_end


def test_parameters_override_the_document_and_bad_ones_are_named(built):
    fmu = built["rigid"][1]
    u = Instance(fmu, start={"thrust_trim[1]": 20.0, "delta_schedule[1]": 0, "isa": False, "rho_0": 0.5})
    u.step(DT, 4)
    assert u.real("thrust[1]", "delta_elevator", "rho") == [20.0, 0.02, 0.5]
    u.close()
    assert_initialization_refused(fmu, {"delta_schedule[1]": 7}, "delta_schedule[1] = 7: not a schedule kind", DT)
    assert_initialization_refused(fmu, {"thrust_T[2]": 0.0}, "thrust channel 2 (right): duration: must be > 0", DT)


@pytest.mark.parametrize("mode, name", [("rigid", "M_total_a[2]"), ("flexible", "quat[3]")])
def test_nan_input_is_refused(built, mode, name):
    assert_step_refused(built[mode][1], DT, (name, np.nan), f"input {name} is not finite: step refused")


@pytest.mark.skipif(not CHECKER.exists(), reason="shared conformance checker not present")
@pytest.mark.parametrize("mode", ["rigid", "flexible"])
def test_conformance_checker(built, mode):
    run = subprocess.run([sys.executable, str(CHECKER), str(built[mode][1]), "--dt", str(DT)],
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0 and "FAIL" not in run.stdout, run.stdout + run.stderr


def test_a_vehicle_without_controls_or_engines_runs(tmp_path):
    """The free-flying Table 1 frame has neither control surfaces nor engines: its flightdyn FMU
    declares no channel parameters and still initialises and steps (each doStep OK), its
    altitude that of the frame input: altitude_0 + p_G[3]."""
    path = Path(__file__).resolve().parents[2] / "cases" / "frame_table1.toml"
    fmu = build_unit(load_case(path), "flightdyn", tmp_path)
    u = Instance(str(fmu), start={"altitude_0": 1000.0, "p_G[3]": 5.0})
    assert not any(n.startswith(("delta_", "thrust")) for n in u.vr)
    u.step(0.01, 3)  # raises FMICallException unless every doStep returns OK
    assert u.real("altitude", "v_G[3]", "euler[2]") == [1005.0, 0.0, 0.0]
    u.close()


@pytest.mark.parametrize("start, expected", [({"rho_0": -1.0, "isa": False}, "rho: must be > 0, got -1.0"),
                                             ({"mass": 0.0}, "mass")])
def test_bad_parameters_fail_initialization_naming_them(built, start, expected):
    assert_initialization_refused(built["rigid"][1], start, expected, DT)
