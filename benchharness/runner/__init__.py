"""The runner: plan a case into jobs, execute them somewhere, record each finished cell.

Three steps, each its own function (and module):

* :func:`plan` (:mod:`.planning`) expands the case into cells and groups them: one
  :class:`ProblemJob` per problem (instance x beta x seed) computes its truths once
  (BP, and LASSO at every tau some LASSO method needs), and one :class:`Batch` per
  (problem, algorithm) runs all alphas of that algorithm in one call of its batched
  function.
* :func:`execute` (:mod:`.execution`) runs the jobs (:mod:`.cells`: the work each one
  does) on a :class:`Backend` (:mod:`.backends`) -- in this process, in local worker
  processes, or on a Dask cluster -- and yields events as they finish: a problem's
  batches start once its truths are known, and carry them along.
* :func:`record` (:mod:`.recording`) writes each finished cell to the run folder
  (atomically, as it comes) and reports progress.

:func:`run_case` strings the three together with the manifest (:mod:`.provenance`),
``--resume`` (cells with a record are not planned again) and the final merge.

Failures stay in their cells: an exception in a solver or plugin, a crashed worker, a
batch over its wall-clock limit become rows with a ``status`` and the ``error`` text.
The limit is hard: a limited batch runs in a child process that is killed at the
deadline. A batch of k cells gets k times ``cell_timeout``; when it is killed its cells
are retried one by one, each with ``cell_timeout``, so one stuck alpha does not take
the others with it.
"""

from __future__ import annotations

import os
import sys
from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from ..case import Case, Cell, parse_case
from ..errors import InvalidRun
from ..metrics import RowContext
from ..store import RunFolder
from .backends import Backend, DaskBackend, InProcess, LocalProcesses, cpu_count, open_backend
from .cells import (
    SOLUTION_MAX_N,
    CellRecord,
    JobSettings,
    TruthOutcome,
    cell_truths,
    run_batch,
    solve_truths,
)
from .execution import Event, Finished, Started, execute
from .outcomes import Done, Failed, Outcome, describe
from .planning import (
    Batch,
    Plan,
    Preflight,
    ProblemJob,
    check_instances,
    count_truths,
    plan,
    plan_line,
)
from .provenance import _manifest, _now
from .recording import Progress, _Silent, expected_work, record

__all__ = [
    "ProblemJob",
    "Batch",
    "Plan",
    "JobSettings",
    "CellRecord",
    "Started",
    "Finished",
    "Backend",
    "InProcess",
    "LocalProcesses",
    "DaskBackend",
    "RunOptions",
    "RunSummary",
    "Progress",
    "plan",
    "check_instances",
    "Preflight",
    "solve_truths",
    "run_batch",
    "execute",
    "record",
    "run_case",
    "resume_case",
    "cache_dir",
    "open_backend",
    "FAILING_STATUSES",
    "CACHE_ENV",
    "cpu_count",
    "describe",
    # also public, as they were when the runner was one module
    "TruthOutcome",
    "SOLUTION_MAX_N",
    "cell_truths",
    "Done",
    "Failed",
    "Outcome",
    "Event",
    "DEFAULT_CACHE_NAME",
    "user_cache_dir",
]


#: Cell statuses that count as failures (``--fail-on-error``).
FAILING_STATUSES = ("failed", "timeout", "diverged")

#: The environment variable naming the truth cache when the case does not.
CACHE_ENV = "BENCHHARNESS_CACHE"

#: The truth cache's folder name, next to the run folder, in runs made before the
#: per-user default (:func:`user_cache_dir`); kept for reading those.
DEFAULT_CACHE_NAME = ".benchharness-cache"


def user_cache_dir() -> Path:
    """The per-user truth cache when neither case nor environment names one: every run of
    this user shares its truths, wherever its ``--out`` is. The platform's cache folder:
    ``$XDG_CACHE_HOME`` or ``~/.cache`` (Linux), ``~/Library/Caches`` (macOS),
    ``%LOCALAPPDATA%`` (Windows); then ``benchharness/truths``."""
    if sys.platform == "win32":
        base = Path(os.environ.get("LOCALAPPDATA") or Path.home() / "AppData" / "Local")
    elif sys.platform == "darwin":
        base = Path.home() / "Library" / "Caches"
    else:
        base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "benchharness" / "truths"


@dataclass(frozen=True)
class RunOptions:
    """Where and how to execute: ``jobs`` local processes, or a Dask ``scheduler``."""

    jobs: int = 1
    scheduler: str | None = None  # an address, or "local" for a LocalCluster of ``jobs``
    cell_timeout: float | None = None

    def describe(self) -> dict[str, Any]:
        where = "in-process"
        if self.scheduler is not None:
            where = "dask"
        elif self.jobs > 1 or self.cell_timeout is not None:
            where = "processes"
        return {"executor": where, "jobs": self.jobs, "scheduler": self.scheduler,
                "cell_timeout": self.cell_timeout}


@dataclass(frozen=True)
class RunSummary:
    """What a run produced."""

    folder: RunFolder
    results: pd.DataFrame
    counts: Mapping[str, int]  # status -> cells, over the whole run
    ran: int  # cells run by this invocation (a resumed run skips the others)

    @property
    def failures(self) -> int:
        return sum(n for s, n in self.counts.items() if s in FAILING_STATUSES)


def cache_dir(case: Case, folder: RunFolder) -> str:
    """The truth cache: the case's ``[truth] cache``, else ``$BENCHHARNESS_CACHE``, else
    the per-user :func:`user_cache_dir` (not tied to where the run folder is)."""
    if case.truth.cache:
        return case.truth.cache
    env = os.environ.get(CACHE_ENV)
    if env:
        return env
    return str(user_cache_dir())


def _counts(folder: RunFolder) -> Counter[str]:
    return Counter(str(r.get("status")) for r in folder.finished_rows().values())


def _cell_work(cell: Cell, preflight: Preflight) -> float:
    facts = preflight.facts[(cell.instance.family, cell.instance.params_json)]
    return expected_work(cell.algorithm.max_iter, facts.m, facts.n)


def run_case(case: Case, folder: RunFolder, options: RunOptions = RunOptions(), *,
             progress: Progress | None = None, resume: bool = False) -> RunSummary:
    """Run ``case`` into ``folder``: plan, execute, record, merge.

    With ``resume``, cells that already have a record in ``folder`` are not run again.
    The manifest says ``running`` while the run goes, ``complete`` at the end and
    ``interrupted`` after Ctrl-C (a killed run stays ``running``; resume it). Nothing is
    written before the case's instances build and the backend is up.
    """
    progress = progress or _Silent()
    preflight = check_instances(case)
    finished = set(folder.finished_rows()) if resume else set()
    planned = {c.cell_id for c in case.cells()}
    the_plan = plan(case, skip=finished)
    manifest = _manifest(case, folder, options.describe(), truth_cache=cache_dir(case, folder),
                         cells=len(planned), resume=resume)
    settings = JobSettings(
        context=RowContext(run=folder.name, case=case.name,
                           support_threshold=case.support_threshold,
                           solved_threshold=case.solved_threshold),
        cache=manifest["truth_cache"],
        time_limit=case.truth.time_limit,
    )
    with open_backend(options) as backend:
        folder.write_manifest({**manifest, "counts": dict(_counts(folder))})
        work = {c.cell_id: _cell_work(c, preflight) for c in case.cells()}
        truths = count_truths(the_plan, preflight, manifest["truth_cache"])
        progress.begin(len(planned), len(planned & finished), plan=plan_line(the_plan, truths),
                       work=sum(work.values()),
                       work_done=sum(w for c, w in work.items() if c in finished))
        try:
            events = execute(the_plan, settings, backend, preflight=preflight,
                             cell_timeout=options.cell_timeout)
            ran = sum(record(folder, events, progress).values())
        except BaseException:
            folder.write_manifest({**manifest, "status": "interrupted", "ended": _now(),
                                   "counts": dict(_counts(folder))})
            raise
        finally:
            progress.end()
    results = folder.finalize()
    counts = _counts(folder)
    folder.write_manifest({**manifest, "status": "complete", "ended": _now(),
                           "counts": dict(counts)})
    return RunSummary(folder, results, counts, ran)


def resume_case(folder: RunFolder) -> Case:
    """The case a run folder was started with, from the text its manifest stores."""
    manifest = folder.read_manifest()
    text = manifest.get("case_text")
    if not isinstance(text, str):
        raise InvalidRun(f"{folder.path}: its manifest has no case text to resume from")
    return parse_case(text, name=str(manifest.get("case", folder.name)),
                      source=f"{folder.path}/manifest.json (case {manifest.get('case')!r})",
                      base_dir=manifest.get("case_dir") or folder.path)

