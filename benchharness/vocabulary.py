"""The words the harness records: what a method solves, the statuses of traces, truths,
cells and runs, and the accuracies and budgets at which every run is read.

Every value is a ``StrEnum`` whose members equal the strings the results table has always
held, so a member compares equal to its string (``CellStatus.FAILED == "failed"``), lands in
parquet and CSV unchanged, and code can move to the enums one module at a time. The
category columns of :mod:`benchharness.schema` take their domains from here.
"""

from __future__ import annotations

from enum import StrEnum

__all__ = [
    "Objective",
    "TraceStatus",
    "TruthStatus",
    "CellStatus",
    "RunStatus",
    "NOT_COMPUTED",
    "TRUTH_COLUMN_VALUES",
    "FAILING_STATUSES",
    "EPSILONS",
    "BUDGETS",
]

#: The accuracies ``eps`` for which 'iterations to reach eps' is recorded: a method's
#: history records its first iteration at each (:mod:`benchharness.algorithms.history`) and
#: the results table has a column for each (:mod:`benchharness.schema`). Here, below both,
#: so that the method layer does not depend on the report's columns.
EPSILONS: tuple[float, ...] = (1e-2, 1e-3, 1e-4, 1e-6, 1e-8)

#: Iteration budgets at which the error to x_true is recorded (same two readers).
BUDGETS: tuple[int, ...] = (100, 300, 1000, 3000)


class Objective(StrEnum):
    """The problem a method solves, and the kind of a truth: basis pursuit, LASSO(tau) or
    BPDN(sigma) (``min ||x||_1 s.t. ||A x - y||_2 <= sigma``).

    ``"l1"``, the iteration recorder's old word for basis pursuit's ``||x||_1``, is still
    accepted on input: ``Objective("l1") is Objective.BP``.
    """

    BP = "bp"
    LASSO = "lasso"
    BPDN = "bpdn"

    @classmethod
    def _missing_(cls, value: object) -> Objective | None:
        if isinstance(value, str) and value.lower() == "l1":
            return cls.BP
        return None


class TraceStatus(StrEnum):
    """How one run of an iterative method at one tau ended."""

    CONVERGED = "converged"
    MAX_ITER = "max_iter"
    DIVERGED = "diverged"
    FAILED = "failed"


class TruthStatus(StrEnum):
    """How trustworthy an exact truth is, best first.

    Only ``CERTIFIED`` is a truth to measure against without a caveat; every other status
    travels with the rows that use it.
    """

    CERTIFIED = "certified"                  # both solvers agree and the certificate holds
    SOLVED_UNVERIFIED = "solved_unverified"  # a solver says optimal, the certificate failed
    DISAGREEMENT = "disagreement"            # the two solvers differ beyond tolerance
    INFEASIBLE = "infeasible"                # no solution (BP: y outside the range of A)
    SOLVER_FAILED = "solver_failed"          # the primary solver raised or found nothing
    TIMEOUT = "timeout"                      # the wall-clock limit was reached


#: A status column's value for a truth the cell did not need (LASSO truths of GeLMA
#: cells). It is no status of a truth, so it is not a ``TruthStatus``; status columns are
#: never null because parquet cannot round-trip an all-null categorical.
NOT_COMPUTED = "not_computed"

#: The domain of the ``bp_status``, ``lasso_status`` and ``truth_status`` columns.
TRUTH_COLUMN_VALUES: tuple[str, ...] = (*TruthStatus, NOT_COMPUTED)


class CellStatus(StrEnum):
    """The ``status`` column: how a cell ended.

    A cell that ran ends as its trace did (the first four); ``TIMEOUT`` is a cell whose job
    reached the wall-clock limit before a trace came back, ``FAILED`` also a cell whose
    solver, plugin or worker raised. ``UNSUPPORTED``: the method cannot take this problem
    (a real-only peer on complex data); ``UNAVAILABLE``: its package is not installed (the
    error names the extra). Neither is a failure of the run.
    """

    CONVERGED = "converged"
    MAX_ITER = "max_iter"
    DIVERGED = "diverged"
    FAILED = "failed"
    TIMEOUT = "timeout"
    UNSUPPORTED = "unsupported"
    UNAVAILABLE = "unavailable"


#: Cell statuses that count as failures in the end-of-run summary and exit code.
FAILING_STATUSES: tuple[CellStatus, ...] = (CellStatus.FAILED, CellStatus.TIMEOUT,
                                             CellStatus.DIVERGED)


class RunStatus(StrEnum):
    """A run folder's ``status`` in its manifest: going (or killed), stopped by an
    interrupt, or finished and merged."""

    RUNNING = "running"
    INTERRUPTED = "interrupted"
    COMPLETE = "complete"
