"""runner: planning, the three executors, durability, failures, timeouts, resume.

The plugins below are algorithms in the ``module:function`` form; the tests put this
folder on ``sys.path`` so that ``test_runner:<name>`` imports in every process.
"""

import json
import os
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from benchharness.case import parse_case
from benchharness.runner import (
    Failed,
    LocalProcesses,
    RunOptions,
    _run_in_interpreter,
    plan,
    resume_case,
    run_case,
)
from benchharness.store import RunFolder

HERE = Path(__file__).resolve().parent

#: Columns that measure time: they differ from run to run by nature.
TIMING = ["seconds_algorithm", "seconds_truth", "seconds_per_iter"]

SMALL = """
seeds = 2
beta = [0.0, 0.05]
max_iter = 300

[[instances]]
family = "gaussian"
m = 20
n = 50
k = 3

[algorithms.gelma]
alpha = [2, 20]

[algorithms.ista]
alpha = [0.05, 0.2]

[algorithms.fista]
alpha = [0.05, 0.2]
"""


# -- plugins (module:function algorithms) ------------------------------------------------------
def raising(problem, taus, *, max_iter, tol, references):
    raise RuntimeError("plugin exploded")


def stuck_above(problem, taus, *, max_iter, tol, references, limit=1.0):
    """FISTA, except that it never returns when some tau exceeds ``limit`` * tau_max."""
    if np.max(taus) > limit * problem.tau_max:
        time.sleep(600)
    from benchharness import algorithms

    return algorithms.get("fista").function(problem, taus, max_iter=max_iter, tol=tol,
                                            references=references)


def dying(problem, taus, *, max_iter, tol, references):
    os._exit(7)


def random_guess(problem, taus, *, max_iter, tol, references, rng=None):
    """Draws x at random from the generator the runner gives it."""
    from benchharness.algorithms.trace import HISTORY_COLUMNS, Trace

    empty = pd.DataFrame({c: pd.Series(dtype=float) for c in HISTORY_COLUMNS})
    return [Trace(algorithm="random_guess", x=rng.standard_normal(problem.n), iterations=1,
                  status="max_iter", tau=float(t), alpha=float(t / problem.tau_max),
                  history=empty) for t in taus]


# -- helpers -----------------------------------------------------------------------------------
@pytest.fixture
def plugins_on_path(monkeypatch):
    monkeypatch.syspath_prepend(str(HERE))


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    """One truth cache for the module's runs (it is keyed by content: sharing is safe)."""
    path = tmp_path_factory.mktemp("truth-cache")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("BENCHHARNESS_CACHE", str(path))
        yield path


def _case(text=SMALL, name="small"):
    return parse_case(text, name=name, source=f"{name}.toml", base_dir=".")


def _run(tmp_path, text=SMALL, name="run", options=None, **kw):
    return run_case(_case(text), RunFolder(tmp_path / name), options or RunOptions(), **kw)


def values(df):
    """The table without timing columns and the run's name, in cell-id order."""
    return (df.drop(columns=[*TIMING, "run"]).sort_values("cell_id")
            .reset_index(drop=True))


@pytest.fixture(scope="module")
def reference(tmp_path_factory, cache):
    """The in-process run of SMALL that the other executors must reproduce."""
    return run_case(_case(), RunFolder(tmp_path_factory.mktemp("reference") / "run"))


# -- plan --------------------------------------------------------------------------------------
def test_plan_batches_all_alphas_and_solves_truths_once_per_problem():
    case = _case()
    p = plan(case)
    assert len(p.problems) == 2 * 2  # seeds x betas
    for job in p.problems:
        assert job.lasso_alphas == (0.05, 0.2)  # ISTA and FISTA share their LASSO truths
        batches = p.batches[job.key]
        assert [b.first.algorithm.name for b in batches] == ["gelma", "ista", "fista"]
        assert all(len(b.cells) == 2 for b in batches)
        assert [b.alphas for b in batches] == [(2.0, 20.0), (0.05, 0.2), (0.05, 0.2)]
    assert len(p.cells) == len(case.cells()) == 24
    # Finished cells are left out; a problem with nothing left has no job.
    done = {c.cell_id for c in case.cells() if c.seed == 0}
    rest = plan(case, skip=done)
    assert len(rest.problems) == 2 and len(rest.cells) == 12
    assert all(c.seed == 1 for c in rest.cells)


def test_batch_seed_sequence_is_the_cells_identity():
    a = plan(_case()).batches
    b = plan(_case(SMALL.replace("alpha = [2, 20]", "alpha = [20, 2]"))).batches
    for key in a:
        for x, y in zip(a[key], b[key], strict=True):
            assert x.seed_sequence.generate_state(3).tolist() == \
                y.seed_sequence.generate_state(3).tolist()


# -- in process --------------------------------------------------------------------------------
def test_in_process_run_writes_a_complete_folder(reference):
    folder = reference.folder
    df = reference.results
    assert len(df) == 24 and df["cell_id"].is_unique
    assert set(df["status"]) <= {"converged", "max_iter"}
    assert (df["truth_status"] == "certified").all()
    assert (df.loc[df["algorithm"] == "gelma", "lasso_status"] == "not_computed").all()
    assert set(df["own_truth"]) == {"x_bp", "x_lasso"}
    manifest = folder.read_manifest()
    assert manifest["status"] == "complete" and folder.is_complete()
    assert manifest["cells"] == 24 and sum(manifest["counts"].values()) == 24
    assert manifest["case"] == "small" and "[algorithms.fista]" in manifest["case_text"]
    assert manifest["packages"]["numpy"] and manifest["solvers"]["clarabel"]
    assert manifest["machine"]["cpu_count"] >= 1 and manifest["machine"]["blas"]
    assert manifest["started"] <= manifest["ended"]
    hist = pd.read_parquet(folder.path / "history.parquet")
    assert set(hist["cell_id"]) == set(df["cell_id"])
    for name in ("results.parquet", "results.csv"):
        assert (folder.path / name).is_file()
    # A LASSO method is judged against x_lasso(tau): FISTA gets there.
    fista = df[df["algorithm"] == "fista"]
    assert (fista["err_own"] < 1e-6).all()


def test_same_case_same_values(tmp_path, reference, cache):
    again = _run(tmp_path)
    pd.testing.assert_frame_equal(values(again.results), values(reference.results))


# -- other executors ---------------------------------------------------------------------------
def test_two_local_processes_give_the_in_process_table(tmp_path, reference, cache):
    par = _run(tmp_path, options=RunOptions(jobs=2))
    assert par.folder.read_manifest()["options"]["executor"] == "processes"
    pd.testing.assert_frame_equal(values(par.results), values(reference.results))


@pytest.mark.slow
def test_a_dask_cluster_gives_the_in_process_table(tmp_path, reference, cache):
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        out = _run(tmp_path, options=RunOptions(scheduler=cluster.scheduler_address))
    assert out.folder.read_manifest()["options"]["executor"] == "dask"
    pd.testing.assert_frame_equal(values(out.results), values(reference.results))


# -- failures ----------------------------------------------------------------------------------
PLUGIN_CASE = SMALL.replace("seeds = 2", "seeds = 1").replace("beta = [0.0, 0.05]", "beta = 0")


def test_a_raising_plugin_is_a_failed_row_and_the_run_completes(tmp_path, plugins_on_path,
                                                                cache):
    text = PLUGIN_CASE + '[algorithms."test_runner:raising"]\nalpha = [0.1, 0.3]\n'
    out = _run(tmp_path, text)
    df = out.results
    bad = df[df["algorithm"] == "test_runner:raising"]
    assert len(bad) == 2 and (bad["status"] == "failed").all()
    assert bad["error"].str.contains("RuntimeError: plugin exploded").all()
    assert bad["error"].str.contains(r"test_runner.py:\d+ in raising").all()
    # Its truths were computed all the same, and the other cells are unharmed.
    assert (bad["bp_status"] == "certified").all() and bad["err_own"].isna().all()
    assert (df.loc[df["algorithm"] != "test_runner:raising", "status"]
            .isin(["converged", "max_iter"])).all()
    assert out.failures == 2 and out.folder.read_manifest()["status"] == "complete"


def test_a_stuck_cell_is_killed_at_its_limit(tmp_path, plugins_on_path, cache):
    text = PLUGIN_CASE + ('[algorithms.stuck]\nfunction = "test_runner:stuck_above"\n'
                          'alpha = [0.1, 0.5]\nlimit = 0.3\n')
    t0 = time.monotonic()
    out = _run(tmp_path, text, options=RunOptions(cell_timeout=2.0))
    elapsed = time.monotonic() - t0
    df = out.results.set_index("alpha")
    stuck = df[df["algorithm"] == "stuck"]
    # The batch (2 cells: 4 s) was killed, then each cell alone: alpha 0.1 finishes.
    assert stuck.loc[0.1, "status"] in ("converged", "max_iter")
    assert stuck.loc[0.5, "status"] == "timeout"
    assert "killed at the wall-clock limit of 2 s" in stuck.loc[0.5, "error"]
    assert stuck.loc[0.5, "has_x_lasso"] and stuck.loc[0.5, "lasso_status"] == "certified"
    assert elapsed < 60  # the sleeping processes did not run out their 600 s


def test_a_dead_worker_is_a_failed_row(tmp_path, plugins_on_path, cache):
    text = PLUGIN_CASE + '[algorithms."test_runner:dying"]\nalpha = 0.1\n'
    out = _run(tmp_path, text, options=RunOptions(jobs=2))
    row = out.results[out.results["algorithm"] == "test_runner:dying"].iloc[0]
    assert row["status"] == "failed" and "exit code 7" in row["error"]
    assert len(out.results) == 7


def test_algorithms_taking_rng_get_the_batch_stream(tmp_path, plugins_on_path, cache):
    text = PLUGIN_CASE + '[algorithms."test_runner:random_guess"]\nalpha = [0.1, 0.3]\n'
    a = _run(tmp_path, text, name="a").results
    b = _run(tmp_path, text, name="b", options=RunOptions(jobs=2)).results
    pick = ["cell_id", "err_x_true", "l1_norm"]
    a = a.loc[a["algorithm"] == "test_runner:random_guess", pick].sort_values("cell_id")
    b = b.loc[b["algorithm"] == "test_runner:random_guess", pick].sort_values("cell_id")
    pd.testing.assert_frame_equal(a.reset_index(drop=True), b.reset_index(drop=True))
    assert a["l1_norm"].nunique() == 2  # the two alphas drew different vectors


def test_interpreter_fallback_runs_and_kills():
    # The child used where multiprocessing may not start one (a daemonic Dask worker).
    assert _run_in_interpreter(sum, ([1, 2, 3],), 120.0, 1).value == 6
    outcome = _run_in_interpreter(time.sleep, (30,), 1.0, 1)
    assert outcome == Failed("timeout", "killed at the wall-clock limit of 1 s")


def test_local_processes_kill_only_the_late_job():
    pool = LocalProcesses(2, blas_threads=1)
    slow = pool.start(time.sleep, (30,), 0.5)
    fast = pool.start(sum, ([1, 2, 3],), None)
    got = {}
    while len(got) < 2:
        got.update(pool.wait())
    assert got[fast].value == 6
    assert got[slow] == Failed("timeout", "killed at the wall-clock limit of 0.5 s")


# -- durability --------------------------------------------------------------------------------
def test_resume_runs_only_the_missing_cells(tmp_path, reference, cache):
    folder = RunFolder(tmp_path / "run")
    run_case(_case(), folder)
    records = sorted(folder.cells_dir.glob("*.json"))
    removed = records[:5]
    for f in removed:
        f.unlink()
    kept = {f.name: f.stat().st_mtime_ns for f in records[5:]}
    again = run_case(resume_case(folder), folder, resume=True)
    assert again.ran == 5 and len(again.results) == 24
    assert {f.name: f.stat().st_mtime_ns for f in records[5:]} == kept  # not rewritten
    pd.testing.assert_frame_equal(values(again.results), values(reference.results))
    manifest = folder.read_manifest()
    assert manifest["status"] == "complete" and len(manifest["resumed"]) == 1


class _InterruptAfter:
    """A progress display whose user presses Ctrl-C after ``n`` cells."""

    def __init__(self, n):
        self.n, self.seen = n, 0

    def begin(self, total, done):
        pass

    def started(self, label):
        pass

    def advance(self, cells, label):
        self.seen += cells
        if self.seen >= self.n:
            raise KeyboardInterrupt

    def end(self):
        pass


def test_an_interrupted_run_keeps_its_cells_and_says_so(tmp_path, cache):
    folder = RunFolder(tmp_path / "run")
    with pytest.raises(KeyboardInterrupt):
        run_case(_case(), folder, progress=_InterruptAfter(4))
    manifest = folder.read_manifest()
    assert manifest["status"] == "interrupted"
    assert sum(manifest["counts"].values()) == len(folder.finished_rows()) >= 4
    assert not (folder.path / "results.parquet").exists()
    rest = run_case(resume_case(folder), folder, resume=True)
    assert len(rest.results) == 24 and rest.ran == 24 - sum(manifest["counts"].values())


def test_each_cell_record_is_a_complete_row(reference):
    for f in reference.folder.cells_dir.glob("*.json"):
        row = json.loads(f.read_text())
        assert row["cell_id"] == f.stem and row["run"] == reference.folder.name
        assert (f.parent / f"{f.stem}.history.parquet").is_file()

