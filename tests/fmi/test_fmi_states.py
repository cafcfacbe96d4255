"""The FMI 2.0 co-simulation state machine (FMI 2.0.x section 4.2.4) through fmpy's FMU2Slave,
called as a host calls: each refused call logs an fmi2Error message naming the call and the
state (or the argument) and changes nothing; the instance goes on from where it was. Calls that
could crash the host (invalid value references, a fatal fault, reset) run in subprocesses."""
import math
import textwrap

import numpy as np
import pytest

from fmi_helpers import (FMI2_ERROR, FMI2_FATAL, FMI2_OK, Instance, LogCapture, refused,
                         run_python)
from toy_models import LagSlave, SavingLag

DT = 0.05  # the lag's stepSize


@pytest.fixture
def lag(fmus):
    """A lag instance in state instantiated, logging (``.log``)."""
    log = LogCapture()
    u = Instance(fmus["lag"], callbacks=log.callbacks, logging=True, initialize=False)
    u.log = log
    yield u
    u.slave.freeInstance()


def y(u):
    return u.slave.getReal([u.vr["y"]])[0]


def test_a_normal_life_logs_no_error(lag):
    lag.initialize({"tau": 0.2})
    lag.step(DT, 3)
    assert y(lag) == pytest.approx(1 - math.exp(-3 * DT / 0.2), rel=1e-14)  # exact for a held input
    lag.slave.terminate()
    assert {status for status, _ in lag.log.records} == {FMI2_OK}  # debug messages only (logging on)
    assert [m.split(" in ")[0] for m in lag.log.messages] == [
        "initialised at t = 0.0 s", "doStep t = 0.0 -> 0.05 s", "doStep t = 0.05 -> 0.1 s",
        "doStep t = 0.1 -> 0.15000000000000002 s"]


@pytest.mark.parametrize("state", ["instantiated", "initializationMode", "terminated"])
def test_do_step_outside_step_complete_is_refused(lag, state):
    if state != "instantiated":
        lag.slave.setupExperiment(startTime=0.0)
        lag.slave.enterInitializationMode()
    if state == "terminated":
        lag.slave.exitInitializationMode()
        lag.step(DT)
        lag.slave.terminate()
    refused(lag.slave.doStep, lag.t, DT)
    assert lag.log.logged(FMI2_ERROR, f"fmi2DoStep is not allowed in state {state} "
                                      "(FMI 2.0 co-simulation: only in stepComplete)"), lag.log.records
    if state == "terminated":
        assert y(lag) == pytest.approx(1 - math.exp(-DT / 0.3), rel=1e-14)  # one step, not two


def test_calls_out_of_sequence_are_refused_and_change_nothing(lag):
    refused(lag.slave.exitInitializationMode)  # without enterInitializationMode
    assert lag.log.logged(FMI2_ERROR, "fmi2ExitInitializationMode is not allowed in state instantiated")
    refused(lag.slave.getReal, [lag.vr["y"]])
    assert lag.log.logged(FMI2_ERROR, "fmi2GetReal is not allowed in state instantiated")
    refused(lag.slave.terminate)
    assert lag.log.logged(FMI2_ERROR, "fmi2Terminate is not allowed in state instantiated")
    lag.initialize()  # still instantiated: the normal sequence works
    refused(lag.slave.enterInitializationMode)
    refused(lag.slave.setupExperiment, startTime=0.0)
    assert lag.log.logged(FMI2_ERROR, "fmi2EnterInitializationMode is not allowed in state stepComplete")
    assert lag.log.logged(FMI2_ERROR, "fmi2SetupExperiment is not allowed in state stepComplete")
    lag.step(DT)
    lag.slave.terminate()
    refused(lag.slave.terminate)
    refused(lag.slave.setReal, [lag.vr["u"]], [2.0])
    assert lag.log.logged(FMI2_ERROR, "fmi2SetReal is not allowed in state terminated")
    assert y(lag) == pytest.approx(1 - math.exp(-DT / 0.3), rel=1e-14)  # outputs still readable


def test_fixed_parameter_after_initialization_is_refused_inputs_are_not(lag):
    lag.initialize({"tau": 0.2})
    refused(lag.slave.setReal, [lag.vr["tau"]], [5.0])
    assert lag.log.logged(FMI2_ERROR, "fmi2SetReal: tau is a fixed parameter: it can be set only before "
                                      "fmi2ExitInitializationMode (state stepComplete); nothing set")
    refused(lag.slave.setInteger, [lag.vr["method"]], [1])
    assert lag.slave.getReal([lag.vr["tau"]]) == [0.2]
    assert lag.slave.getInteger([lag.vr["method"]]) == [0]
    lag.slave.setReal([lag.vr["u"]], [3.0])  # an input: allowed
    lag.step(DT)
    assert y(lag) == pytest.approx(3.0 * (1 - math.exp(-DT / 0.2)), rel=1e-14)  # still tau = 0.2
    refused(lag.slave.setReal, [lag.vr["u"], lag.vr["y"]], [1.0, 7.0])  # an output: never settable
    assert lag.log.logged(FMI2_ERROR, "fmi2SetReal: y is an output: it cannot be set")
    assert lag.slave.getReal([lag.vr["u"], lag.vr["y"]])[0] == 3.0  # the whole call refused


def test_communication_point_must_be_the_current_time_unless_restored(lag):
    lag.initialize()
    lag.step(DT, 2)
    state = lag.slave.getFMUstate()
    refused(lag.slave.doStep, 0.0, DT)  # a point of the past without restoring
    assert lag.log.logged(FMI2_ERROR, "fmi2DoStep: currentCommunicationPoint = 0.0 refused: this instance is at "
                                      "t = 0.1"), lag.log.records
    refused(lag.slave.doStep, 0.2, DT)  # a gap
    lag.step(DT, 2)
    after_four = y(lag)
    lag.slave.setFMUstate(state)  # back to t = 0.1: stepping on from there is allowed
    lag.t = 2 * DT
    lag.step(DT, 2)
    assert y(lag) == after_four
    lag.slave.freeFMUstate(state)
    assert 1 - math.exp(-4 * DT / 0.3) == pytest.approx(after_four, rel=1e-14)


def test_a_library_that_saves_itself_is_restored_in_place_and_never_shared():
    """A library with save()/restore() (SavingLag): an FMU state holds what it saves, the instance keeps
    its library object when restored, a state may be restored twice, and a state deserialized into a
    second instance gives that instance a copy of its own (no library shared between instances)."""
    def lag(name):
        slave = LagSlave(instance_name=name)
        slave.setup_experiment(0.0)
        slave.enter_initialization_mode()
        slave.exit_initialization_mode()
        slave.library = SavingLag(0.3)
        return slave

    def step(slave, t, n=1):
        for k in range(n):
            assert slave.do_step(t + k * DT, DT)
        return float(slave.io.y)

    first = lag("first")
    library = first.library
    step(first, 0.0, 2)
    state = first._get_fmu_state()
    after = [step(first, 2 * DT, 3)]
    for _ in range(2):
        first._set_fmu_state(state)
        assert first.library is library and float(first.io.y) == library.y
        after.append(step(first, 2 * DT, 3))
    assert after[0] == after[1] == after[2]  # bit for bit
    assert after[0] == pytest.approx(1 - math.exp(-5 * DT / 0.3), rel=1e-14)  # exact for a held input
    second = lag("second")
    second._set_fmu_state(LagSlave._fmu_state_from_bytes(LagSlave._fmu_state_to_bytes(state)))
    assert second.library is not library and second.library.tau == 0.3
    assert step(second, 2 * DT, 3) == after[0]
    first._set_fmu_state(state)
    second._set_fmu_state(state)  # the first's own state, in memory: the second copies the library
    assert second.library is not library
    step(second, 2 * DT, 3)
    assert first.library.y == library.y == first._get_fmu_state()["library"][1] == state["library"][1]


@pytest.mark.parametrize("h", [0.0, -0.05, math.nan, math.inf])
def test_step_size_must_be_finite_and_positive(lag, h):
    lag.initialize()
    refused(lag.slave.doStep, 0.0, h)
    assert lag.log.logged(FMI2_ERROR, f"fmi2DoStep: communicationStepSize = {h!r} refused: it must be finite "
                                      "and > 0"), lag.log.records
    lag.step(DT)  # still stepComplete at t = 0
    assert y(lag) == pytest.approx(1 - math.exp(-DT / 0.3), rel=1e-14)


def test_a_discarded_step_leaves_step_failed_until_a_state_is_restored(lag):
    lag.initialize()
    state = lag.slave.getFMUstate()
    lag.slave.setReal([lag.vr["u"]], [math.nan])
    refused(lag.slave.doStep, 0.0, DT)  # fmi2Discard: input not finite
    refused(lag.slave.doStep, 0.0, DT)
    assert lag.log.logged(FMI2_ERROR, "fmi2DoStep is not allowed in state stepFailed")
    lag.slave.setFMUstate(state)  # u = 1 again, stepComplete at t = 0
    lag.step(DT)
    assert y(lag) == pytest.approx(1 - math.exp(-DT / 0.3), rel=1e-14)


def test_a_state_of_another_fmu_or_unreadable_bytes_are_refused(fmus, lag):
    lag.initialize()
    chain = Instance(fmus["chain"])
    foreign = chain.slave.getFMUstate()
    blob = chain.slave.serializeFMUstate(foreign)
    refused(lag.slave.setFMUstate, lag.slave.deSerializeFMUstate(blob))
    assert lag.log.logged(FMI2_ERROR, "fmi2SetFMUstate: a state of model 'chain', not of this instance's 'lag'")
    refused(lag.slave.setFMUstate, lag.slave.deSerializeFMUstate(b"not a state"))
    assert lag.log.logged(FMI2_ERROR, "fmi2SetFMUstate: the serialized state could not be read")
    lag.step(DT)  # unchanged
    assert y(lag) == pytest.approx(1 - math.exp(-DT / 0.3), rel=1e-14)
    chain.slave.freeFMUstate(foreign)
    chain.close()


def test_invalid_value_references_are_refused_and_the_host_goes_on(fmus):
    run = run_python(textwrap.dedent(f"""
        from fmi_helpers import Instance, LogCapture, refused
        log = LogCapture()
        u = Instance({str(fmus['lag'])!r}, callbacks=log.callbacks, logging=True)
        refused(u.slave.getReal, [u.vr["y"], 4000000000])
        refused(u.slave.setReal, [99], [1.0])
        refused(u.slave.getInteger, [7])
        refused(u.slave.getString, [3])
        u.step({DT}, 2)
        print(u.real("y")[0])
        print([m for m in log.messages if "value reference" in m])
        u.close()
    """))
    assert run.returncode == 0, run.stderr[-3000:]
    lines = run.stdout.splitlines()
    assert float(lines[-2]) == pytest.approx(1 - math.exp(-2 * DT / 0.3), rel=1e-14)
    assert lines[-1] == str([f"fmi2{call}: value reference {vr} is not one of this FMU's {kind} variables (0 to {n})"
                             for call, vr, kind, n in (("GetReal", 4000000000, "Real", 2), ("SetReal", 99, "Real", 2),
                                                       ("GetInteger", 7, "Integer", 0), ("GetString", 3, "String", 0))])


def test_after_a_fatal_fault_every_call_is_fatal_and_nothing_crashes(fmus):
    """faulty.fmu's state cannot be copied: fmi2GetFMUstate is fmi2Fatal (pythonfmu: an escaping
    exception); every later call is fmi2Fatal too, fmi2FreeInstance is safe, the process exits 0
    (pythonfmu releases the instance at the fault and used it again: a segfault before)."""
    run = run_python(textwrap.dedent(f"""
        from fmpy.fmi1 import FMICallException
        from fmi_helpers import Instance, LogCapture
        log = LogCapture()
        u = Instance({str(fmus['faulty'])!r}, callbacks=log.callbacks, logging=True)
        u.step({DT})
        calls = [("getFMUstate", ()), ("doStep", ({DT}, {DT})), ("getReal", ([u.vr["y"]],)),
                 ("setReal", ([u.vr["u"]], [2.0])), ("getFMUstate", ()), ("terminate", ())]
        for name, args in calls:
            try:
                getattr(u.slave, name)(*args)
                print(name, "returned")
            except FMICallException as e:
                print(name, e.status)
        u.slave.freeInstance()
        failures = [(s, m) for s, m in log.records if s != 0]  # not the debug messages
        print([s for s, m in failures])
        print(failures[0][1].splitlines()[-1])
        print("exit")
    """))
    assert run.returncode == 0, run.stderr[-3000:]
    lines = run.stdout.splitlines()
    assert lines[:6] == [f"{name} {FMI2_FATAL}" for name in ("getFMUstate", "doStep", "getReal", "setReal",
                                                              "getFMUstate", "terminate")], run.stdout
    assert lines[6] == str([FMI2_FATAL] * 6)
    assert "fmi2GetFMUstate: TypeError: cannot pickle '_thread.lock' object" in lines[7]
    assert lines[-1] == "exit"


def test_reset_then_initialize_gives_a_fresh_instances_results(fmus):
    """fmi2Reset (pythonfmu: a new Python instance) from stepComplete, with a logging callback, in
    a subprocess: back to instantiated with the start values; re-initialised, the same outputs
    bit for bit as a fresh instance; the process exits 0."""
    run = run_python(textwrap.dedent(f"""
        from fmi_helpers import Instance, LogCapture
        log = LogCapture()
        fresh = Instance({str(fmus['chain'])!r}, start={{"damping": 0.7}})
        fresh.set("F[2]", 3.0)
        fresh.step(0.01, 20)
        names = ["x[1]", "x[2]", "x[3]", "v[1]", "v[2]", "v[3]", "energy"]
        ref = fresh.real(*names)
        fresh.close()
        u = Instance({str(fmus['chain'])!r}, start={{"damping": 0.2}}, callbacks=log.callbacks, logging=True)
        u.set("F[1]", -1.0)
        u.step(0.01, 7)
        for _ in range(2):
            u.slave.reset()
            u.t = 0.0
            u.initialize({{"damping": 0.7}})
            u.set("F[2]", 3.0)
            u.step(0.01, 20)
            print(u.real(*names) == ref, u.real("F[1]"))
        u.close()
        print([r for r in log.records if r[0] != 0])  # not debug messages
    """))
    assert run.returncode == 0, run.stderr[-3000:]
    assert run.stdout.splitlines() == ["True [0.0]", "True [0.0]", "[]"]


def test_a_message_logged_in_the_constructor_reaches_the_host_and_free_is_clean(fmus):
    """pythonfmu 0.7.0 deletes its logger before its Python instance, whose destructor relays the
    messages still queued through the freed logger: a segfault at every fmi2FreeInstance right
    after fmi2Instantiate of an FMU whose constructor logs (or heap corruption found later). The
    Linux binary relays the queue before freeing (calls.c)."""
    run = run_python(textwrap.dedent(f"""
        from fmi_helpers import Instance, LogCapture
        log = LogCapture()
        for k in range(3):
            Instance({str(fmus['greeting'])!r}, name=f"i{{k}}", callbacks=log.callbacks, initialize=False).slave.freeInstance()
        print(log.messages)
    """))
    assert run.returncode == 0, run.stderr[-3000:]
    assert run.stdout.splitlines()[-1] == str(["hello from __init__"] * 3)
