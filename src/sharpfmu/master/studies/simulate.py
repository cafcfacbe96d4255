"""Simulate study: the case's FMUs coupled in the time domain (sharpfmu.master.simulate), from rest, from
a trim an earlier study left in the run, or trimmed first (``[study.simulate] start``)."""
from sharpfmu.master.simulate import simulate
from sharpfmu.master.studies.common import RunError
from sharpfmu.master.trim import TrimError, TrimProblem, trim


def start_trim(r):
    """The trim the run starts from: ``r.trim``, else the one ``start`` asks for (None: rest)."""
    start = r.case.study.simulate.start
    if r.trim is not None or start == "rest":
        return r.trim
    study = r.case.study
    try:
        result = trim(TrimProblem(r.case, r.sigma, study.trim, study.static_aeroelastic), start == "linear_trim")
    except TrimError as e:
        raise RunError(f"simulate: start = {start!r}: {e}") from None
    print(f"simulate: {start.replace('_', ' ')} in {result.iterations} Newton iterations, z_tip / B = "
          f"{result.z_tip / result.B:.4f}")
    return result


def run(r):
    """``[study.simulate]`` settings; results and plots in the run's folder."""
    s = r.case.study.simulate
    start = {"beam": {"sigma": r.sigma}} if r.sigma is not None else None
    result = simulate(r.case.path, r.out, scheme=s.scheme, dt=s.dt, t_end=r.t_end or s.t_end, trim=start_trim(r),
                      start=start, predictor=s.predictor, tol=s.tolerance, max_passes=s.max_passes,
                      vtk_every=s.vtk_every, plots_on=r.plots, quiet=r.quiet)
    r.files.update({f"simulate_{k}": p for k, p in result.files.items()})
    print(f"simulate: {result.n_steps} steps ({s.scheme}) to t = {result.t:.6g} s in {result.wall_time:.2f} s; "
          f"history in {result.files['csv']}")
