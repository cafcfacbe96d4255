"""Where a sweep's points run, behind one interface: ``results(func, points)`` yields
``(index, (result, error))`` as each point finishes (``result`` a dict of scalars or None,
``error`` "Type: message" or None).

``Serial`` runs in this process (debugging, tests); ``Processes`` in a local pool of
``workers`` processes; ``Dask`` on a dask.distributed cluster at a scheduler address.
Pools start their workers with 'spawn': numba's parallel UVLM kernels run threads, which
a forked child does not inherit safely. An exception in ``func`` fails its point only; a
lost worker fails the points it took (a local pool is then broken: all its unfinished
points fail); KeyboardInterrupt stops the sweep.
"""
import multiprocessing
import numbers
import os
import sys
from functools import partial

THREAD_VARIABLES = ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
_limits = []  # the threadpoolctl limits of this process, kept alive


def limit_threads():
    """One numba and BLAS/OpenMP thread in this process (a worker among several). Not in a
    main process (a dask worker running as threads of it): its settings stay its own."""
    if multiprocessing.parent_process() is None:
        return
    env = dict.fromkeys(THREAD_VARIABLES, "1")  # libraries loaded later
    if "numba" in sys.modules:  # per thread (the one running the point); starts numba's thread pool
        # numba has read NUMBA_NUM_THREADS: changing it now fails the config reload of its next compile
        del env["NUMBA_NUM_THREADS"]
        sys.modules["numba"].set_num_threads(1)
    os.environ.update(env)
    if not _limits:  # the BLAS and OpenMP runtimes loaded so far, numba's included
        from threadpoolctl import threadpool_limits
        _limits.append(threadpool_limits(limits=1))


def describe(error):
    """'Type: message' of an exception."""
    return f"{type(error).__name__}: {error}"


def _scalars(result):
    """``result`` as {name: float or str}; TypeError unless a dict of scalars."""
    if not isinstance(result, dict):
        raise TypeError(f"the point function must return a dict of scalars, got {type(result).__name__}")
    out = {}
    for name, value in result.items():
        if isinstance(value, str):
            out[name] = value
        elif isinstance(value, numbers.Real):
            out[name] = float(value)
        else:
            raise TypeError(f"result {name!r} is not a scalar: {type(value).__name__}")
    return out


def evaluate(func, point, limit=False):
    """(result, None) of ``func(point)`` or (None, "Type: message") if it raised; in the worker."""
    if limit:
        limit_threads()
    try:
        return _scalars(func(dict(point))), None
    except Exception as e:
        return None, describe(e)


def _finished(futures, as_completed):
    """(index, outcome) of {future: index} as they finish; a future that failed (its worker
    lost) fails its point."""
    for future in as_completed(futures):
        try:
            outcome = future.result()
        except Exception as e:
            outcome = None, describe(e)
        yield futures[future], outcome


class Serial:
    """Every point in this process, in order."""

    def results(self, func, points):
        for index, point in enumerate(points):
            yield index, evaluate(func, point)


class Processes:
    """A local pool of ``workers`` processes (default: os.cpu_count()), one thread each
    when more than one runs."""

    def __init__(self, workers=None):
        if workers is not None and (not isinstance(workers, int) or workers < 1):
            raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
        self.workers = workers or os.cpu_count() or 1

    def results(self, func, points):
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor, as_completed
        n = min(self.workers, len(points))
        with ProcessPoolExecutor(n, mp_context=multiprocessing.get_context("spawn")) as pool:
            call = partial(evaluate, func, limit=n > 1)
            futures = {pool.submit(call, point): index for index, point in enumerate(points)}
            try:
                yield from _finished(futures, as_completed)
            finally:
                for future in futures:
                    future.cancel()


class Dask:
    """The dask.distributed cluster whose scheduler is at ``address`` ("tcp://host:8786");
    its workers run one numba/BLAS thread per point."""

    def __init__(self, address):
        if not isinstance(address, str) or not address:
            raise ValueError(f"the dask executor needs a scheduler address, got {address!r}")
        try:
            import distributed  # noqa: F401
        except ImportError:
            raise ImportError("the dask executor needs dask.distributed: pip install 'sharpfmu[dask]'") from None
        self.address = address

    def results(self, func, points):
        from distributed import Client, as_completed
        with Client(self.address) as client:
            call = partial(evaluate, func, limit=True)
            futures = {client.submit(call, point, pure=False): index for index, point in enumerate(points)}
            try:
                yield from _finished(futures, as_completed)
            finally:
                client.cancel(list(futures))


EXECUTORS = ("serial", "processes", "dask")


def make_executor(kind=None, workers=None, scheduler=None):
    """The executor ``kind`` ("serial", "processes", "dask"); without a kind: Dask when a
    ``scheduler`` address is given, else Serial for ``workers == 1``, else Processes(workers).
    ``workers`` is the local pool size (the cluster has its own workers)."""
    if kind is None:
        kind = "dask" if scheduler is not None else "serial" if workers == 1 else "processes"
    if kind == "dask":
        return Dask(scheduler)
    if kind == "processes":
        return Processes(workers)
    if kind == "serial":
        return Serial()
    raise ValueError(f"unknown executor {kind!r} (executors: {', '.join(EXECUTORS)})")
