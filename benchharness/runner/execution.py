"""Execution: the plan's jobs on an executor, yielded as events while they finish.

Truth jobs and batches share the executor's slots; a problem's batches start once its
truths are known, and carry them along. What fails stays in its cells: a truth job that
dies leaves failed truths and the preflight's facts (:func:`_fallback`), a batch killed
at its limit is retried cell by cell, and what is still lost becomes failed rows
(:func:`_failed_records`) with the outcome's status and error.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, replace

from ..case import Cell
from ..metrics import ProblemFacts, RowContext, failed_row
from ..vocabulary import CellStatus, Objective
from .executors import Done, Executor, Outcome
from .jobs import (
    CellRecord,
    JobInputs,
    TruthOutcome,
    cell_truths,
    failed_truth,
    run_batch,
    solve_truths,
)
from .planning import Batch, Plan, Preflight, ProblemJob

__all__ = ["Started", "Finished", "Event", "execute"]


@dataclass(frozen=True)
class Started:
    """A job was handed to the executor."""

    label: str


@dataclass(frozen=True)
class Finished:
    """A job finished: its cells' records, in the order of their batch (none for a truth
    job, whose cells follow in batches)."""

    records: tuple[CellRecord, ...]
    label: str


Event = Started | Finished


def _fallback(outcome: Outcome, facts: ProblemFacts, job: ProblemJob) -> TruthOutcome:
    """The truths of a problem whose job died: failed truths, facts from the preflight."""
    if isinstance(outcome, Done):
        return outcome.value
    bp = failed_truth(Objective.BP, outcome.error)
    lasso = {a: failed_truth(Objective.LASSO, outcome.error) for a in job.lasso_alphas}
    bpdn = {s: failed_truth("bpdn", outcome.error) for s in job.sigmas}
    return TruthOutcome(replace(facts, tau_max=math.nan), bp, lasso, bpdn=bpdn)


def _failed_records(cells: Iterable[Cell], truths: TruthOutcome, facts: ProblemFacts,
                    ctx: RowContext, status: str, error: str) -> tuple[CellRecord, ...]:
    return tuple(CellRecord(failed_row(c.identity, truths.facts or facts, cell_truths(c, truths),
                                       context=ctx, status=status, error=error))
                 for c in cells)


def execute(the_plan: Plan, inputs: JobInputs, executor: Executor, *,
            preflight: Preflight, cell_timeout: float | None = None) -> Iterator[Event]:
    """Run the plan's jobs on ``executor``; yield :class:`Started` and :class:`Finished`.

    Batches go before truth jobs whenever a slot frees up, so cells finish (and are
    recorded) early. ``preflight`` (from :func:`check_instances`) gives problems already
    built, and stands in for a problem whose truth job died.
    """
    ctx = inputs.context
    truth_queue = deque(the_plan.problems)
    ready: deque[tuple[Batch, TruthOutcome]] = deque()
    running: dict[int, tuple[ProblemJob | Batch, TruthOutcome | None]] = {}

    def shape(cell: Cell) -> ProblemFacts:
        return preflight.facts[(cell.instance.family, cell.instance.params_json)]

    while truth_queue or ready or running:
        while len(running) < executor.capacity and (ready or truth_queue):
            if ready:
                batch, truths = ready.popleft()
                limit = None if cell_timeout is None else cell_timeout * len(batch.cells)
                yield Started(batch.label)
                ticket = executor.start(run_batch, (batch, truths, inputs), limit)
                running[ticket] = (batch, truths)
            else:
                job = truth_queue.popleft()
                yield Started(job.label)
                args = (job, inputs, preflight.take(job.key))
                running[executor.start(solve_truths, args, None)] = (job, None)
        for ticket, outcome in executor.wait():
            item, carried = running.pop(ticket)
            if isinstance(item, ProblemJob):
                batches = the_plan.batches[item.key]
                fallback = shape(batches[0].first)
                found = _fallback(outcome, fallback, item)
                if found.facts is None:  # the problem could not be built
                    cells = [c for b in batches for c in b.cells]
                    yield Finished(_failed_records(cells, found, fallback, ctx, CellStatus.FAILED,
                                                   found.error), item.label)
                else:
                    ready.extend((b, found) for b in batches)
                    yield Finished((), item.label)  # no cells: the truths are known
                continue
            assert isinstance(item, Batch) and carried is not None
            if isinstance(outcome, Done):
                yield Finished(tuple(outcome.value), item.label)
            elif outcome.status == CellStatus.TIMEOUT and len(item.cells) > 1:
                ready.extendleft((b, carried) for b in reversed(item.split()))
            else:
                yield Finished(_failed_records(item.cells, carried, shape(item.first), ctx,
                                               outcome.status, outcome.error), item.label)
