"""Metrics: one result row per cell, and the cell's per-iteration history.

The columns are ``schema.RESULT_COLUMNS``; their meaning is the contract in
``docs/results.md``. In short, for the final iterate ``x`` and a reference ``x*``:

* relative error ``||x - x*||_2 / ||x*||_2`` (the absolute ``||x||_2`` when ``x* = 0``),
  NaN when the reference is absent; ``err_own`` uses the method's own truth (``x_bp`` for
  methods solving BP, ``x_lasso(tau)`` for methods solving LASSO(tau), ``x_bpdn(sigma)``
  for methods solving BPDN); ``err_own_inf`` the same in the max norm;
* support recovery against ``x_true`` at the relative threshold ``r``:
  ``supp(v) = {i : |v_i| > r max_i |x_true_i|}``;
* iterations to ``eps`` from ``Trace.first_reached`` (exact under a subsampled history)
  of the own truth, of ``x_true`` and of ``x_bpdn(sigma)``, the closest approach to
  ``x_bpdn(sigma)`` over the history, and the error to ``x_true`` after each budget of
  ``schema.BUDGETS`` iterations.

:func:`cell_row` builds the row of a cell that ran; :func:`failed_row` the row of a cell
that produced no trace (its solver raised, timed out or crashed), from what is known
without one.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from .algorithms.references import bpdn_reference
from .algorithms.trace import Trace
from .problem import Problem
from .schema import (
    BUDGETS,
    EPSILONS,
    HISTORY_TABLE_COLUMNS,
    RESULT_COLUMNS,
    budget_col,
    iters_bpdn_col,
    iters_own_col,
    iters_true_col,
    products_own_col,
)
from .truth import lower_bound
from .truth.result import Truth
from .vocabulary import NOT_COMPUTED, Objective, TraceStatus, TruthStatus

__all__ = [
    "SUPPORT_THRESHOLD",
    "SOLVED_THRESHOLD",
    "CellIdentity",
    "RowContext",
    "ProblemFacts",
    "CellTruths",
    "relative_error",
    "relative_error_inf",
    "support_counts",
    "own_objective",
    "cell_row",
    "failed_row",
    "cell_history",
]

NA: Any = pd.NA

#: The default relative threshold of a support: ``|v_i| > r max_i |x_true_i|``.
SUPPORT_THRESHOLD = 1e-2
#: The default bound on ``||x - x*||_inf / ||x*||_inf`` below which a cell is solved.
SOLVED_THRESHOLD = 1e-4


@dataclass(frozen=True)
class CellIdentity:
    """What a row records of its cell: the id, the grid coordinates, what the method solves
    and its iteration budget (the case's ``Cell.identity`` gives it)."""

    cell_id: str
    family: str
    instance: str  # the instance's name, e.g. ``gaussian[k=3,m=20,n=50]``
    params: str  # the resolved family parameters, canonical JSON
    seed: int
    beta: float
    algorithm: str
    settings: str  # the settings label, "" at the method's defaults
    alpha: float
    solves: Objective
    max_iter: int
    sigma: float | None = None  # the BPDN bound in noise units; None on noise-free cells

    @property
    def own_truth(self) -> str:
        """The reference the method converges to: ``x_lasso``, ``x_bpdn`` (a method solving
        BPDN on a cell with sigma) or ``x_bp`` (BP; BPDN at sigma 0 on noise-free cells)."""
        if self.solves == Objective.LASSO:
            return "x_lasso"
        if self.solves == Objective.BPDN and self.sigma is not None:
            return "x_bpdn"
        return "x_bp"

    def trace_key(self, reference: str) -> str:
        """The name of ``reference`` in the cell's trace: ``x_bpdn`` is the column of the
        cell's own sigma (:func:`.algorithms.references.bpdn_reference`)."""
        return bpdn_reference(self.sigma) if reference == "x_bpdn" else reference


@dataclass(frozen=True)
class RowContext:
    """What a row needs from the run rather than from the cell."""

    run: str
    case: str
    support_threshold: float = SUPPORT_THRESHOLD
    solved_threshold: float = SOLVED_THRESHOLD


@dataclass(frozen=True)
class ProblemFacts:
    """What the row of a cell records about its problem, without the problem's data."""

    m: int
    n: int
    is_complex: bool
    tau_max: float  # ||A^* y||_inf; NaN when the problem could not be built
    true_support: int | None  # nonzeros of x_true; None without x_true

    @classmethod
    def of(cls, problem: Problem) -> ProblemFacts:
        x = problem.x_true
        return cls(problem.m, problem.n, problem.is_complex, problem.tau_max,
                   None if x is None else int(np.count_nonzero(x)))


@dataclass(frozen=True)
class CellTruths:
    """The exact solutions a cell is judged against: BP, and LASSO at the cell's tau."""

    bp: Truth | None = None
    lasso: Truth | None = None  # None for methods that solve BP
    bpdn: Truth | None = None  # at the cell's sigma; None on noise-free cells

    def own(self, solves: Objective) -> Truth | None:
        if solves == Objective.LASSO:
            return self.lasso
        if solves == Objective.BPDN and self.bpdn is not None:
            return self.bpdn
        return self.bp  # BP; and BPDN at sigma 0 (noise-free cells) is BP


def _x(truth: Truth | None) -> np.ndarray | None:
    return None if truth is None else truth.x


def _status(truth: Truth | None) -> str:
    return NOT_COMPUTED if truth is None else truth.status


# -- the measures ----------------------------------------------------------------------------
def relative_error(x: np.ndarray, ref: np.ndarray | None) -> float:
    """``||x - ref||_2 / ||ref||_2``; ``||x||_2`` when ``ref = 0``; NaN without ``ref``."""
    if ref is None:
        return math.nan
    scale = float(np.linalg.norm(ref))
    diff = float(np.linalg.norm(x - ref))
    return diff / scale if scale > 0 else diff


def relative_error_inf(x: np.ndarray, ref: np.ndarray | None) -> float:
    """``||x - ref||_inf / ||ref||_inf``; ``||x||_inf`` when ``ref = 0``; NaN without ``ref``."""
    if ref is None:
        return math.nan
    scale = float(np.max(np.abs(ref)))
    diff = float(np.max(np.abs(x - ref)))
    return diff / scale if scale > 0 else diff


def support_counts(x: np.ndarray, x_true: np.ndarray, threshold: float) -> dict[str, Any]:
    """``true_support, found, missed, ghosts, exact_support`` of ``x`` against ``x_true``.

    ``supp(v) = {i : |v_i| > threshold * max_i |x_true_i|}``; the true support is the set
    of nonzeros of ``x_true``.
    """
    true_nz = np.abs(x_true) > 0
    cut = threshold * float(np.max(np.abs(x_true))) if true_nz.any() else 0.0
    supp = np.abs(x) > cut
    true_support = int(np.count_nonzero(true_nz))
    found = int(np.count_nonzero(supp & true_nz))
    ghosts = int(np.count_nonzero(supp & ~true_nz))
    missed = true_support - found
    return {
        "true_support": true_support,
        "found": found,
        "missed": missed,
        "ghosts": ghosts,
        "exact_support": missed == 0 and ghosts == 0,
    }


def own_objective(problem: Problem, x: np.ndarray | None, solves: Objective,
                  tau: float) -> float:
    """BP: ``||x||_1``; LASSO: ``tau ||x||_1 + ||A x - y||_2^2 / 2`` (NaN without ``x``)."""
    if x is None:
        return math.nan
    l1 = float(np.sum(np.abs(x)))
    if solves != Objective.LASSO:
        return l1
    r = problem.matvec(x) - problem.y
    return tau * l1 + 0.5 * float(np.vdot(r, r).real)


def bp_bound(problem: Problem, x: np.ndarray, w: np.ndarray) -> dict[str, float]:
    """``bp_lower_bound`` and ``bp_gap`` of an iterate x from a dual vector w (docs/results.md).

    The bound holds for any w, so it needs no truth: it is the one accuracy figure
    left on problems too large for an exact solve.
    """
    lb = lower_bound(problem.A, problem.y, np.asarray(w))
    if not math.isfinite(lb):
        return {"bp_lower_bound": math.nan, "bp_gap": math.nan}
    l1 = float(np.sum(np.abs(x)))
    return {"bp_lower_bound": lb, "bp_gap": (l1 - lb) / lb if lb > 0 else math.nan}


def _relative_residual(problem: Problem, r: np.ndarray) -> float:
    """``||r|| / ||y||`` for the residual ``r = y - A x`` (``||r||`` when y = 0)."""
    nr = float(np.linalg.norm(r))
    ny = float(np.linalg.norm(problem.y))
    return nr / ny if ny > 0 else nr


def _first(first_reached: Mapping[str, Mapping[float, int]], ref: str) -> dict[float, float]:
    reached = first_reached.get(ref, {})
    return {e: float(reached[e]) if e in reached else math.nan for e in EPSILONS}


def _products_own(trace: Trace, row: Mapping[str, Any]) -> dict[str, float]:
    """``products_own_<eps>``: the iterations to eps at the run's products per iteration,
    ``round(iters_own_<eps> * products / iterations)`` (docs/results.md)."""
    iterations = int(trace.iterations)
    products = math.nan if trace.products is None else int(trace.products)
    out = {}
    for e in EPSILONS:
        k = row[iters_own_col(e)]
        out[products_own_col(e)] = (float(round(k * products / iterations))
                                    if iterations > 0 and math.isfinite(k)
                                    and math.isfinite(products) else math.nan)
    return out


def _bpdn_approach(cell: CellIdentity, trace: Trace, has_x_bpdn: bool) -> dict[str, float]:
    """``iters_bpdn_<eps>`` (exact, from ``first_reached``), ``min_err_x_bpdn`` and
    ``iter_min_err_x_bpdn`` (over the history's rows) of the cell's own sigma; NaN without
    x_bpdn or where the trace does not carry its column."""
    key = cell.trace_key("x_bpdn")
    column = f"err_{key}"
    out: dict[str, float] = {iters_bpdn_col(e): math.nan for e in EPSILONS}
    out.update(min_err_x_bpdn=math.nan, iter_min_err_x_bpdn=math.nan)
    if not has_x_bpdn or cell.sigma is None or column not in trace.history.columns:
        return out
    for e, k in _first(trace.first_reached, key).items():
        out[iters_bpdn_col(e)] = k
    errors = trace.history[column].to_numpy(dtype=float)
    if np.isfinite(errors).any():
        i = int(np.nanargmin(np.where(np.isfinite(errors), errors, np.nan)))
        out.update(min_err_x_bpdn=float(errors[i]),
                   iter_min_err_x_bpdn=float(trace.history["iteration"].iloc[i]))
    return out


def _history_error_at(trace: Trace, budget: int) -> float:
    h = trace.history
    hit = h.loc[h["iteration"] == budget, "err_x_true"]
    return float(hit.iloc[0]) if len(hit) else math.nan


def _budget_errors(cell: CellIdentity, trace: Trace, final_err_true: float,
                   has_x_true: bool) -> dict[str, float]:
    """``err_true_at_<B>``: the error to x_true after B iterations (see the module notes)."""
    out = {}
    for b in BUDGETS:
        value = math.nan
        if has_x_true and b <= cell.max_iter:
            if trace.iterations >= b:
                value = final_err_true if trace.iterations == b else _history_error_at(trace, b)
            elif trace.status == TraceStatus.CONVERGED:
                value = final_err_true  # stopped early: the iterate would not move
        out[budget_col(b)] = value
    return out


# -- rows ------------------------------------------------------------------------------------
def _identity(cell: CellIdentity, facts: ProblemFacts, truths: CellTruths,
              ctx: RowContext) -> dict[str, Any]:
    own = truths.own(cell.solves)
    return {
        "run": ctx.run,
        "case": ctx.case,
        "cell_id": cell.cell_id,
        "family": cell.family,
        "instance": cell.instance,
        "params": cell.params,
        "m": facts.m,
        "n": facts.n,
        "is_complex": facts.is_complex,
        "seed": cell.seed,
        "beta": cell.beta,
        "sigma": math.nan if cell.sigma is None else cell.sigma,
        "algorithm": cell.algorithm,
        "settings": cell.settings,
        "alpha": cell.alpha,
        "tau": cell.alpha * facts.tau_max,
        "own_truth": cell.own_truth,
        "has_x_true": facts.true_support is not None,
        "has_x_bp": _x(truths.bp) is not None,
        "has_x_lasso": _x(truths.lasso) is not None,
        "has_x_bpdn": _x(truths.bpdn) is not None,
        "support_threshold": ctx.support_threshold,
        "solved_threshold": ctx.solved_threshold,
        "max_iter": cell.max_iter,
        "bp_status": _status(truths.bp),
        "lasso_status": _status(truths.lasso),
        "bpdn_status": _status(truths.bpdn),
        "truth_status": _status(own),
        # a failed truth's reason would be lost with the solve (the error column is the
        # method's): a user must see why a cell has no exact answer
        "truth_error": "" if own is None or own.status == TruthStatus.CERTIFIED else own.message,
        "seconds_truth": _truth_seconds(truths),
    }


def _truth_seconds(truths: CellTruths) -> float:
    times = [t.seconds for t in (truths.bp, truths.lasso, truths.bpdn)
             if t is not None and math.isfinite(t.seconds)]
    return float(sum(times)) if times else math.nan


def _no_support() -> dict[str, Any]:
    return dict(true_support=NA, found=NA, missed=NA, ghosts=NA, exact_support=NA)


def cell_row(cell: CellIdentity, problem: Problem, truths: CellTruths, trace: Trace, *,
             context: RowContext, seconds_algorithm: float) -> dict[str, Any]:
    """The result row of a cell that ran: exactly the columns of ``schema.RESULT_COLUMNS``."""
    facts = ProblemFacts.of(problem)
    row = _identity(cell, facts, truths, context)
    solves = cell.solves
    tau = row["tau"]
    own = truths.own(solves)
    x = np.asarray(trace.x)
    x_own = _x(own)
    x_true = problem.x_true
    finite = bool(np.all(np.isfinite(x)))
    if finite:
        r = problem.y - problem.matvec(x)  # one product for the residual and the bound
        row.update(
            err_x_true=relative_error(x, x_true),
            err_x_bp=relative_error(x, _x(truths.bp)),
            err_x_lasso=relative_error(x, _x(truths.lasso)),
            err_x_bpdn=relative_error(x, _x(truths.bpdn)),
            err_own=relative_error(x, x_own),
            err_own_inf=relative_error_inf(x, x_own),
            residual=_relative_residual(problem, r),
            l1_norm=float(np.sum(np.abs(x))),
            objective=own_objective(problem, x, solves, tau),
        )
        row.update(bp_bound(problem, x, r if trace.dual is None else trace.dual))
        row.update(_no_support() if x_true is None
                   else support_counts(x, x_true, context.support_threshold))
    else:  # a diverged iterate is infinitely far from everything it is compared with
        inf_or_nan = {name: (math.inf if ref is not None else math.nan) for name, ref in (
            ("err_x_true", x_true), ("err_x_bp", _x(truths.bp)),
            ("err_x_lasso", _x(truths.lasso)), ("err_x_bpdn", _x(truths.bpdn)),
            ("err_own", x_own), ("err_own_inf", x_own))}
        row.update(inf_or_nan, residual=math.inf, l1_norm=math.inf, objective=math.inf,
                   bp_lower_bound=math.nan, bp_gap=math.nan)
        row.update(_no_support())
    row["objective_own_truth"] = own_objective(problem, x_own, solves, tau)
    own_ref = cell.trace_key(row["own_truth"])
    for e, k in _first(trace.first_reached, own_ref).items():
        row[iters_own_col(e)] = k if x_own is not None else math.nan
    row.update(_products_own(trace, row))
    for e, k in _first(trace.first_reached, "x_true").items():
        row[iters_true_col(e)] = k if x_true is not None else math.nan
    row.update(_bpdn_approach(cell, trace, _x(truths.bpdn) is not None))
    row.update(_budget_errors(cell, trace, row["err_x_true"], x_true is not None))
    iterations = int(trace.iterations)
    solved = bool(x_own is not None and row["err_own_inf"] < context.solved_threshold)
    row.update(
        solved=solved,
        # the method's own claim of convergence, audited: NA where it claimed nothing or
        # there is no exact answer to hold it to
        claim_held=(solved if trace.status == TraceStatus.CONVERGED and x_own is not None
                    else NA),
        iterations=iterations,
        products=NA if trace.products is None else int(trace.products),
        status=trace.status,
        seconds_algorithm=seconds_algorithm,
        seconds_per_iter=seconds_algorithm / iterations if iterations > 0 else math.nan,
        error=trace.message if trace.status in (TraceStatus.DIVERGED, TraceStatus.FAILED) else "",
    )
    return _ordered(row)


def failed_row(cell: CellIdentity, facts: ProblemFacts, truths: CellTruths, *, context: RowContext,
               status: str, error: str, seconds_algorithm: float = math.nan) -> dict[str, Any]:
    """The row of a cell without a trace: identity, truths and ``status``; no measures."""
    row = _identity(cell, facts, truths, context)
    nan_cols = ["err_x_true", "err_x_bp", "err_x_lasso", "err_x_bpdn", "err_own", "err_own_inf",
                "residual", "l1_norm", "bp_lower_bound", "bp_gap", "objective",
                *map(iters_own_col, EPSILONS), *map(iters_true_col, EPSILONS),
                *map(iters_bpdn_col, EPSILONS), "min_err_x_bpdn", "iter_min_err_x_bpdn",
                *map(budget_col, BUDGETS), *map(products_own_col, EPSILONS)]
    row.update(dict.fromkeys(nan_cols, math.nan))
    row.update(_no_support())
    own = truths.own(cell.solves)
    # Without the problem's data: the truth's own record of its objective.
    row["objective_own_truth"] = math.nan if own is None or own.x is None else own.objective
    row.update(solved=False, claim_held=NA, iterations=0, products=NA, status=status,
               seconds_algorithm=seconds_algorithm, seconds_per_iter=math.nan, error=error)
    return _ordered(row)


def _ordered(row: dict[str, Any]) -> dict[str, Any]:
    missing = [c for c in RESULT_COLUMNS if c not in row]
    extra = [c for c in row if c not in RESULT_COLUMNS]
    if missing or extra:  # a bug in this module, not bad input
        raise AssertionError(f"row columns: missing {missing}, unexpected {extra}")
    return {c: row[c] for c in RESULT_COLUMNS}


def cell_history(cell: CellIdentity, trace: Trace) -> pd.DataFrame:
    """The cell's history: ``schema.HISTORY_TABLE_COLUMNS`` without ``run`` and ``cell_id``.

    ``err_x_bpdn`` is the trace's column of the cell's own sigma (a run shared by several
    sigmas carries one each); ``err_own`` is the column of the method's own truth
    (``err_x_bp``, ``err_x_lasso`` or that ``err_x_bpdn``).
    """
    h = trace.history

    def column(reference: str) -> pd.Series:
        name = f"err_{cell.trace_key(reference)}"
        if name in h.columns:
            return h[name].astype(float)
        return pd.Series(np.nan, index=h.index)

    out = pd.DataFrame({
        "iteration": h["iteration"].astype("int64"),
        "err_x_true": h["err_x_true"].astype(float),
        "err_x_bp": h["err_x_bp"].astype(float),
        "err_x_lasso": h["err_x_lasso"].astype(float),
        "err_x_bpdn": column("x_bpdn"),
        "err_own": column(cell.own_truth),
        "residual": h["residual"].astype(float),
        "objective": h["objective"].astype(float),
        "support_size": h["support_size"].astype("int64"),
    })
    expected = [c for c in HISTORY_TABLE_COLUMNS if c not in ("run", "cell_id")]
    return out[expected].reset_index(drop=True)
