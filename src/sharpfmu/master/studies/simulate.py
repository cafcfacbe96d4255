"""Simulate study: the case's FMUs coupled in the time domain (Sec. IV.C, V.D), from rest or trimmed
first (``[study.simulate] start``): ``simulate(case, out)`` and the study's ``run(context)``.

The FMUs are built (or reused) by sharpfmu.master.build and run as a
sharpfmu.master.cosim.system.CoupledSystem from start values of sharpfmu.master.cosim.start: a trim
(``TrimResult`` or dict) starts the vehicle in trimmed level flight, the beam in the trimmed
deformed state with frame a pitched by alpha, the uvlm from its steady solution, flightdyn with
the trim commands. A rigid case (``[flight] dynamics = "rigid"``) is uvlm + flightdyn. Every Real
output of every unit is recorded, one column per FMU variable with its modelDescription unit
(``simulation.csv``, ``simulation.h5`` with h5py), written as the run goes, with the passes and
interface residual of each step. A loose step that diverges is redone strong (``redo_strong``,
sharpfmu.master.cosim.redo), one line in the run's log saying which step and why, counted in the
summary; a rejected step (not redone, or rejected also when redone) stops the run with a
``RunError`` naming the unit, the time and the unit's own reason; the rows written are kept. Each unit's messages go to
``<unit>.log`` in the results folder, the run's own log (start, failure, end) to ``run.log``.
"""
from dataclasses import dataclass, field, replace
import logging
from pathlib import Path
import sys
import time

import numpy as np
from tqdm import tqdm

from sharpfmu.common.vtk import Series
from sharpfmu.master.analyses.trim import TrimError, TrimProblem, trim
from sharpfmu.master import interrupt
from sharpfmu.master.build import build_case, communication_step, stop_time
from sharpfmu.master.case import Case, load_case
from sharpfmu.master.case.options import check_options
from sharpfmu.master.cosim import UnitFailed
from sharpfmu.master.cosim.schemes import StepReport
from sharpfmu.master.cosim.start import start_values
from sharpfmu.master.cosim.system import UNIT_ORDER, CoupledSystem
from sharpfmu.master.output import plots
from sharpfmu.master.output.paraview import add_beam
from sharpfmu.master.output.results import History
from sharpfmu.master.output.run_log import run_log
from sharpfmu.master.settings import SimulateSettings
from sharpfmu.master.studies.context import RunError

LOG = logging.getLogger(__name__)


def fmu_paths(case, fmu_dir, dt, tip=None) -> dict:
    """{unit: path} of the FMUs of ``case`` at communication step ``dt`` and tip node ``tip`` in
    ``fmu_dir``: those built there from the same reused, the others built (sharpfmu.master.build)."""
    built = build_case(case, fmu_dir, tip=tip, dt=dt, reuse=True)
    return {u: built[u] for u in UNIT_ORDER if u in built}


@dataclass(frozen=True)
class SimulationResult:
    """Files written {label: Path}, steps done, final time [s], passes per step, wall time [s]
    of the stepping, and of each unit's doSteps {unit: s}; the ``trim`` it started from
    (TrimResult or dict; None: from rest); ``redone``: the steps (1-based) redone strong after
    their loose step diverged."""
    files: dict
    n_steps: int
    t: float
    passes: np.ndarray
    wall_time: float
    unit_time: dict = field(default_factory=dict)
    trim: object = None
    redone: tuple = ()


def _time_grid(case, dt, t_end):
    """dt (sharpfmu.master.build.communication_step) and number of steps to t_end (else the
    case's, sharpfmu.master.build.stop_time)."""
    dt = communication_step(case, dt)
    t_end = stop_time(case) if t_end is None else t_end
    if t_end is None:
        raise RunError(f"simulate: {case.name} has no [study.dynamic] or [study.simulate] t_end: give t_end")
    return dt, int(np.ceil(t_end / dt - 1e-9))


def simulate(case, out, fmu_dir=None, scheme=SimulateSettings.scheme, dt=None, t_end=None, trim=None, start=None,
             predictor=SimulateSettings.predictor, tol=SimulateSettings.tolerance,
             max_passes=SimulateSettings.max_passes, vtk_every=SimulateSettings.vtk_every, plots_on=True, quiet=True,
             fmu_log_level="warning", redo_strong=SimulateSettings.redo_strong, load_jump=SimulateSettings.load_jump,
             tip=None):
    """Run the FMUs of ``case`` (a Case or the path of its file) coupled from t = 0 to ``t_end`` in
    steps of ``dt``; results in ``out`` (defaults: sharpfmu.master.settings.SimulateSettings).

    ``fmu_dir``: where the FMUs are reused (built from the same case, dt and ``tip``: the beam's
    R_tip node, sharpfmu.master.settings.tip_node) or built (default ``out``/fmus); ``trim``: a trim
    (TrimResult, or a dict {alpha, delta_NAME, thrust[, R_a, Psi]}) to start from (start_values;
    run the beam at the trim's sigma through ``start``); ``start`` {unit: {name: value}};
    ``vtk_every``: ParaView files of the beam (written here) and of the lattice and wake
    (written by the uvlm FMU, parameters vtk_dir and vtk_every) every that many steps
    (0: none), in ``out``/paraview; ``fmu_log_level``: the units' messages written to
    ``out``/<unit>.log (sharpfmu.master.cosim.fmu_log.LEVELS); ``redo_strong``, ``load_jump``: a
    loose step that diverges is redone strong (sharpfmu.master.cosim.redo). Returns a SimulationResult; raises
    RunError when a unit fails (its reason in the message), Interrupted when stopped by a signal
    (sharpfmu.master.interrupt: between steps); the rows so far are kept, the plot drawn.
    """
    check_options(dt=dt, t_end=t_end, tol=tol, max_passes=max_passes, vtk_every=vtk_every, load_jump=load_jump)
    case = case if isinstance(case, Case) else load_case(case)
    dt, n_steps = _time_grid(case, dt, t_end)
    _check_trim_wake(trim, dt)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    fmus = fmu_paths(case, fmu_dir or out / "fmus", dt, tip)
    files, passes, redone, t = {}, [], [], 0.0
    values = start_values(case, fmus, trim, start)
    if vtk_every:
        (out / "paraview").mkdir(exist_ok=True)
        if "uvlm" in fmus:
            values["uvlm"].update(vtk_dir=str((out / "paraview").resolve()), vtk_every=vtk_every)
    try:
        with run_log(out), _coupled(fmus, scheme, values, predictor, tol, max_passes, out, fmu_log_level,
                                    redo_strong, load_jump) as system:
            redo = f"diverging steps redone strong (load_jump {load_jump:g})" if system.redo_off is None else \
                f"diverging steps not redone: {system.redo_off}"
            LOG.info(f"{case.name}: {n_steps} steps of {dt:g} s, scheme {scheme}, units {', '.join(system.units)}; "
                     f"{redo}")
            columns = [("t", "s", 1), ("passes", "1", 1), ("residual", "1", 1)] + system.columns()
            vtk = Series(out / "paraview" / "beam") if vtk_every and "beam" in fmus else None
            if vtk:
                files["paraview"] = vtk.path
            if vtk_every and "uvlm" in fmus:
                files["paraview_lattice"] = out / "paraview" / "lattice.pvd"
                files["paraview_wake"] = out / "paraview" / "wake.pvd"
            bar = tqdm(total=n_steps, unit="step", desc=f"{case.name} {scheme}", file=sys.stderr,
                       disable=quiet or not sys.stderr.isatty())
            t_wall = time.perf_counter()
            try:
                with History(out / "simulation", columns) as history:
                    files.update({p.suffix[1:]: p for p in history.paths})
                    _record(history, system, vtk, 0, t, StepReport(passes=0), case.structure.connectivity)
                    for k in range(1, n_steps + 1):
                        interrupt.check(lambda: f"at t = {t:.6g} s (step {k - 1} of {n_steps})")
                        try:
                            report = system.step(t, dt)
                        except UnitFailed as e:
                            LOG.error(f"step {k} of {n_steps}: {e}")
                            raise RunError(f"simulate: step {k} of {n_steps}: {e}. The {k} rows written so far "
                                           f"are kept in {files['csv']}") from None
                        if report.redone:
                            redone.append(k)
                            LOG.warning(f"step {k} of {n_steps} (t = {t:.6g} s): the {scheme} step diverged: "
                                        f"{report.redone}; redone strong from the states at t ({report.passes - 1} "
                                        f"passes, residual {report.residual:.3g}); {scheme} again from the next step")
                        t = k * dt
                        passes.append(report.passes)
                        _record(history, system, vtk if vtk and k % vtk_every == 0 else None, k, t, report,
                                case.structure.connectivity)
                        bar.update()
            finally:
                bar.close()
            wall = time.perf_counter() - t_wall
            unit_time = {u: unit.step_time for u, unit in system.units.items()}
            LOG.info(f"{n_steps} steps to t = {t:.6g} s in {wall:.2f} s; {redone_summary(redone)}")
        files["run_log"] = out / "run.log"
    finally:  # also of a failed or interrupted run: the rows there
        if plots_on and "csv" in files and "flightdyn" in fmus and "beam" in fmus:
            files["velocities_plot"] = plots.history(files["csv"], out / "simulation.png", title=case.name)
    return SimulationResult(files, n_steps, t, np.array(passes, dtype=int), wall, unit_time, trim, tuple(redone))


def _check_trim_wake(trim, dt):
    """RunError if the steady wake of ``trim`` (TrimResult or dict with its ``dt``) has panels of
    another step than the run's ``dt``: the start would not be a fixed point of the uvlm's steps."""
    trim_dt = getattr(trim, "dt", None) if not isinstance(trim, dict) else trim.get("dt")
    if trim_dt is not None and np.isfinite(trim_dt) and not np.isclose(trim_dt, dt, rtol=1e-12, atol=0.0):
        raise RunError(f"simulate: the trim's steady wake has panels of V dt with dt = {trim_dt:g} s, the run "
                       f"steps dt = {dt:g} s: trim with the run's step (TrimProblem dt, or [aero] dt)")


def redone_summary(steps):
    """'n steps redone strong (steps ...)' of a run's summary, ``steps`` 1-based."""
    if not steps:
        return "no step redone strong"
    listed = ", ".join(map(str, steps[:10])) + (" ..." if len(steps) > 10 else "")
    return f"1 step redone strong (step {listed})" if len(steps) == 1 else \
        f"{len(steps)} steps redone strong (steps {listed})"


def _coupled(fmus, scheme, values, predictor, tol, max_passes, out, log_level, redo_strong, load_jump):
    """The CoupledSystem of the run, each unit logging to out/<unit>.log; a unit that fails to
    initialise is a RunError with its reason."""
    try:
        return CoupledSystem(fmus, scheme, values, predictor, 0.0, tol, max_passes, log_dir=out, log_level=log_level,
                             redo_strong=redo_strong, load_jump=load_jump)
    except UnitFailed as e:
        LOG.error(f"initialisation: {e}")
        raise RunError(f"simulate: initialisation: {e}") from None


def _record(history, system, vtk, k, t, report, connectivity):
    """One history row (and the beam's ParaView file, elements ``connectivity``, if ``vtk``)."""
    outputs = system.outputs()
    row = {"t": t, "passes": report.passes, "residual": report.residual}
    for (name, _, _), (unit, base) in zip(history.writers[0].columns[3:], system.keys):
        row[name] = outputs[unit][base]
    history.write(row)
    if vtk is not None:
        add_beam(vtk, k, t, outputs, connectivity)


def start_trim(case, sigma=None, start=None):
    """The trim a run of ``case`` starts from at stiffness scale ``sigma`` (None: the case's):
    the one ``start`` (default ``[study.simulate] start``) asks for; None: from rest. RunError
    saying why if there is none (a clamped case does not fly; no trim found)."""
    start = case.study.simulate.start if start is None else start
    if start == "rest":
        return None
    if not case.boundary.free_flight:
        raise RunError(f"simulate: start = {start!r} needs a free-flying case (boundary.kind = 'free'); "
                       f"{case.name} is clamped: use start = 'rest'")
    try:
        problem = TrimProblem(case, sigma, case.study.trim, case.study.static_aeroelastic, dt=communication_step(case))
        result = trim(problem, start == "linear_trim")
    except TrimError as e:
        raise RunError(f"simulate: start = {start!r}: {e}") from None
    print(f"simulate: {start.replace('_', ' ')} in {result.iterations} iterations ({result.evaluations} static aeroelastic solves), z_tip / B = "
          f"{result.z_tip / result.B:.4f}")
    return result


def run(context) -> SimulationResult:
    """``[study.simulate]`` settings; results and plots in the run's folder (files labelled simulate_*)."""
    s, options = context.case.study.simulate, context.options
    start = {"beam": {"sigma": options.sigma}} if options.sigma is not None else None
    result = simulate(context.case, context.out, scheme=s.scheme, dt=s.dt, t_end=options.t_end or s.t_end,
                      trim=start_trim(context.case, options.sigma), start=start, predictor=s.predictor,
                      tol=s.tolerance, max_passes=s.max_passes, vtk_every=s.vtk_every, plots_on=options.plots,
                      quiet=options.quiet, fmu_log_level=options.fmu_log_level, redo_strong=s.redo_strong,
                      load_jump=s.load_jump, tip=options.tip)
    result = replace(result, files={f"simulate_{k}": p for k, p in result.files.items()})
    print(f"simulate: {result.n_steps} steps ({s.scheme}) to t = {result.t:.6g} s in {result.wall_time:.2f} s; "
          f"{redone_summary(list(result.redone))}; history in {result.files['simulate_csv']}")
    return result
