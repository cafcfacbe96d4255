"""SharpSlave: the pythonfmu Fmi2Slave that every sharpfmu FMU derives from.

A subclass declares its variables in `declare()`, builds its library object in `initialize()`
and advances it in `step(t, dt)`. The library is built when an output is first read in
initialization mode (importers such as libcosim read connected outputs there) and again at
exit of initialization mode if a parameter or input was set since; else at exit. Variables
are reached as numpy views in ``self.io``: read inputs/parameters from them, write outputs
*in place* (``self.io.R_a[...] = lib.R_a``). Everything that evolves in time must live in the object
returned by `initialize()` (``self.library``): FMU states are deep copies of it plus the buffers
(a subclass may keep less: ``save_library``/``restore_library``).

Every FMI call is checked against the instance's state (``states``: FMI 2.0's co-simulation state
machine) and its arguments; a refused call logs an fmi2Error message naming the call and changes
nothing. No exception escapes to pythonfmu except for a genuine fault (``_fatal``), which
pythonfmu reports as fmi2Fatal; the instance then answers every later call with fmi2Fatal.
"""
from abc import abstractmethod
import copy
import ctypes
import functools
import math
from pathlib import Path
import pickle
import sys
import time
from types import SimpleNamespace
from typing import ClassVar

import numpy as np
from pythonfmu import Fmi2Slave
from pythonfmu.enums import Fmi2Status

from .model_description import model_description
from .results import ResultsFile
from .states import SETTABLE, State, refusal
from .variables import TYPES, Declaration, Table

# Objects pythonfmu 0.7.0 releases once more after every exception that escapes a callback
# (PySlaveInstance::handle_py_exception -> cleanPyObject decrefs the class, the instance and its
# log queue without forgetting them, and uses them at the next call and again at
# fmi2FreeInstance): one reference to each is kept here per escaping exception, so they stay
# alive and a fatal instance answers fmi2Fatal instead of touching freed memory.
_KEPT_AFTER_FATAL = []


class _Message:
    """A log message as pythonfmu 0.7.0's binary reads it (PySlaveInstance::clearLogBuffer, once per
    message): it takes the attributes ``msg``, ``category`` and ``status`` with PyObject_GetAttr
    and never releases them, which leaked every message's text (224 B per message, measured).
    ``msg`` gives that reference back as the binary takes it; ``category`` and ``status`` are
    shared constants, whose extra references cost nothing. Python code reads ``text``."""

    __slots__ = ("text", "category", "status")

    def __init__(self, status, category, text):
        self.status, self.category, self.text = status, sys.intern(category), str(text)

    @property
    def msg(self):
        text = self.text
        ctypes.pythonapi.Py_DecRef(ctypes.py_object(text))
        return text


class FatalError(RuntimeError):
    """The instance is unusable (pythonfmu returns fmi2Fatal for an escaping exception)."""


def fmi_call(name, refused=lambda self, *args: None):
    """Decorate the callback of FMI function ``name``: refused (logged fmi2Error, ``refused(self,
    *args)`` returned) in a state where the standard does not allow it; fmi2Fatal once fatal. A
    getter of no variables reads nothing and is answered in every state: the Linux binary
    (calls.c) calls one to relay the queued messages before fmi2FreeInstance."""
    getter = name in {f"fmi2Get{t}" for t in TYPES.values()}

    def decorate(method):
        @functools.wraps(method)
        def call(self, *args):
            if getter and len(args[0]) == 0 and self._state is not State.FATAL:
                return []
            if self._state is State.FATAL:
                raise self._fatal(f"{name}: refused, this instance failed fatally before ({self._fatal_reason}): "
                                  "free it")
            message = refusal(name, self._state)
            if message:
                self._error(f"{message}: {self._failure}" if self._state is State.ERROR else message)
                return refused(self, *args)
            try:
                return method(self, *args)
            except Exception as e:
                self._fatal_reason = f"{name}: {type(e).__name__}: {e}"
                raise self._fatal(self._fatal_reason) from e
        return call
    return decorate

class SharpSlave(Fmi2Slave):
    """FMI 2.0 co-simulation slave over flat numpy buffers, with whole-state save/restore."""

    model_name: ClassVar[str | None] = None  # set by the generated entry script (build_fmu)
    description: ClassVar[str | None] = None
    step_size: ClassVar[float] = 0.01  # DefaultExperiment stepSize
    stop_time: ClassVar[float | None] = None  # DefaultExperiment stopTime (None: not written)
    entry_warnings: ClassVar[list] = []  # set by the FMU's entry module (entry_point.entry_class)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for warning in self.entry_warnings:
            self.log(warning, Fmi2Status.warning)
        self.modelName = self.model_name or type(self).__name__
        self.resources = Path(self.resources) if self.resources else None
        self.library = None
        self._failure = None  # reason initialization failed (the instance is then in State.ERROR)
        self._state, self._time = State.INSTANTIATED, 0.0  # FMI state, current communication point
        self._fatal_reason = None
        self._built_from = None  # parameters and inputs the library was built from in init mode
        self._tables = {t: Table(t) for t in TYPES.values()}
        self.parameter("results_csv", "", type=str,
                       description="file this FMU writes time and every Real output to after each doStep, "
                                   "at full precision (empty: none)")
        self._results = None  # ResultsFile, opened at the first doStep: not FMU state
        self.declare()
        views = {}
        for table in self._tables.values():
            views.update(table.allocate())
        self.io = SimpleNamespace(**views)
        self._real = self._tables["Real"]
        self._settings_refs = {t: np.concatenate([tab.parameter_refs, tab.input_refs]).astype(int)
                               for t, tab in self._tables.items()}
        self._settable = {t: {state: tab.mask(causalities) for state, causalities in SETTABLE.items()}
                          for t, tab in self._tables.items()}

    # ---- hooks for subclasses -------------------------------------------------------------
    @abstractmethod
    def declare(self):
        """Declare variables with `parameter`, `input` and `output`; may read self.resources."""

    @abstractmethod
    def initialize(self):
        """Build and return the library object from resources and parameters; write initial outputs."""

    @abstractmethod
    def step(self, t: float, dt: float):
        """Advance self.library from t to t + dt: read inputs from self.io, write outputs to it."""

    # ---- declarations ---------------------------------------------------------------------
    def _declare(self, name, causality, type_, **fields):
        decl = Declaration(name=name, type=TYPES[type_], causality=causality, **fields)
        if any(name == d.name for t in self._tables.values() for d in t.declarations):
            raise ValueError(f"variable {name!r} declared twice")
        self._tables[decl.type].add(decl)

    def parameter(self, name, start, *, description, unit=None, shape=(), type=float, enumeration=None):
        """Declare a fixed parameter (set before initialization) with its start value; an
        ``enumeration`` (variables.Enumeration) makes an int parameter of that FMI type."""
        self._declare(name, "parameter", type, shape=tuple(shape), unit=unit, description=description, start=start,
                      enumeration=enumeration)

    def input(self, name, *, description, unit=None, shape=(), start=0, type=float):
        """Declare an input (set before each doStep); NaN/inf values are refused by doStep."""
        self._declare(name, "input", type, shape=tuple(shape), unit=unit, description=description, start=start)

    def output(self, name, *, description, unit=None, shape=(), type=float, depends_on=()):
        """Declare an output, computed at initialization and by every step; `depends_on` lists
        the inputs it depends on directly (none by default: outputs change only in doStep)."""
        self._declare(name, "output", type, shape=tuple(shape), unit=unit, description=description,
                      depends_on=tuple(depends_on))

    def input_port(self, port, *, start=None, description=None, **sizes):
        """Declare the input of a ``sharpfmu.common.ports.Port`` (its name, unit, shape for
        ``sizes``); ``start`` overrides the port's, ``description`` its text."""
        self.input(port.name, shape=port.sized(**sizes), unit=port.unit if port.type is float else None, type=port.type,
                   start=port.start if start is None else start, description=description or port.description)

    def output_port(self, port, *, description=None, **sizes):
        """Declare the output of a Port (see ``input_port``)."""
        self.output(port.name, shape=port.sized(**sizes), unit=port.unit if port.type is float else None, type=port.type,
                    description=description or port.description)

    def parameter_port(self, port, start, *, description=None, **sizes):
        """Declare the parameter of a Port (the START parameters the master sets)."""
        self.parameter(port.name, start, shape=port.sized(**sizes), unit=port.unit if port.type is float else None, type=port.type,
                       description=description or port.description)

    def resource(self, name: str) -> Path:
        """Path of a model-data file in the FMU's resources/ folder."""
        return self.resources / name

    def to_xml(self, model_options=None):
        """The modelDescription (pythonfmu's builder writes what this returns)."""
        return model_description(self, list(self._tables.values()))

    # ---- FMI callbacks ----------------------------------------------------------------------
    def log(self, msg, status=Fmi2Status.ok, category=None, debug=None):
        """Queue a message for the binary to pass to the host's logger (pythonfmu's ``log``,
        without its leak: ``_Message``)."""
        if category is None:
            category = f"logStatus{status.name.capitalize()}"
            category = category if category in self.log_categories else "logAll"
        self.log_queue.append(_Message(status, category, msg))

    def _error(self, message: str):
        self.log(message, Fmi2Status.error)

    def _fatal(self, reason: str) -> FatalError:
        """Enter State.FATAL; the exception to raise (pythonfmu: fmi2Fatal, logged with ``reason``).
        Messages still queued go into its text: the binary would pass them on with the exception
        still set, when no Python code (``_Message.msg``, a Python host's logger) may run."""
        self._state = State.FATAL
        reason = "; ".join([m.text for m in self.log_queue] + [reason])
        self.log_queue.clear()
        _KEPT_AFTER_FATAL.extend((type(self), self, self.log_queue))
        return FatalError(reason)

    @fmi_call("fmi2SetupExperiment")
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        if not math.isfinite(start_time):
            return self._error(f"fmi2SetupExperiment: startTime = {start_time} is not finite")
        self._time = float(start_time)

    @fmi_call("fmi2EnterInitializationMode")
    def enter_initialization_mode(self):
        self._state, self._built_from = State.INITIALIZATION, None

    @fmi_call("fmi2ExitInitializationMode")
    def exit_initialization_mode(self):
        if self._built_from is None or not self._same_settings(self._built_from):
            self._build()
        self._state = State.ERROR if self._failure else State.STEP_COMPLETE
        if self._failure:
            self._error(f"fmi2ExitInitializationMode: {self._failure}")
        else:
            self.log(f"initialised at t = {self._time!r} s")

    @fmi_call("fmi2Terminate")
    def terminate(self):
        self._state = State.TERMINATED

    def _settings(self):
        """Copies of the parameter and input scalars of every type (what the library is built from)."""
        return [tab.buffer[self._settings_refs[t]].copy() for t, tab in self._tables.items()]

    def _same_settings(self, settings):
        return all(np.array_equal(a, b) for a, b in zip(settings, self._settings()))

    def _build(self):
        """self.library from the current parameters and inputs (initial outputs written)."""
        self._failure, self.library = None, None
        try:
            bad = self._real.first_nonfinite(self._real.parameter_refs)
            if bad:
                raise ValueError(f"parameter {bad} is not finite")
            self.library = self.initialize()
        except Exception as e:  # the instance goes to State.ERROR at exit of initialization mode
            self._failure = f"initialization failed: {type(e).__name__}: {e}"

    def _publish_initial_outputs(self, table, vrs):
        """In initialization mode, when outputs are read, (re)build the library if the parameters
        or inputs changed since it was built (so that the outputs are the initial ones)."""
        if not (self._state is State.INITIALIZATION and np.isin(vrs, table.output_refs).any()):
            return
        if self._built_from is None or not self._same_settings(self._built_from):
            self._built_from = self._settings()
            self._build()

    @fmi_call("fmi2DoStep", refused=lambda self, *args: False)
    def do_step(self, current_time: float, step_size: float) -> bool:
        h = step_size
        if not (math.isfinite(h) and h > 0):
            self._error(f"fmi2DoStep: communicationStepSize = {h!r} refused: it must be finite and > 0")
            return False
        if not abs(current_time - self._time) <= 1e-9 * max(h, abs(self._time)):  # hosts' time rounding
            self._error(f"fmi2DoStep: currentCommunicationPoint = {current_time!r} refused: this instance is at "
                        f"t = {self._time!r} (step on from there, or restore an FMU state of that time)")
            return False
        bad = self._real.first_nonfinite(self._real.input_refs)
        if bad:
            return self._discard(f"input {bad} is not finite: step refused")
        wall = time.perf_counter()
        try:
            if self._results is None and self.io.results_csv.item():
                self._results = ResultsFile(str(self.io.results_csv.item()), self._real.output_names())
                self._results.write(current_time, self._real.buffer[self._real.output_refs])
            self.step(current_time, h)
        except Exception as e:
            return self._discard(f"step at t={current_time} failed: {type(e).__name__}: {e}")
        bad = self._real.first_nonfinite(self._real.output_refs)
        if bad:
            return self._discard(f"step at t={current_time} gave non-finite output {bad}")
        if self._results is not None:
            self._results.write(current_time + h, self._real.buffer[self._real.output_refs])
        self._time = current_time + h
        self.log(f"doStep t = {current_time!r} -> {self._time!r} s in {time.perf_counter() - wall:.3g} s of wall time")
        return True

    def _discard(self, reason: str) -> bool:
        """fmi2Discard: the step was not done (state stepFailed: restore a state, or terminate)."""
        self._state = State.STEP_FAILED
        self.log(reason, Fmi2Status.discard)
        return False

    @staticmethod
    def _refs(vrs) -> np.ndarray:
        """``vrs`` as an index array. Value references are unsigned 32-bit; pythonfmu passes them as
        C ints, so those above 2**31 arrive negative: masked back, no index wraps around."""
        return np.asarray(vrs, dtype=np.int64) & 0xFFFFFFFF

    def _bad_ref(self, call, table, refs):
        """Log the fmi2Error of a value reference that is not one of ``table``'s."""
        bad = int(refs[refs >= table.size][0])
        self._error(f"{call}: value reference {bad} is not one of this FMU's {table.type} variables "
                    f"(0 to {table.size - 1})")

    def _get(self, type_, vrs):
        table, refs = self._tables[type_], self._refs(vrs)
        try:  # an index out of range raises: no bounds check on the hot path
            values = table.buffer[refs]
        except IndexError:
            self._bad_ref(f"fmi2Get{type_}", table, refs)
            return _nulls(self, type_, vrs)
        if self._state is State.INITIALIZATION:
            self._publish_initial_outputs(table, refs)
            values = table.buffer[refs]
        return values.tolist()

    def _set(self, type_, vrs, values):
        table, call, refs = self._tables[type_], f"fmi2Set{type_}", self._refs(vrs)
        try:
            settable = self._settable[type_][self._state][refs]
        except IndexError:
            return self._bad_ref(call, table, refs)
        if not settable.all():
            decl, name = table.declaration(int(refs[~settable][0]))
            why = "an output: it cannot be set" if decl.causality == "output" else \
                "a fixed parameter: it can be set only before fmi2ExitInitializationMode"
            return self._error(f"{call}: {name} is {why} (state {self._state.value}); nothing set")
        table.buffer[refs] = values

    @fmi_call("fmi2GetReal", refused=lambda self, vrs: _nulls(self, "Real", vrs))
    def get_real(self, vrs):
        return self._get("Real", vrs)

    @fmi_call("fmi2SetReal")
    def set_real(self, vrs, values):
        self._set("Real", vrs, values)

    @fmi_call("fmi2GetInteger", refused=lambda self, vrs: _nulls(self, "Integer", vrs))
    def get_integer(self, vrs):
        return self._get("Integer", vrs)

    @fmi_call("fmi2SetInteger")
    def set_integer(self, vrs, values):
        self._set("Integer", vrs, values)

    @fmi_call("fmi2GetBoolean", refused=lambda self, vrs: _nulls(self, "Boolean", vrs))
    def get_boolean(self, vrs):
        return self._get("Boolean", vrs)

    @fmi_call("fmi2SetBoolean")
    def set_boolean(self, vrs, values):
        self._set("Boolean", vrs, values)

    @fmi_call("fmi2GetString", refused=lambda self, vrs: _nulls(self, "String", vrs))
    def get_string(self, vrs):
        return [str(v) for v in self._get("String", vrs)]

    @fmi_call("fmi2SetString")
    def set_string(self, vrs, values):
        self._set("String", vrs, [str(v) for v in values])

    # ---- FMU state ------------------------------------------------------------------------
    @fmi_call("fmi2GetFMUstate")
    def _get_fmu_state(self):
        return {"model": self.modelName, "library": self.save_library(), "failure": self._failure,
                "fmi": (self._state, self._time), "buffers": {t: tab.buffer.copy() for t, tab in self._tables.items()}}

    @fmi_call("fmi2SetFMUstate")
    def _set_fmu_state(self, state):
        problem = _state_problem(self, state)
        if problem:
            return self._error(f"fmi2SetFMUstate: {problem}; state not changed")
        self.restore_library(state["library"])
        self._failure = state["failure"]
        self._state, self._time = state["fmi"]
        for t, tab in self._tables.items():
            tab.buffer[:] = state["buffers"][t]

    def save_library(self):
        """What an FMU state keeps of ``self.library``: a deep copy. A subclass whose library keeps
        its evolving state apart from constant model data may copy only the former (BeamSlave)."""
        return copy.deepcopy(self.library)

    def restore_library(self, saved):
        """``self.library`` back at ``save_library()``'s ``saved``, which stays valid for another restore."""
        self.library = copy.deepcopy(saved)

    # pythonfmu calls these two on the class (no instance to log to): they never raise
    @staticmethod
    def _fmu_state_to_bytes(state) -> bytes:
        try:
            return pickle.dumps(state, protocol=pickle.HIGHEST_PROTOCOL)
        except Exception:  # e.g. out of memory: deserialized, the empty bytes are refused by fmi2SetFMUstate
            return b""

    @staticmethod
    def _fmu_state_from_bytes(data: bytes):
        try:
            return pickle.loads(data)
        except Exception as e:
            return {"invalid": f"the serialized state could not be read ({type(e).__name__}: {e})"}


def _nulls(slave, type_, vrs) -> list:
    """What a refused getter returns: one neutral value per value reference (NaN for Reals)."""
    return [{"Real": math.nan, "Integer": 0, "Boolean": False, "String": ""}[type_]] * len(vrs)


def _state_problem(slave, state) -> str | None:
    """Why ``state`` is not an FMU state of ``slave``'s model (None: it is)."""
    if isinstance(state, dict) and "invalid" in state:
        return state["invalid"]
    if not (isinstance(state, dict) and {"model", "library", "failure", "fmi", "buffers"} <= state.keys()):
        return "not an FMU state of this FMU"
    if state["model"] != slave.modelName or any(
            state["buffers"].get(t) is None or state["buffers"][t].shape != tab.buffer.shape
            for t, tab in slave._tables.items()):
        return f"a state of model {state['model']!r}, not of this instance's {slave.modelName!r}"
    return None
