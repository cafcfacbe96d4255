"""SharpSlave: the pythonfmu Fmi2Slave that every sharpfmu FMU derives from.

A subclass declares its variables in `declare()`, builds its library object in `initialize()`
and advances it in `step(t, dt)`. The library is built when an output is first read in
initialization mode (importers such as libcosim read connected outputs there) and again at
exit of initialization mode if a parameter or input was set since; else at exit. Variables
are reached as numpy views in ``self.io``: read inputs/parameters from them, write outputs
*in place* (``self.io.R_a[...] = lib.R_a``). Everything that evolves in time must live in the object
returned by `initialize()` (``self.library``): FMU states are deep copies of it plus the buffers.
"""
from abc import abstractmethod
import copy
from pathlib import Path
import pickle
from types import SimpleNamespace
from typing import ClassVar

import numpy as np
from pythonfmu import Fmi2Slave
from pythonfmu.enums import Fmi2Status

from .model_description import model_description
from .results import ResultsFile
from .variables import TYPES, Declaration, Table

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
        self._failure = None  # reason initialization failed, reported by every doStep
        self._init_mode = False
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
    def enter_initialization_mode(self):
        self._init_mode, self._built_from = True, None

    def exit_initialization_mode(self):
        self._init_mode = False
        if self._built_from is None or not self._same_settings(self._built_from):
            self._build()
        if self._failure:
            self.log(self._failure, Fmi2Status.error)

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
        except Exception as e:  # reported by doStep; an escaping exception would be fmi2Fatal
            self._failure = f"initialization failed: {type(e).__name__}: {e}"

    def _publish_initial_outputs(self, table, vrs):
        """In initialization mode, when outputs are read, (re)build the library if the parameters
        or inputs changed since it was built (so that the outputs are the initial ones)."""
        if not (self._init_mode and np.isin(vrs, table.output_refs).any()):
            return
        if self._built_from is None or not self._same_settings(self._built_from):
            self._built_from = self._settings()
            self._build()

    def do_step(self, current_time: float, step_size: float) -> bool:
        if self._failure:
            return self._discard(self._failure)
        bad = self._real.first_nonfinite(self._real.input_refs)
        if bad:
            return self._discard(f"input {bad} is not finite: step refused")
        try:
            if self._results is None and self.io.results_csv.item():
                self._results = ResultsFile(str(self.io.results_csv.item()), self._real.output_names())
                self._results.write(current_time, self._real.buffer[self._real.output_refs])
            self.step(current_time, step_size)
        except Exception as e:
            return self._discard(f"step at t={current_time} failed: {type(e).__name__}: {e}")
        bad = self._real.first_nonfinite(self._real.output_refs)
        if bad:
            return self._discard(f"step at t={current_time} gave non-finite output {bad}")
        if self._results is not None:
            self._results.write(current_time + step_size, self._real.buffer[self._real.output_refs])
        return True

    def _discard(self, reason: str) -> bool:
        self.log(reason, Fmi2Status.discard)
        return False

    def get_real(self, vrs):
        self._publish_initial_outputs(self._real, vrs)
        return self._real.buffer[vrs].tolist()

    def set_real(self, vrs, values):
        self._real.buffer[vrs] = values

    def get_integer(self, vrs):
        self._publish_initial_outputs(self._tables["Integer"], vrs)
        return self._tables["Integer"].buffer[vrs].tolist()

    def set_integer(self, vrs, values):
        self._tables["Integer"].buffer[vrs] = values

    def get_boolean(self, vrs):
        self._publish_initial_outputs(self._tables["Boolean"], vrs)
        return self._tables["Boolean"].buffer[vrs].tolist()

    def set_boolean(self, vrs, values):
        self._tables["Boolean"].buffer[vrs] = values

    def get_string(self, vrs):
        return [str(v) for v in self._tables["String"].buffer[vrs]]

    def set_string(self, vrs, values):
        self._tables["String"].buffer[vrs] = [str(v) for v in values]

    # ---- FMU state ------------------------------------------------------------------------
    def _get_fmu_state(self):
        return {"library": copy.deepcopy(self.library), "failure": self._failure,
                "buffers": {t: tab.buffer.copy() for t, tab in self._tables.items()}}

    def _set_fmu_state(self, state):
        self.library = copy.deepcopy(state["library"])  # the saved state may be restored again
        self._failure = state["failure"]
        for t, tab in self._tables.items():
            tab.buffer[:] = state["buffers"][t]

    @staticmethod
    def _fmu_state_to_bytes(state) -> bytes:
        return pickle.dumps(state, protocol=pickle.HIGHEST_PROTOCOL)

    @staticmethod
    def _fmu_state_from_bytes(data: bytes):
        return pickle.loads(data)
