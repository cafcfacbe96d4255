"""``sharpfmu run``: the studies of a case's ``study.run`` list, in order, results to a folder.

``run_case(case, out)`` runs each study kind (case.study.STUDY_KINDS) by the ``run(context, ...)``
of its module sharpfmu.master.studies.<kind>, imported when a run asks for it (a beam case loads no
uvlm, no fmpy), returning its frozen result; a later study is handed the earlier results it starts
from explicitly: the static state (of a static or static_aeroelastic study) for modal
``about = "static"`` and for the dynamics of a clamped case (``FROM_STATIC``).
"""
import time
from dataclasses import dataclass, field
from importlib import import_module
from pathlib import Path

from sharpfmu.master import interrupt
from sharpfmu.master.case import Case, load_case
from sharpfmu.master.case.case import AERO_STUDIES
from sharpfmu.master.case.options import check_options
from sharpfmu.master.settings import tip_node
from sharpfmu.master.studies.context import RunContext, RunError, RunOptions

STATIC = ("static", "static_aeroelastic")  # kinds whose result holds a static state
FROM_STATIC = ("modal", "dynamic")         # kinds given the latest of those as ``static``


@dataclass(frozen=True)
class RunResult:
    """What a run produced: the ``context``, each study's result {kind: result} and wall time
    [s] per study {kind: s}."""
    context: RunContext
    results: dict = field(default_factory=dict)
    wall_time: dict = field(default_factory=dict)

    @property
    def files(self) -> dict:
        """{label: Path} of every file written, in the order of the studies."""
        return {label: path for result in self.results.values() for label, path in result.files.items()}


def run_case(case, out, sigma=None, tip=None, t_end=None, quiet=True, plots=True, workers=None, scheduler=None,
             kinds=None, fmu_log_level="warning", resume=False) -> RunResult:
    """Run the study of ``case`` (a Case or the path of its file); results, plots in folder ``out``
    (created).

    ``sigma``: stiffness scale (default: the case's); ``tip``: node reference for R_tip
    (sharpfmu.master.settings.tip_node); ``t_end`` [s]: overrides study.dynamic.t_end; ``quiet``:
    no progress bar; ``workers`` (local processes), ``scheduler`` (dask address): where sweep
    points run, overriding study.workers and study.scheduler; ``kinds``: the study kinds to run
    (default study.run); ``fmu_log_level``: the FMUs' messages written to ``out``/<unit>.log;
    ``resume``: sweeps skip the points already in their tables in ``out``.
    Raises CaseError (bad case or option, before anything is written), RunError (a study
    failed; its files so far are kept) or Interrupted (stopped by a signal,
    sharpfmu.master.interrupt: its ``where`` names the study).
    """
    check_options(sigma=sigma, t_end=t_end, workers=workers, scheduler=scheduler)
    case = case if isinstance(case, Case) else load_case(case)
    kinds = case.study.run if kinds is None else tuple(kinds)
    if not kinds:
        raise RunError(f"{case.path or case.name}: study.run is empty, nothing to run")
    for kind in kinds:
        if kind not in AERO_STUDIES:
            case.require_beam(f"the {kind!r} study solves the beam")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    options = RunOptions(sigma=sigma, tip=tip_node(case, tip), t_end=t_end, quiet=quiet, plots=plots,
                         workers=case.study.workers if workers is None else workers,
                         scheduler=case.study.scheduler if scheduler is None else scheduler,
                         fmu_log_level=fmu_log_level, resume=resume)
    result = RunResult(RunContext(case, out, options))
    static_result = None
    for kind in kinds:
        t0 = time.perf_counter()
        earlier = {"static": static_result} if kind in FROM_STATIC else {}
        interrupt.check(f"before {kind}")
        try:
            study = import_module(f"sharpfmu.master.studies.{kind}")
            result.results[kind] = study.run(result.context, **earlier)
        except interrupt.Interrupted as e:
            raise interrupt.Interrupted(f"in {kind} {e.where}") from None
        if kind in STATIC:
            static_result = result.results[kind]
        result.wall_time[kind] = time.perf_counter() - t0
    return result
