"""A case run into a run folder: plan, execute, record, merge, with the manifest.

:func:`run_case` strings the runner's steps together; ``--resume`` plans only the cells
without a record, and :func:`resume_case` reads back the case a folder was started with.
The truth cache is the case's, the environment's (``$BENCHHARNESS_CACHE``) or the user's.
"""

from __future__ import annotations

import os
import sys
from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from ..case import Case, Cell, parse_case
from ..errors import InvalidRun
from ..metrics import RowContext
from ..store import RunFolder
from ..truth.cache import CACHE_ENV
from ..vocabulary import FAILING_STATUSES, RunStatus
from .execution import execute
from .executors import RunOptions, open_executor
from .jobs import JobInputs
from .planning import Preflight, check_instances, count_truths, plan, plan_line
from .progress import Progress, Silent, expected_work, preparing_hook, write_cells
from .provenance import manifest_of, now

__all__ = ["RunOptions", "RunSummary", "run_case", "resume_case", "cache_dir",
           "user_cache_dir"]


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


#: One process, no time limit per cell (``RunOptions`` is frozen: sharing it is safe).
_IN_PROCESS = RunOptions()


def run_case(case: Case, folder: RunFolder, options: RunOptions = _IN_PROCESS, *,
             progress: Progress | None = None, resume: bool = False) -> RunSummary:
    """Run ``case`` into ``folder``: plan, execute, record, merge.

    With ``resume``, cells that already have a record in ``folder`` are not run again.
    The manifest says ``running`` while the run goes, ``complete`` at the end and
    ``interrupted`` after Ctrl-C (a killed run stays ``running``; resume it). Nothing is
    written before the case's instances build and the executor is up.
    """
    progress = progress or Silent()
    preflight = check_instances(case, report=preparing_hook(progress))
    finished = set(folder.finished_rows()) if resume else set()
    planned = {c.cell_id for c in case.cells()}
    the_plan = plan(case, skip=finished)
    manifest = manifest_of(case, folder, options.describe(), truth_cache=cache_dir(case, folder),
                         cells=len(planned), resume=resume)
    inputs = JobInputs(
        context=RowContext(run=folder.name, case=case.name,
                           support_threshold=case.support_threshold,
                           solved_threshold=case.solved_threshold),
        cache=manifest["truth_cache"],
        time_limit=case.truth.time_limit,
    )
    with open_executor(options) as executor:
        folder.write_manifest({**manifest, "counts": dict(_counts(folder))})
        work = {c.cell_id: _cell_work(c, preflight) for c in case.cells()}
        truths = count_truths(the_plan, preflight, manifest["truth_cache"],
                              report=preparing_hook(progress))
        progress.begin(len(planned), len(planned & finished), plan=plan_line(the_plan, truths),
                       work=sum(work.values()),
                       work_done=sum(w for c, w in work.items() if c in finished))
        try:
            events = execute(the_plan, inputs, executor, preflight=preflight,
                             cell_timeout=options.cell_timeout)
            ran = sum(write_cells(folder, events, progress).values())
        except BaseException:
            folder.write_manifest({**manifest, "status": RunStatus.INTERRUPTED, "ended": now(),
                                   "counts": dict(_counts(folder))})
            raise
        finally:
            progress.end()
    results = folder.finalize()
    counts = _counts(folder)
    folder.write_manifest({**manifest, "status": RunStatus.COMPLETE, "ended": now(),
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

