"""runner.execution and runner.jobs: failures stay in their cells; plugins get their rng.

The plugins below are algorithms in the ``module:function`` form; the tests put this
folder on ``sys.path`` so that ``test_execution:<name>`` imports in every process.
"""

import os
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from benchharness.runner import RunOptions

HERE = Path(__file__).resolve().parent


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


@pytest.fixture(scope="session")
def plugin_case(small_case):
    """The small case on one problem (seed 0, beta 0): a plugin's cells join 6 others."""
    return small_case.replace("seeds = 2", "seeds = 1").replace("beta = [0.0, 0.05]", "beta = 0")


# -- failures ----------------------------------------------------------------------------------
def test_a_raising_plugin_is_a_failed_row_and_the_run_completes(run, plugin_case,
                                                                plugins_on_path, cache):
    text = plugin_case + '[algorithms."test_execution:raising"]\nalpha = [0.1, 0.3]\n'
    out = run(text)
    df = out.results
    bad = df[df["algorithm"] == "test_execution:raising"]
    assert len(bad) == 2 and (bad["status"] == "failed").all()
    assert bad["error"].str.contains("RuntimeError: plugin exploded").all()
    assert bad["error"].str.contains(r"test_execution.py:\d+ in raising").all()
    # Its truths were computed all the same, and the other cells are unharmed.
    assert (bad["bp_status"] == "certified").all() and bad["err_own"].isna().all()
    assert (df.loc[df["algorithm"] != "test_execution:raising", "status"]
            .isin(["converged", "max_iter"])).all()
    assert out.failures == 2 and out.folder.read_manifest()["status"] == "complete"


@pytest.mark.slow  # waits out real wall-clock limits (the batch, then each cell)
def test_a_stuck_cell_is_killed_at_its_limit(run, plugin_case, plugins_on_path, cache):
    text = plugin_case + ('[algorithms.stuck]\nfunction = "test_execution:stuck_above"\n'
                          'alpha = [0.1, 0.5]\nlimit = 0.3\n')
    t0 = time.monotonic()
    out = run(text, options=RunOptions(cell_timeout=2.0))
    elapsed = time.monotonic() - t0
    df = out.results.set_index("alpha")
    stuck = df[df["algorithm"] == "stuck"]
    # The batch (2 cells: 4 s) was killed, then each cell alone: alpha 0.1 finishes.
    assert stuck.loc[0.1, "status"] in ("converged", "max_iter")
    assert stuck.loc[0.5, "status"] == "timeout"
    assert "killed at the wall-clock limit of 2 s" in stuck.loc[0.5, "error"]
    assert stuck.loc[0.5, "has_x_lasso"] and stuck.loc[0.5, "lasso_status"] == "certified"
    assert elapsed < 60  # the sleeping processes did not run out their 600 s


def test_a_dead_worker_is_a_failed_row(run, plugin_case, plugins_on_path, cache):
    text = plugin_case + '[algorithms."test_execution:dying"]\nalpha = 0.1\n'
    out = run(text, options=RunOptions(jobs=2))
    row = out.results[out.results["algorithm"] == "test_execution:dying"].iloc[0]
    assert row["status"] == "failed" and "exit code 7" in row["error"]
    assert len(out.results) == 7


def test_algorithms_taking_rng_get_the_batch_stream(run, plugin_case, plugins_on_path, cache):
    text = plugin_case + '[algorithms."test_execution:random_guess"]\nalpha = [0.1, 0.3]\n'
    a = run(text, name="a").results
    b = run(text, name="b", options=RunOptions(jobs=2)).results
    pick = ["cell_id", "err_x_true", "l1_norm"]
    a = a.loc[a["algorithm"] == "test_execution:random_guess", pick].sort_values("cell_id")
    b = b.loc[b["algorithm"] == "test_execution:random_guess", pick].sort_values("cell_id")
    pd.testing.assert_frame_equal(a.reset_index(drop=True), b.reset_index(drop=True))
    assert a["l1_norm"].nunique() == 2  # the two alphas drew different vectors
