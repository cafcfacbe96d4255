"""``sharpfmu run``: the studies of a case's ``study.run`` list, in order, results to a folder.

``run_case(path, out)`` loads the case and runs each study kind through ``STUDIES``;
a later study starts from what an earlier one left in the ``Run`` (the static state
for modal ``about = "static"`` and for the dynamics of a clamped case).
"""
import time
from dataclasses import dataclass, field
from pathlib import Path

from sharpfmu.master.case import load_case
from sharpfmu.master.studies import dynamic, flutter, modal, simulate, static, static_aeroelastic, trim
from sharpfmu.master.studies.common import Run, RunError

# study kind -> function(run: Run) that runs it and adds its files to run.files
STUDIES = {"static": static.run, "modal": modal.run, "dynamic": dynamic.run, "simulate": simulate.run,
           "static_aeroelastic": static_aeroelastic.run, "trim": trim.run, "flutter": flutter.run}


@dataclass
class RunResult:
    """What a run produced: ``run`` (states, modes, files by name) and wall time [s] per study."""
    run: Run
    wall_time: dict = field(default_factory=dict)

    @property
    def files(self):
        return self.run.files


def tip_node(case, tip=None):
    """Node whose position is recorded as R_tip: ``tip`` (a node reference), else the node
    of the first load in the case, else the last node."""
    if tip is not None:
        return case.node(tip)
    return case.loads[0].node if case.loads else case.structure.n_nodes - 1


def run_case(path, out, sigma=None, tip=None, t_end=None, quiet=True, plots=True, workers=None, scheduler=None,
             kinds=None):
    """Run the study of the case file ``path``; results, plots in folder ``out`` (created).

    ``sigma``: stiffness scale (default: the case's); ``tip``: node reference for R_tip;
    ``t_end`` [s]: overrides study.dynamic.t_end; ``quiet``: no progress bar; ``workers``
    (local processes), ``scheduler`` (dask address): where sweep points run, overriding
    study.workers and study.scheduler; ``kinds``: the study kinds to run (default study.run).
    Raises CaseError (bad case) or RunError (bad option,
    a study failed; its files so far are kept).
    """
    case = load_case(path)
    kinds = case.study.run if kinds is None else tuple(kinds)
    if not kinds:
        raise RunError(f"{path}: study.run is empty, nothing to run")
    if workers is not None and workers < 1:
        raise RunError(f"workers: must be >= 1, got {workers}")
    if scheduler is not None and not scheduler.strip():
        raise RunError("scheduler: expected a dask scheduler address such as 'tcp://host:8786', got ''")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    r = Run(case=case, out=out, sigma=sigma, tip=tip_node(case, tip), t_end=t_end, quiet=quiet, plots=plots,
            workers=case.study.workers if workers is None else workers,
            scheduler=case.study.scheduler if scheduler is None else scheduler)
    result = RunResult(r)
    for kind in kinds:
        t0 = time.perf_counter()
        STUDIES[kind](r)
        result.wall_time[kind] = time.perf_counter() - t0
    return result
