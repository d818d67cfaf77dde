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
* :func:`.write_cells` (:mod:`.progress`) writes each finished cell to the run folder
  (atomically, as it comes) and tells the live display.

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

from .progress import Progress
from .run import RunOptions, RunSummary, cache_dir, resume_case, run_case, user_cache_dir

#: What the docs and the command line use; the steps' own names live in their modules
#: (:mod:`.planning`, :mod:`.execution`, :mod:`.executors`, :mod:`.jobs`, :mod:`.progress`).
__all__ = [
    "run_case",
    "resume_case",
    "RunOptions",
    "RunSummary",
    "Progress",
    "cache_dir",
    "user_cache_dir",
]
