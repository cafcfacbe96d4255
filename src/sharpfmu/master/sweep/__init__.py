"""Sweeps: a study's independent points run in parallel, results gathered into one table.

``run_sweep(func, Grid(sigma=[...], V=[...]), executor="processes", out="sweep.csv")``
calls the picklable top-level ``func(point) -> {name: scalar}`` on every point through an
executor (sharpfmu.master.sweep.executors) and returns the rows in completion order, each with
the point index, its parameters, the results, ``status`` ("ok"/"failed") and ``error``.
"""
import sys
from contextlib import closing

from tqdm import tqdm

from sharpfmu.master.sweep.executors import EXECUTORS, Dask, Processes, Serial, limit_threads, make_executor
from sharpfmu.master.sweep.grid import Grid
from sharpfmu.master.sweep.table import SweepTable

__all__ = ["EXECUTORS", "Dask", "Grid", "Processes", "Serial", "SweepTable", "limit_threads", "make_executor",
           "run_sweep"]


def run_sweep(func, grid, executor="processes", out=None, progress=True, units=None, on_row=None):
    """Run ``func`` on every point of ``grid``; rows (dicts) in completion order.

    ``executor``: a name of EXECUTORS or an executor object (``Processes(workers=2)``,
    ``Dask("tcp://host:8786")``); ``out``: a .csv (or .h5: .csv and HDF5) path written row by
    row, flushed, so an interrupted sweep keeps its finished points; ``progress``: a tqdm bar
    on stderr (points done, failures); ``units``: {column: unit}; ``on_row(row)``: called
    in this process as each point finishes. A failing point is recorded, the others go on.
    """
    if isinstance(executor, str):
        executor = make_executor(executor)
    table = SweepTable(grid, out, units)
    bar = tqdm(total=len(grid), unit="point", desc="sweep", file=sys.stderr, disable=not progress)
    try:
        with closing(executor.results(func, grid.points)) as outcomes:
            for index, outcome in outcomes:
                row = table.add(index, outcome)
                bar.update()
                bar.set_postfix(failed=table.failed)
                if on_row is not None:
                    on_row(row)
    finally:
        table.close()
        bar.close()
    return table.rows
