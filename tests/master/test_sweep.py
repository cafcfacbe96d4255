"""sharpfmu.master.sweep: every point once, failures recorded, the table written as points finish,
for the serial, process-pool and dask executors; the trim study through it."""
import importlib.util
import os
import signal
import threading
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from sharpfmu.master.case import Case, CaseError, load_case
from sharpfmu.master.output.results import read_table
from sharpfmu.master.run import run_case
from sharpfmu.master.sweep import Dask, Grid, Processes, Serial, make_executor, run_sweep
from sharpfmu.master.interrupt import Interrupted, stop_on_signals
from sweep_points import bad_result, crash, interrupted, killed, slow, toy
from sweep_threads import compiles, threads

ROOT = Path(__file__).resolve().parents[2]
GRID = Grid(a=[1.0, 2.0, 3.0], b=[10.0, 20.0])


def check_toy(rows):
    assert sorted(r["point"] for r in rows) == list(range(len(GRID)))
    for r in rows:
        assert (r["a"], r["b"]) == (GRID.points[r["point"]]["a"], GRID.points[r["point"]]["b"])
        if (r["a"], r["b"]) == (2.0, 20.0):
            assert r["status"] == "failed" and r["error"] == "ValueError: no value at a = 2, b = 20"
            assert np.isnan(r["y"]) and r["label"] == ""
        else:
            assert r["status"] == "ok" and r["error"] == "" and r["y"] == r["a"] * r["b"]
            assert r["label"] == f"a{r['a']:g}"


@pytest.fixture(scope="module")
def cluster():
    if importlib.util.find_spec("distributed") is None:
        pytest.skip("dask.distributed is not installed (pip install 'sharpfmu[dask]')")
    from distributed import LocalCluster
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None) as c:
        yield c


@pytest.mark.parametrize("kind", ["serial", "processes", "dask"])
def test_every_point_once_and_the_failure_recorded(kind, tmp_path, request):
    executor = {"serial": Serial, "processes": lambda: Processes(workers=2),
                "dask": lambda: Dask(request.getfixturevalue("cluster").scheduler_address)}[kind]()
    rows = run_sweep(toy, GRID, executor, out=tmp_path / "toy.csv", progress=False, units={"y": "m"})
    check_toy(rows)
    data, units = read_table(tmp_path / "toy.csv")
    assert units == {"point": "1", "a": "1", "b": "1", "y": "m", "label": None, "status": None, "error": None}
    assert list(data["point"]) == [r["point"] for r in rows]  # the file in completion order too
    assert list(data["status"]).count("failed") == 1


def test_hdf5_output_and_explicit_points(tmp_path):
    h5py = pytest.importorskip("h5py")
    grid = Grid.from_points([{"a": 2.0, "b": 20.0}, {"a": 3.0, "b": 1.0}])
    rows = run_sweep(toy, grid, "serial", out=tmp_path / "toy.h5", progress=False)
    assert [r["status"] for r in rows] == ["failed", "ok"] and rows[1]["y"] == 3.0
    with h5py.File(tmp_path / "toy.h5") as f:
        assert f["y"][:, 0][1] == 3.0 and np.isnan(f["y"][0, 0])
        assert [s.decode() for s in f["status"][:]] == ["failed", "ok"]
    assert read_table(tmp_path / "toy.csv")[0]["error"][0] == "ValueError: no value at a = 2, b = 20"


@pytest.mark.parametrize("kind", ["serial", "processes"])
def test_an_interrupted_sweep_keeps_its_finished_rows(kind, tmp_path):
    """SIGINT during the third point: the sweep stops at the next point boundary (serial: after
    that point; a pool: at once, its worker ended), the rows before it on disk."""
    out = tmp_path / "toy.csv"
    seen = []
    with stop_on_signals(), pytest.raises(Interrupted, match=r"after \d of 6 points"):
        run_sweep(interrupted, GRID, make_executor(kind, workers=1), out=out, progress=False,
                  on_row=lambda row: seen.append(len(read_table(out)[0]["point"])))
    data, _ = read_table(out)
    finished = 3 if kind == "serial" else 2  # the serial point runs to its end in this process
    assert seen == list(range(1, finished + 1))  # each row on disk when its point finishes
    assert list(data["point"]) == list(range(finished)) and list(data["y"]) == [10.0, 20.0, 20.0][:finished]


@pytest.mark.parametrize("func", [crash, killed])
def test_a_dead_worker_fails_its_point_and_the_sweep_goes_on(func):
    rows = run_sweep(func, Grid(a=[1.0, 2.0, 3.0, 4.0]), Processes(workers=2), progress=False)
    assert sorted(r["point"] for r in rows) == [0, 1, 2, 3]
    status = {r["a"]: (r["status"], r["error"]) for r in rows}
    code = 3 if func is crash else -9
    assert status[2.0] == ("failed", f"WorkerDied: the worker process running this point ended (exit code {code})")
    assert all(status[a] == ("ok", "") for a in (1.0, 3.0, 4.0))


def test_a_stop_cancels_the_dask_futures_at_once(cluster):
    """SIGINT 0.5 s into points of 3 s: Interrupted within a heartbeat or two, not after the points."""
    t0 = time.monotonic()
    threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT)).start()
    with stop_on_signals(), pytest.raises(Interrupted, match="after 0 of 4 points"):
        run_sweep(slow, Grid(a=[1.0, 2.0, 3.0, 4.0]), Dask(cluster.scheduler_address), progress=False)
    assert time.monotonic() - t0 < 2.5


def test_a_resumed_sweep_runs_only_the_points_not_in_its_table(tmp_path):
    """The first run stops after 2 points (SIGINT); the resumed run appends the other 4, once each."""
    out = tmp_path / "toy.csv"
    with stop_on_signals(), pytest.raises(Interrupted):
        run_sweep(interrupted, GRID, Processes(workers=1), out=out, progress=False)
    rows = run_sweep(toy, GRID, "serial", out=out, progress=False, resume=True)
    assert sorted(r["point"] for r in rows) == [2, 3, 4, 5]
    data, _ = read_table(out)
    assert sorted(data["point"]) == list(range(6))
    assert list(data["y"][:2]) == [10.0, 20.0]  # the rows of the first run kept, in place
    assert run_sweep(toy, GRID, "serial", out=out, progress=False, resume=True) == []


def test_a_sweep_resumed_from_a_table_without_a_success_writes_it_anew(tmp_path):
    """Stopped before any point finished (a table of no rows), or with failures only (no result
    columns yet): the resumed table gets the result columns, the failed row kept."""
    out = tmp_path / "toy.csv"
    run_sweep(toy, Grid(a=[2.0], b=[20.0]), "serial", out=out, progress=False)  # fails: no result columns
    grid = Grid(a=[2.0], b=[20.0, 5.0])
    rows = run_sweep(toy, grid, "serial", out=out, progress=False, resume=True)
    assert [(r["point"], r["status"]) for r in rows] == [(1, "ok")]
    data, _ = read_table(out)
    assert list(data["status"]) == ["failed", "ok"] and list(data["label"]) == ["", "a2"]
    assert np.isnan(data["y"][0]) and data["y"][1] == 10.0


def test_resume_refuses_a_table_of_another_sweep(tmp_path):
    out = tmp_path / "toy.csv"
    run_sweep(toy, Grid(a=[1.0]), "serial", out=out, progress=False)
    with pytest.raises(ValueError, match="no column 'c': not a table of this study"):
        run_sweep(toy, Grid(c=[1.0]), "serial", out=out, progress=False, resume=True)


def test_workers_of_a_pool_run_one_thread_each():
    rows = run_sweep(threads, Grid(a=[1.0, 2.0]), Processes(workers=2), progress=False)
    assert [(r["status"], r["numba"], r["blas"]) for r in rows] == [("ok", 1.0, 1.0)] * 2, rows


def test_a_worker_compiles_numba_code_after_the_thread_limit():
    """numba imported before the limit (the point's module) and a fresh compile after it: numba's
    config reload must not see NUMBA_NUM_THREADS changed under its running thread pool (it did
    in a fresh clone, where nothing comes from numba's cache)."""
    rows = run_sweep(compiles, Grid(a=[1.0, 2.0]), Processes(workers=2), progress=False)
    assert sorted((r["status"], r["y"]) for r in rows) == [("ok", 2.0), ("ok", 3.0)], rows


def test_failed_points_before_the_first_success_are_written_with_it(tmp_path):
    rows = run_sweep(toy, Grid(a=[2.0], b=[20.0, 5.0]), "serial", out=tmp_path / "t.csv", progress=False)
    assert [r["status"] for r in rows] == ["failed", "ok"]
    data, _ = read_table(tmp_path / "t.csv")
    assert list(data["status"]) == ["failed", "ok"] and np.isnan(data["y"][0])


def test_all_points_failed_still_writes_the_table(tmp_path):
    rows = run_sweep(toy, Grid(a=[2.0], b=[20.0]), "serial", out=tmp_path / "t.csv", progress=False)
    assert rows[0]["status"] == "failed"
    assert list(read_table(tmp_path / "t.csv")[0]) == ["point", "a", "b", "status", "error"]


def test_a_result_that_is_not_a_dict_of_the_same_scalars_fails_its_point():
    rows = run_sweep(bad_result, Grid(a=[1.0, 2.0, 3.0]), "serial", progress=False)
    assert [r["status"] for r in rows] == ["ok", "failed", "failed"]
    assert rows[1]["error"] == "TypeError: result 'y' is not a scalar: ndarray"
    assert rows[2]["error"] == "ValueError: result names ['z'] differ from ['y']"


@pytest.mark.parametrize("make, message", [
    (lambda: make_executor("threads"), "unknown executor 'threads'"),
    (lambda: Processes(workers=0), "workers must be an integer >= 1, got 0"),
    (lambda: make_executor(workers=0), "workers must be an integer >= 1, got 0"),
    (lambda: make_executor("dask"), "needs a scheduler address"),
    (lambda: Grid(), "empty grid"),
    (lambda: Grid(a=[]), "empty grid: axis 'a' has no values"),
    (lambda: Grid(status=[1]), r"axis names \['status'\] .* reserved"),
    (lambda: Grid(a=[[1, 2]]), "axis 'a': values must be numbers or strings"),
    (lambda: Grid.from_points([]), "empty grid"),
    (lambda: Grid.from_points([{"a": 1}, {"a": 2, "c": 3}]), r"point 1: unknown axis names \['c'\], missing \[\]"),
    (lambda: Grid.from_points([{"a": 1}], names=("a", "b")), r"point 0: unknown axis names \[\], missing \['b'\]"),
    (lambda: run_sweep(toy, GRID, "serial", out="x.txt"), "expected a .csv or .h5 path"),
])
def test_bad_input_names_the_problem(make, message):
    with pytest.raises(ValueError, match=message):
        make()


def test_default_executor_follows_workers_and_scheduler():
    assert isinstance(make_executor(workers=1), Serial)
    assert make_executor(workers=3).workers == 3 and isinstance(make_executor(), Processes)
    if importlib.util.find_spec("distributed") is not None:
        assert make_executor(workers=3, scheduler="tcp://localhost:8786").address == "tcp://localhost:8786"


def test_trim_study_writes_its_table_through_the_sweep(tmp_path):
    """The stiff HALE's linear trim (alpha = 8.406 deg with the finite steady wake, 8.395 with the
    semi-infinite one) in trim.csv with its status."""
    text = (ROOT / "cases" / "hale.toml").read_text().replace(
        'sigma = [1.0e-5, 0.1, 0.2, 0.3, 0.5], variants = ["linear", "nonlinear"]', 'sigma = [1.0e-5], variants = ["linear"]')
    path = tmp_path / "hale.toml"
    path.write_text(text.replace("[study]\n", "[study]\nworkers = 2\n"))
    assert load_case(path).study.workers == 2
    result = run_case(path, tmp_path / "out", plots=False, workers=1)  # one point: runs here anyway
    data, units = read_table(result.files["trim"])
    assert list(data["status"]) == ["ok"] and (data["sigma"][0], data["linear"][0]) == (1e-5, 1.0)
    assert np.degrees(data["alpha"][0]) == pytest.approx(8.406, abs=0.005) and units["alpha"] == "rad"


@pytest.mark.parametrize("study, message", [
    ("workers = 0", "study.workers: must be >= 1, got 0"),
    ("workers = 1.5", "study.workers: expected an integer"),
    ("scheduler = 8786", "study.scheduler: expected a string"),
    ("scheduler = ' '", "study.scheduler: expected a dask scheduler address"),
])
def test_case_sweep_keys_are_validated(study, message):
    with pytest.raises(CaseError, match=message):
        Case.from_string((ROOT / "cases" / "hale.toml").read_text().replace("[study]\n", f"[study]\n{study}\n"))


def test_cli_workers_and_scheduler_reach_the_run(monkeypatch):
    import sharpfmu.master.run
    from sharpfmu.master.cli import main
    seen = {}
    monkeypatch.setattr(sharpfmu.master.run, "run_case", lambda *a, **k: seen.update(k) or SimpleNamespace(files={}, wall_time={}))
    case = str(ROOT / "cases" / "cantilever.toml")  # the CLI reads the case before it runs
    assert main(["run", case, "--workers", "3", "--scheduler", "tcp://h:8786"]) == 0
    assert (seen["workers"], seen["scheduler"]) == (3, "tcp://h:8786")
    assert main(["run", case]) == 0 and (seen["workers"], seen["scheduler"]) == (None, None)
