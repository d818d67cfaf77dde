"""The runner: plan a case into jobs, execute them somewhere, record each finished cell.

Three steps, each its own function (and module):

* :func:`plan` (:mod:`.planning`) expands the case into cells and groups them: one
  :class:`ProblemJob` per problem (instance x beta x seed) computes its truths once
  (BP, and LASSO at every tau some LASSO method needs), and one :class:`Batch` per
  (problem, algorithm) runs all alphas of that algorithm in one call of its batched
  function.
* :func:`execute` (:mod:`.execution`) runs the jobs (:mod:`.jobs`: the work each one
  does) on an :class:`Executor` (:mod:`.executors`) -- in this process, in local worker
  processes, or on a Dask cluster -- and yields events as they finish: a problem's
  batches start once its truths are known, and carry them along.
* :func:`record` (:mod:`.progress`) writes each finished cell to the run folder
  (atomically, as it comes) and reports progress.

:func:`run_case` (:mod:`.run`) strings the three together with the manifest
(:mod:`.provenance`), ``--resume`` (cells with a record are not planned again) and the
final merge.

Failures stay in their cells: an exception in a solver or plugin, a crashed worker, a
batch over its wall-clock limit become rows with a ``status`` and the ``error`` text.
The limit is hard: a limited batch runs in a child process that is killed at the
deadline. A batch of k cells gets k times ``cell_timeout``; when it is killed its cells
are retried one by one, each with ``cell_timeout``, so one stuck alpha does not take
the others with it.
"""

from __future__ import annotations

from ..vocabulary import FAILING_STATUSES
from .execution import Event, Finished, Started, execute
from .executors import (
    DaskExecutor,
    Done,
    Executor,
    Failed,
    InProcess,
    LocalProcesses,
    Outcome,
    cpu_count,
    describe,
    open_executor,
)
from .jobs import SOLUTION_MAX_N, CellRecord, JobSettings, TruthOutcome, run_batch, solve_truths
from .planning import Batch, Plan, Preflight, ProblemJob, check_instances, plan
from .progress import Progress, expected_work, record
from .run import RunOptions, RunSummary, cache_dir, resume_case, run_case, user_cache_dir

__all__ = [
    # running a case
    "run_case",
    "resume_case",
    "RunOptions",
    "RunSummary",
    "Progress",
    "cache_dir",
    "user_cache_dir",
    "FAILING_STATUSES",
    # the steps
    "plan",
    "check_instances",
    "execute",
    "record",
    "expected_work",
    "solve_truths",
    "run_batch",
    # what the steps pass on
    "Plan",
    "Preflight",
    "ProblemJob",
    "Batch",
    "JobSettings",
    "TruthOutcome",
    "CellRecord",
    "SOLUTION_MAX_N",
    "Event",
    "Started",
    "Finished",
    # where jobs run
    "Executor",
    "InProcess",
    "LocalProcesses",
    "DaskExecutor",
    "open_executor",
    "cpu_count",
    "Outcome",
    "Done",
    "Failed",
    "describe",
]
