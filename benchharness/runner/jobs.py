"""The work a job does, in whichever process runs it: a problem's truths, a batch's cells.

:func:`solve_truths` builds a problem and solves its truths (through the cache);
:func:`run_batch` makes one batched call of an algorithm and measures each of its cells.
Both take and return plain picklable values, so that an executor may run them anywhere.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from ..case import Cell
from ..errors import MethodUnavailable, UnsupportedProblem
from ..metrics import CellTruths, ProblemFacts, RowContext, cell_history, cell_row, failed_row
from ..problem import Problem
from ..truth.result import Truth
from ..truth.settings import DEFAULT_TIME_LIMIT
from ..vocabulary import CellStatus, Objective, TruthStatus
from .executors import describe
from .planning import Batch, ProblemJob

__all__ = [
    "JobInputs",
    "TruthOutcome",
    "CellRecord",
    "SOLUTION_MAX_N",
    "solve_truths",
    "cell_truths",
    "run_batch",
]


@dataclass(frozen=True)
class JobInputs:
    """What every job of a run is given: the rows' run context, the truth cache and the
    time limit per truth solve (the solvers' own settings are ``truth.TruthSettings``)."""

    context: RowContext
    cache: str | None
    time_limit: float = DEFAULT_TIME_LIMIT  # seconds per truth solve


@dataclass(frozen=True)
class TruthOutcome:
    """A problem job's result: the problem and its truths, or why it could not be built.

    The problem travels on to its batches, so each problem is built (and its norm found)
    once; ``facts`` stay behind for rows of cells that produce no trace.
    """

    facts: ProblemFacts | None
    bp: Truth | None
    lasso: Mapping[float, Truth] = field(default_factory=dict)
    error: str = ""
    bpdn: Mapping[float, Truth] = field(default_factory=dict)  # by sigma, noise units
    problem: Problem | None = None


@dataclass(frozen=True)
class CellRecord:
    """One finished cell: its row and its history (None when it produced no trace)."""

    row: dict[str, Any]
    history: pd.DataFrame | None = None
    #: the final iterate and the planted signal, kept for the report's image panels
    #: (only for n <= SOLUTION_MAX_N: vectors are not what the tables are for)
    x: np.ndarray | None = None
    x_true: np.ndarray | None = None


#: Cells with at most this many unknowns keep their final iterate in the run folder.
SOLUTION_MAX_N = 20_000


def failed_truth(kind: Objective | str, message: str, tau: float | None = None) -> Truth:
    """The truth of a solve that raised, or of a truth job that died: no solution, why."""
    return Truth(kind=str(kind), x=None, objective=math.inf,  # type: ignore[arg-type]
                 status=TruthStatus.SOLVER_FAILED, tau=tau, message=message)


def solve_truths(job: ProblemJob, inputs: JobInputs,
                 problem: Problem | None = None) -> TruthOutcome:
    """Build the problem (unless given); solve BP and LASSO at each tau, through the cache."""
    from .. import truth

    if problem is None:
        try:
            problem = job.instance.make(seed=job.seed, beta=job.beta)
        except Exception as exc:  # a family that fails on this seed: the cells say so
            return TruthOutcome(None, None, error=f"building the problem: {describe(exc)}")
    try:
        bp = truth.basis_pursuit(problem, cache=inputs.cache, time_limit=inputs.time_limit)
    except Exception as exc:
        bp = failed_truth(Objective.BP, describe(exc))
    lasso: dict[float, Truth] = {}
    if job.lasso_alphas:
        taus = problem.tau(job.lasso_alphas)  # the taus its batches run at
        try:
            solved = truth.lasso(problem, taus, cache=inputs.cache,
                                 time_limit=inputs.time_limit)
            lasso = dict(zip(job.lasso_alphas, solved, strict=True))
        except Exception as exc:
            lasso = {a: failed_truth(Objective.LASSO, describe(exc), float(t))
                     for a, t in zip(job.lasso_alphas, taus, strict=True)}
    bpdn: dict[float, Truth] = {}
    if job.sigmas:
        try:
            solved = truth.bpdn(problem, job.absolute_sigmas(problem), cache=inputs.cache,
                                time_limit=inputs.time_limit)
            bpdn = dict(zip(job.sigmas, solved, strict=True))
        except Exception as exc:
            bpdn = {s: failed_truth("bpdn", describe(exc)) for s in job.sigmas}
    _ = problem.norm  # the step sizes of every method need it: find it once, here
    return TruthOutcome(ProblemFacts.of(problem), bp, lasso, problem=problem, bpdn=bpdn)


def cell_truths(cell: Cell, outcome: TruthOutcome) -> CellTruths:
    lasso = outcome.lasso.get(cell.alpha) if cell.algorithm.solves == Objective.LASSO else None
    bpdn = None if cell.sigma is None else outcome.bpdn.get(cell.sigma)
    return CellTruths(bp=outcome.bp, lasso=lasso, bpdn=bpdn)


def _references(problem: Any, truths: Sequence[CellTruths], solves: str,
                bpdn: Mapping[float, Truth]) -> Any:
    """The batch's references: x_true, x_bp, x_lasso at its taus (LASSO methods), and
    x_bpdn at every sigma of its cells (keyed by sigma in noise units), so that a run
    shared by several sigmas records a curve per sigma."""
    from ..algorithms.references import References

    bp = truths[0].bp if truths else None
    x_bp = None if bp is None else bp.x
    x_lasso = None
    if solves == Objective.LASSO:
        cols = [t.lasso.x if t.lasso is not None else None for t in truths]
        if all(c is not None for c in cols):
            x_lasso = np.stack(cols, axis=1)  # type: ignore[arg-type]
    x_bpdn = tuple((sigma, t.x) for sigma, t in sorted(bpdn.items()) if t.x is not None)
    return References(x_true=problem.x_true, x_bp=x_bp, x_lasso=x_lasso, x_bpdn=x_bpdn)


def run_batch(batch: Batch, truths: TruthOutcome, inputs: JobInputs) -> list[CellRecord]:
    """Run one batched call and measure each of its cells.

    An exception of the algorithm (or a malformed return value) becomes a ``failed``
    row for every cell of the batch, with the exception's text.
    """
    from .. import algorithms
    from ..algorithms.fused import warm_up

    first = batch.first
    grid = first.algorithm
    per_cell = [cell_truths(c, truths) for c in batch.cells]
    ctx = inputs.context
    problem = truths.problem
    if problem is None:  # its truth job died: build it here
        problem = first.instance.make(seed=first.seed, beta=first.beta)
    facts = ProblemFacts.of(problem)

    def failed(error: str, seconds: float = math.nan,
               status: CellStatus = CellStatus.FAILED) -> list[CellRecord]:
        return [CellRecord(failed_row(c.identity, facts, t, context=ctx, status=status,
                                      error=error, seconds_algorithm=seconds))
                for c, t in zip(batch.cells, per_cell, strict=True)]

    start = time.perf_counter()
    try:
        spec = algorithms.get(grid.function)
        taus = problem.tau(batch.alphas)  # those of the job's LASSO truths
        kwargs: dict[str, Any] = dict(grid.settings)
        # one run per alpha: cells at several sigmas share it (and its truths but BPDN:
        # one history column per sigma); a BPDN method's batch is at one sigma, given to it
        at_alpha = {c.alpha: t for c, t in zip(batch.cells, per_cell, strict=True)}
        bpdn = {c.sigma: t.bpdn for c, t in zip(batch.cells, per_cell, strict=True)
                if c.sigma is not None and t.bpdn is not None}
        references = _references(problem, [at_alpha[a] for a in batch.alphas], grid.solves,
                                 bpdn)
        if grid.solves == Objective.BPDN:
            kwargs["sigma"] = batch.absolute_sigma(problem)
        warm_up()  # once a process: the first batch timed would pay the compiled loops' loading
        start = time.perf_counter()
        # spec.run: the one call site shared with bh.solve (counted products, rng)
        traces = spec.run(problem, taus, max_iter=grid.max_iter, tol=grid.tol,
                          references=references,
                          rng=np.random.default_rng(batch.seed_sequence), **kwargs)
        seconds = (time.perf_counter() - start) / len(batch.cells)
    except (UnsupportedProblem, MethodUnavailable) as exc:  # a peer that cannot run here
        return failed(str(exc), math.nan, CellStatus(exc.status))
    except Exception as exc:
        return failed(describe(exc), (time.perf_counter() - start) / len(batch.cells))
    trace_of = dict(zip(batch.alphas, traces, strict=True))
    records = []
    for cell, t in zip(batch.cells, per_cell, strict=True):
        trace = trace_of[cell.alpha]
        row = cell_row(cell.identity, problem, t, trace, context=ctx,
                       seconds_algorithm=seconds)
        keep = problem.n <= SOLUTION_MAX_N
        records.append(CellRecord(row, cell_history(cell.identity, trace),
                                  x=trace.x if keep else None,
                                  x_true=problem.x_true if keep else None))
    return records
