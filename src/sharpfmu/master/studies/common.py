"""What the studies of one run share: the ``Run`` record and ``RunError``."""
from dataclasses import dataclass, field
from pathlib import Path

from sharpfmu.beam.state import BeamState
from sharpfmu.master.case import Case


class RunError(RuntimeError):
    """A study could not be completed; the message names the study, step and time."""


@dataclass
class Run:
    """A run in progress: the case and options, what the studies computed, the files written.

    ``tip``: node index recorded as R_tip; ``t_end``: dynamic end-time override [s] or None;
    ``static_state``: BeamState of the static study; ``modes``: Modes of the modal study;
    ``trim``: a trim solution {alpha, delta_NAME, thrust} the simulate study starts from;
    ``workers``, ``scheduler``: where a sweep's points run (sharpfmu.master.sweep.make_executor);
    ``files``: {label: Path} of every file written.
    """
    case: Case
    out: Path
    sigma: float | None = None
    tip: int = -1
    t_end: float | None = None
    quiet: bool = True
    plots: bool = True
    workers: int | None = None
    scheduler: str | None = None
    static_state: BeamState | None = None
    modes: object = None
    trim: dict | None = None
    files: dict = field(default_factory=dict)

    def model(self):
        """The case's BeamModel with this run's stiffness scale."""
        return self.case.beam_model(self.sigma)
