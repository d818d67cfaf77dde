"""runner.executors: child processes that are killed at their limit, and only they."""

import time

from benchharness.runner.executors import Failed, LocalProcesses, _run_in_interpreter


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
