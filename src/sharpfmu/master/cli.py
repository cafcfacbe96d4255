"""The ``sharpfmu`` command: one subcommand per verb, each an entry of ``COMMANDS``.

Exit status: 0 done, 1 a bad case file or a study that failed, 2 a usage error (an option
checked by the validator of the case key it stands for), 130 stopped by SIGINT or SIGTERM
(sharpfmu.master.interrupt: at the next step or point, files closed, plots drawn). The
signal handlers are installed before the physics is imported, so a Ctrl-C while it loads
is deferred too.
"""
import argparse
import os
import sys
from pathlib import Path

from sharpfmu.master import interrupt

ALLOW_LARGE = "SHARPFMU_ALLOW_LARGE"  # sharpfmu.master.case.size.ALLOW (not imported here: it loads the physics)
FMU_LOG_LEVELS = ("error", "warning", "all")  # sharpfmu.master.cosim.fmu_log.LEVELS (idem)


class UsageError(ValueError):
    """A bad option (exit status 2)."""


def _build(args, case):
    from sharpfmu.master.build import build_case
    for unit, path in build_case(case, args.out, tip=args.tip).items():
        print(f"{unit}: {path}")


def _build_arguments(p):
    p.add_argument("case", help="case file (TOML, see docs/case-file.md)")
    p.add_argument("--out", required=True, help="folder the FMUs are written to (created if missing)")
    p.add_argument("--tip", default=None,
                   help="node reference whose position the beam FMU outputs as R_tip (default: the node of the first "
                   "load, else the last node)")


def _folder(args):
    """The results folder of a run, simulate or flutter command."""
    return args.out or f"results/{Path(args.case).stem}"


def _run(args, case):
    from sharpfmu.master.run import run_case
    result = run_case(case, _folder(args), sigma=args.sigma, tip=args.tip,
                      t_end=args.t_end, quiet=args.quiet, plots=not args.no_plots, workers=args.workers,
                      scheduler=args.scheduler, fmu_log_level=args.fmu_log_level, resume=args.resume)
    for label, path in result.files.items():
        print(f"{label}: {path}")
    print("wall time: " + ", ".join(f"{kind} {s:.2f} s" for kind, s in result.wall_time.items()))


def _fmu_log_argument(p):
    p.add_argument("--fmu-log-level", default="warning", choices=FMU_LOG_LEVELS,
                   help="the FMUs' messages written to OUT/<unit>.log: error (failures), warning (default: and "
                   "warnings), all (and their debug messages)")


def _run_arguments(p):
    p.add_argument("case", help="case file (TOML, see docs/case-file.md); runs its study.run list")
    p.add_argument("--out", default=None, help="results folder (created if missing; default results/CASE)")
    p.add_argument("--sigma", type=float, default=None, help="stiffness scale (default: the case's)")
    p.add_argument("--tip", default=None,
                   help="node reference recorded as R_tip (default: the node of the first load, else the last node)")
    p.add_argument("--t-end", type=float, default=None,
                   help="end time of the dynamic, simulate and aero_unsteady studies [s] (default: the case's)")
    p.add_argument("--workers", type=int, default=None,
                   help="local processes for a sweep's points (default: study.workers, else the CPU count)")
    p.add_argument("--scheduler", default=None,
                   help="dask scheduler address (tcp://host:8786) to run a sweep's points on (default: study.scheduler)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--no-plots", action="store_true", help="write result files only")
    _fmu_log_argument(p)
    _resume_argument(p)


def _resume_argument(p):
    p.add_argument("--resume", action="store_true", help="a sweep (trim, free-flight flutter) skips the points "
                   "already in its table in the results folder and appends the others")


def _simulate(args, case):
    import json
    from sharpfmu.master.studies.simulate import redone_summary, simulate, start_trim
    trim = json.loads(Path(args.trim).read_text()) if args.trim else None
    sigma = args.sigma if args.sigma is not None else (trim or {}).get("sigma")
    case.require_beam("sharpfmu simulate couples the beam")
    if trim is None:
        trim = start_trim(case, sigma, args.start)
    start = {"beam": {"sigma": sigma}} if sigma is not None else None
    redo = case.study.simulate  # the case's redo_strong, load_jump unless given
    result = simulate(case, _folder(args), fmu_dir=args.fmus, tip=args.tip,
                      scheme=args.scheme, dt=args.dt, t_end=args.t_end, trim=trim, start=start,
                      predictor=not args.no_predictor, tol=args.tol, max_passes=args.max_passes,
                      vtk_every=args.vtk_every, plots_on=not args.no_plots, quiet=args.quiet,
                      fmu_log_level=args.fmu_log_level,
                      redo_strong=redo.redo_strong if args.redo_strong is None else args.redo_strong,
                      load_jump=redo.load_jump if args.load_jump is None else args.load_jump)
    for label, path in result.files.items():
        print(f"{label}: {path}")
    print(f"{result.n_steps} steps to t = {result.t:.6g} s in {result.wall_time:.2f} s "
          f"({result.t / result.wall_time:.3g} simulated s per wall s); passes per step "
          f"max {result.passes.max(initial=0)}, mean {result.passes.mean() if result.passes.size else 0:.2f}; "
          f"{redone_summary(list(result.redone))}")


def _simulate_arguments(p):
    from sharpfmu.master.settings import SCHEME_NAMES, SIMULATE_STARTS, SimulateSettings
    p.add_argument("case", help="case file (TOML, see docs/case-file.md)")
    p.add_argument("--out", default=None, help="results folder (created if missing; default results/CASE)")
    p.add_argument("--fmus", default=None, help="folder of the built FMUs, reused or built (default OUT/fmus)")
    p.add_argument("--scheme", default=SimulateSettings.scheme, choices=SCHEME_NAMES, help="coupling scheme")
    p.add_argument("--dt", type=float, default=None, help="communication (= Newmark) step [s] (default: the case's); "
                   "the FMUs are built with it")
    p.add_argument("--tip", default=None, help="node reference whose position the beam FMU outputs as R_tip "
                   "(default: the node of the first load, else the last node)")
    p.add_argument("--t-end", type=float, default=None, help="end time [s] (default: the case's)")
    p.add_argument("--trim", default=None, help="JSON file of a trim (sharpfmu trim --out): alpha, delta_NAME, thrust, "
                   "the deformed state R_a, Psi and its sigma (unless --sigma)")
    p.add_argument("--start", default=None, choices=SIMULATE_STARTS,
                   help="without --trim: from rest or trimmed first (default: the case's study.simulate.start)")
    p.add_argument("--sigma", type=float, default=None, help="stiffness scale (default: the case's)")
    p.add_argument("--tol", type=float, default=SimulateSettings.tolerance,
                   help="strong coupling: relative load residual tolerance")
    p.add_argument("--max-passes", type=int, default=SimulateSettings.max_passes,
                   help="strong coupling: passes per step at most")
    p.add_argument("--no-predictor", action="store_true", help="send the structure at t, not x + dt x_dot")
    p.add_argument("--redo-strong", action=argparse.BooleanOptionalAction, default=None,
                   help="redo a diverging loose step with the strong scheme (default: the case's "
                   "study.simulate.redo_strong, else on)")
    p.add_argument("--load-jump", type=float, default=None,
                   help="a loose step diverged when its loads change by more than this times the largest load so "
                   "far (default: the case's study.simulate.load_jump, else 1.5)")
    p.add_argument("--vtk-every", type=int, default=SimulateSettings.vtk_every,
                   help="ParaView files of the beam, lattice and wake every N steps (0: none)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--no-plots", action="store_true", help="write result files only")
    _fmu_log_argument(p)


def _trim(args, case):
    import json
    import numpy as np
    from sharpfmu.master.analyses.trim import TrimError, TrimProblem, trim
    from sharpfmu.master.studies.context import RunError
    case.require_beam("sharpfmu trim solves the beam")
    try:
        res = trim(TrimProblem(case, args.sigma, case.study.trim, case.study.static_aeroelastic), args.linear)
    except TrimError as e:
        raise RunError(str(e)) from None
    print(f"{'linear' if args.linear else 'nonlinear'} trim in {res.iterations} iterations ({res.evaluations} static aeroelastic solves): "
          f"alpha = {np.degrees(res.alpha):.4f} deg, delta_{res.control} = {np.degrees(res.delta):.4f} deg, "
          f"T = {res.T:.4f} N per engine, z_tip / B = {res.z_tip / res.B:.4f}, CL = {res.CL:.4f}, "
          f"L / W = {res.lift / res.weight:.4f}")
    if args.out:
        from sharpfmu.master.cosim.start import trim_start
        values = {k: np.asarray(v).tolist() for k, v in trim_start(res).items()}
        values["sigma"] = case.structure.stiffness_scale if args.sigma is None else args.sigma
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps(values, indent=1))
        print(f"trim: {args.out} (start values and deformed state for sharpfmu simulate --trim)")


def _trim_arguments(p):
    p.add_argument("case", help="free-flight case file (TOML); settings from its [study.trim]")
    p.add_argument("--sigma", type=float, default=None, help="stiffness scale (default: the case's)")
    p.add_argument("--linear", action="store_true", help="linear trim: structure K_0 u = f about the undeformed state, not the nonlinear beam")
    p.add_argument("--out", default=None, help="JSON file for the trim: alpha, delta_NAME [rad], thrust [N], deformed "
                   "R_a, Psi, sigma (what sharpfmu simulate --trim starts from)")


def _flutter(args, case):
    from sharpfmu.master.run import run_case
    from sharpfmu.master.studies.context import RunError
    if case.study.flutter is None:
        raise RunError(f"{args.case}: no [study.flutter] table (docs/case-file.md)")
    result = run_case(case, _folder(args), sigma=args.sigma, quiet=args.quiet, plots=not args.no_plots,
                      workers=args.workers, scheduler=args.scheduler, kinds=("flutter",), resume=args.resume)
    for label, path in result.files.items():
        print(f"{label}: {path}")


def _flutter_arguments(p):
    p.add_argument("case", help="clamped or free-flight case file with a [study.flutter] table (docs/case-file.md)")
    p.add_argument("--out", default=None, help="results folder (created if missing; default results/CASE)")
    p.add_argument("--sigma", type=float, default=None,
                   help="stiffness scale (default: the case's; free flight: unless study.flutter.sigma lists them)")
    p.add_argument("--workers", type=int, default=None, help="free flight: local processes for the (sigma, variant) "
                   "points (default: study.workers, else the CPU count)")
    p.add_argument("--scheduler", default=None,
                   help="free flight: dask scheduler address to run the points on (default: study.scheduler)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--no-plots", action="store_true", help="write result files only")
    _resume_argument(p)


AERO_KINDS = ("aero_steady", "aero_unsteady")  # the aero-only study kinds (sharpfmu.master.case.aero_studies)


def _aero(args, case):
    from sharpfmu.master.run import run_case
    study = case.study
    kinds = tuple(k for k in study.run if k in AERO_KINDS) or (
        ("aero_steady",) + (("aero_unsteady",) if study.aero_unsteady else ()))
    result = run_case(case, _folder(args), t_end=args.t_end, quiet=args.quiet, plots=not args.no_plots,
                      kinds=kinds, fmu_log_level=args.fmu_log_level)
    for label, path in result.files.items():
        print(f"{label}: {path}")


def _aero_arguments(p):
    p.add_argument("case", help="case file with [[surfaces]] and [aero] (docs/case-file.md); runs the aero studies "
                   "of its study.run, else aero_steady and, with a [study.aero_unsteady] table, aero_unsteady")
    p.add_argument("--out", default=None, help="results folder (created if missing; default results/CASE)")
    p.add_argument("--t-end", type=float, default=None, help="end time of aero_unsteady [s] (default: the case's)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--no-plots", action="store_true", help="write result files only")
    _fmu_log_argument(p)


# verb -> (help, add arguments, run(args, case))
COMMANDS = {
    "build": ("build the FMUs of a case (beam, uvlm, flightdyn) and its SSP file", _build_arguments, _build),
    "run": ("run the studies of a case (its [study] run list); results and plots to a folder",
            _run_arguments, _run),
    "simulate": ("run the case's FMUs coupled in the time domain (loose or strong coupling); results, "
                 "plots and ParaView files to a folder", _simulate_arguments, _simulate),
    "trim": ("trim a free-flying case in steady level flight (alpha, elevator, thrust)", _trim_arguments, _trim),
    "flutter": ("flutter speed and frequency (linear stability over the [study.flutter] speeds) of a clamped "
                "case, or of a free-flying one for each sigma and reference variant; plots, mode tables, "
                "ParaView mode shapes", _flutter_arguments, _flutter),
    "aero": ("aerodynamics alone on the rigid lattice (no beam): steady coefficients CL, CD, CY, Cl, Cm, Cn "
             "over alpha and beta, and their histories under a prescribed pitch and plunge (the uvlm FMU alone)",
             _aero_arguments, _aero),
}


class _Parser(argparse.ArgumentParser):
    """argparse with its errors on one line (exit status 2)."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def parser():
    p = _Parser(prog="sharpfmu", description="SHARP aeroelasticity and flight dynamics "
                "of very flexible aircraft as FMI 2.0 co-simulation FMUs")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, (text, arguments, run) in COMMANDS.items():
        sp = sub.add_parser(name, help=text, description=text)
        arguments(sp)
        sp.add_argument("--allow-large", action="store_true", help="run a model whose estimated memory exceeds "
                        "the memory available (refused otherwise; sharpfmu.master.case.size)")
        sp.set_defaults(run=run)
    return p


def _checked_case(args):
    """The case of the command, read once; UsageError for a bad option: each by the validator of
    the case key it stands for, the node reference ``--tip`` against the case; before anything
    is run or written. A bad case file is its own CaseError."""
    from sharpfmu.master.case import CaseError, load_case
    from sharpfmu.master.case.options import check_options
    try:
        check_options(flag=True, **vars(args))
    except CaseError as e:
        raise UsageError(str(e)) from None
    case = load_case(args.case)
    if getattr(args, "tip", None) is not None:
        try:
            case.structure.node(args.tip, key="--tip")
        except CaseError as e:
            raise UsageError(str(e)) from None
    return case


def main(argv=None):
    """Entry point of the console script; returns the exit status (module docstring)."""
    with interrupt.stop_on_signals():
        args = parser().parse_args(argv)
        if args.allow_large:
            os.environ[ALLOW_LARGE] = "1"
        from sharpfmu.master.case import CaseError
        from sharpfmu.master.studies.context import RunError
        try:
            args.run(args, _checked_case(args))
        except UsageError as e:
            print(f"sharpfmu {args.command}: error: {e}", file=sys.stderr)
            return 2
        except (CaseError, RunError, FileNotFoundError) as e:
            print(f"sharpfmu {args.command}: error: {e}", file=sys.stderr)
            return 1
        except interrupt.Interrupted as e:
            results = f"; results in {_folder(args)}" if args.command in ("run", "simulate", "flutter", "aero") else ""
            print(f"sharpfmu {args.command}: interrupted {e.where}{results}", file=sys.stderr)
            return interrupt.EXIT_STATUS
    return 0


if __name__ == "__main__":
    sys.exit(main())
