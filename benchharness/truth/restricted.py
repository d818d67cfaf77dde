"""The one restricted-solve loop of BP, LASSO and BPDN: solve on a few columns, price all n.

Each truth solves its problem restricted to a working set W of columns (zero
elsewhere) and then asks one adjoint over all n columns whether that restricted
solution is a solution of the whole problem. The question differs per problem -- the
*pricing rule* -- the loop does not:

* BP (:mod:`.column_generation`): the restricted dual w must satisfy
  ``|a_j^* w| <= 1`` off W (weak duality then closes the gap);
* LASSO (:mod:`.working_set`): the KKT condition ``|a_j^*(y - A x)| <= tau`` off W;
* BPDN (:mod:`.bpdn_truth`): the same KKT condition at ``tau = ||A_W^* r||_inf``, the
  tau at which the restricted BPDN solution solves the restricted LASSO.

A rule answers one :meth:`PricingRule.step` per round with a :class:`Step`: the
restricted outcome, a score per column (columns scoring above 0 may join, the highest
first, at most ``count``) and whether the W just solved may end the loop (``final``:
BP's loose rounds say no until a solve at the truth's tolerance). The loop grows W
until nothing scores, and records in one :class:`LoopEnd` how it ended (``END_REASONS``).
W grows strictly, so the loop ends, at worst with all n columns.

The restricted problems see A_W through one row compression, :func:`compress_rows`:
for ``|W| < m`` a thin QR ``A_W = Q R`` (an SVD when R is singular) and the problem
posed on ``R`` and ``Q^* y``, which changes ``||A_W x - y||^2`` by the constant
``||y - Q Q^* y||^2`` only. That residual is kept: it is BP's Farkas vector (y outside
the range of A_W) and BPDN's floor (no x on W fits y better). Every rule then checks
its answer with the full operator (the pricing adjoint of ``y - A x`` or of w).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Protocol

import numpy as np

from ..linalg import RANK_RTOL, rcond_triangular
from .settings import MAX_BLOCK_ENTRIES
from .solvers import SolveOutcome, cvxpy_

__all__ = ["INITIAL_SIZE", "MAX_ENTRIES", "MAX_ROUNDS", "END_REASONS", "Rows", "compress_rows",
           "range_rows", "Step", "PricingRule", "LoopEnd", "EndView", "solve_on_working_sets",
           "grow_along", "top_columns"]

#: Size of a first working set that is a guess: the columns most correlated with y.
INITIAL_SIZE = 64

#: Largest working set, in entries of the dense block ``A_W`` (m x |W|). Beyond, the
#: loop stops (reason ``too_large``) and says so: an operator with m = 10^5 rows and
#: noisy data would need |W| >= m, 10^10 entries.
MAX_ENTRIES = MAX_BLOCK_ENTRIES

#: Rounds before the loop gives up (reason ``max_rounds``).
MAX_ROUNDS = 60

#: How a loop can end: the rule found nothing to add on a final W (``converged``), the
#: restricted solve (or the rule) gave no solution (``solver``, the outcome's status says
#: which), W would outgrow ``MAX_ENTRIES`` (``too_large``), or ``MAX_ROUNDS`` were spent.
END_REASONS = ("converged", "solver", "too_large", "max_rounds")

#: Reciprocal condition number below which R of the thin QR counts as singular.
_RCOND = 1e-10


@dataclass(frozen=True, eq=False)
class Rows:
    """``A_W`` and y with rows compressed: ``||A_W x - y||^2 = ||B x - c||^2 + ||residual||^2``.

    ``basis`` (m x rank) maps back (``A_W x = basis B x``); None when nothing was
    compressed (``|W| >= m``: B is ``A_W``, c is y, and ``residual`` is 0).
    """

    B: np.ndarray
    c: np.ndarray
    basis: np.ndarray | None
    rank: int
    residual: np.ndarray

    def residual_norm(self, y: np.ndarray) -> float:
        """``||y - P y|| / ||y||``: the part of y outside the range of A_W."""
        ny = max(float(np.linalg.norm(y)), np.finfo(float).tiny)
        return float(np.linalg.norm(self.residual)) / ny


def compress_rows(AW: np.ndarray, y: np.ndarray) -> Rows:
    """The row compression of ``A_W`` (m x k): thin QR for k < m, SVD if R is singular.

    A restricted solve at m = 10^5 rows would carry a residual variable of 10^5 entries
    (and took longer than the solution needs columns); on ``R`` it has k.
    """
    m, k = AW.shape
    if k >= m:
        return Rows(B=AW, c=y, basis=None, rank=m, residual=np.zeros_like(y))
    if k > 0:
        Q, R = np.linalg.qr(AW, mode="reduced")
        if rcond_triangular(R) > _RCOND:
            c = Q.conj().T @ y
            return Rows(B=R, c=c, basis=Q, rank=k, residual=y - Q @ c)
    return range_rows(AW, y)


def range_rows(AW: np.ndarray, y: np.ndarray) -> Rows:
    """The rows compressed to the numerical range of ``A_W`` (SVD, rank at ``RANK_RTOL``):
    for a rank-deficient block, whose equations ``A_W x = y`` are dependent."""
    m, k = AW.shape
    if k == 0:
        basis = np.zeros((m, 0), dtype=np.result_type(AW, y))
        return Rows(B=AW[:0], c=basis.conj().T @ y, basis=basis, rank=0, residual=y.copy())
    U, s, Vh = np.linalg.svd(AW, full_matrices=False)
    r = int(np.count_nonzero(s > RANK_RTOL * s[0])) if s[0] > 0 else 0
    basis = U[:, :r]
    c = basis.conj().T @ y
    return Rows(B=s[:r, None] * Vh[:r], c=c, basis=basis, rank=r, residual=y - basis @ c)


@dataclass(frozen=True, eq=False)
class Step:
    """One round's answer of a pricing rule.

    ``outcome.x`` is on W, ``outcome.dual`` whatever the rule wants recorded (BP's w).
    ``scores`` (n,) ranks the columns off W that may join (those above 0), also when
    nothing was found on W (BP grows an infeasible W along a Farkas vector); nothing
    found and nothing to add ends the loop (reason ``solver``). ``final`` says whether
    a solution on this W may end the loop when no column joins.
    """

    outcome: SolveOutcome
    scores: np.ndarray | None = None
    count: int = 0
    final: bool = True


class PricingRule(Protocol):
    """What one problem (BP, LASSO at tau, BPDN at sigma) tells the loop each round."""

    def step(self, W: np.ndarray, AW: np.ndarray) -> Step: ...


@dataclass(frozen=True, eq=False)
class LoopEnd:
    """How the loop ended (``reason``, one of ``END_REASONS``) and with what.

    ``outcome.x`` has all n entries (zero off ``columns``) when the loop converged and
    is None otherwise; ``outcome.seconds``, ``setup_seconds`` and ``iterations`` add up
    every round (pricing and compression included in the seconds). ``block`` is
    ``A_W`` as the loop held it (columns in the order of ``columns``).
    """

    outcome: SolveOutcome
    columns: np.ndarray
    rounds: int
    reason: str
    block: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((0, 0)))

    @property
    def converged(self) -> bool:
        return self.reason == "converged"


class EndView:
    """What a truth reads of its loop's :class:`LoopEnd` (``self.end``), by name."""

    end: LoopEnd

    @property
    def outcome(self) -> SolveOutcome:
        return self.end.outcome

    @property
    def columns(self) -> np.ndarray:
        return self.end.columns

    @property
    def rounds(self) -> int:
        return self.end.rounds


def grow_along(adjoint: Callable[[np.ndarray], np.ndarray], r: np.ndarray, W: np.ndarray,
               count: int, message: Callable[[float], str], farkas_rtol: float) -> Step:
    """The step of a W that cannot reach y: grow along the residual ``r`` (orthogonal to
    the range of A_W), the columns with the largest ``|a_j^* r|`` first; when those are
    all below ``farkas_rtol ||r||``, r is orthogonal to all of A and no W ever reaches y
    (``infeasible``). ``message(ratio)`` words it, ratio ``max |a_j^* r| / ||r||`` off W."""
    v = np.abs(adjoint(r))
    v[W] = 0.0
    top = float(v.max()) if v.size else 0.0
    r_norm = max(float(np.linalg.norm(r)), np.finfo(float).tiny)
    msg = message(top / r_norm)
    found = SolveOutcome(solver=cvxpy_.NAME, version=cvxpy_.version(), status="failed",
                         message=msg)
    if top <= farkas_rtol * r_norm:
        return Step(replace(found, status="infeasible"))
    return Step(found, scores=v, count=count)


def top_columns(scores: np.ndarray, count: int) -> np.ndarray:
    """The (at most) ``count`` columns with the largest positive scores, best first."""
    order = np.argsort(-scores, kind="stable")[:count]
    return order[scores[order] > 0]


def solve_on_working_sets(
    rule: PricingRule,
    column: Callable[[np.ndarray], np.ndarray],
    m: int,
    n: int,
    initial: np.ndarray,
    *,
    block: np.ndarray | None = None,
    dtype: np.dtype | type = np.float64,
    max_rounds: int = MAX_ROUNDS,
    what: str = "working set",
) -> LoopEnd:
    """Grow W from ``initial`` until ``rule`` prices nothing in on a final W.

    ``column(idx)`` gives the dense block ``A[:, idx]`` of the data the rule solves
    (scaled as it sees them); ``block`` is ``column(initial)`` when already at hand (a
    loop that continues from another's W), with ``initial`` then taken as it is.
    ``what`` names the loop in messages.
    """
    if block is not None:
        W, AW = np.asarray(initial, dtype=np.int64), block
    else:
        W = np.unique(np.asarray(initial, dtype=np.int64))
        W = W[(W >= 0) & (W < n)]
        AW = column(W) if W.size else np.zeros((m, 0), dtype=dtype)
    spent = setup = 0.0
    iters = rounds = 0
    while True:
        rounds += 1
        t0 = time.perf_counter()
        step = rule.step(W, AW)
        spent += time.perf_counter() - t0
        out = step.outcome
        setup += max(out.setup_seconds, 0.0) if np.isfinite(out.setup_seconds) else 0.0
        iters += max(out.iterations, 0)
        new = np.zeros(0, dtype=np.int64)
        if step.scores is not None:
            scores = np.asarray(step.scores, dtype=float).copy()
            scores[W] = 0.0
            new = top_columns(scores, step.count)
        if not out.found and new.size == 0:
            reason, msg = "solver", out.message
        elif out.found and new.size == 0 and step.final:
            reason = "converged"
            msg = f"{out.message}; {what}: {W.size} of {n} columns, {rounds} round(s)"
        elif rounds >= max_rounds:
            reason = "max_rounds"
            msg = (f"{what}: stopped after {rounds} rounds "
                   + ("with violated columns left" if new.size else
                      "before a final restricted solve"))
        elif m * (W.size + new.size) > MAX_ENTRIES:
            reason = "too_large"
            msg = (f"{what}: the working set would grow past {MAX_ENTRIES:.0e} entries "
                   f"(m = {m}, |W| = {W.size} + {new.size}); no dense restricted solve is "
                   "attempted at that size")
        else:
            if new.size:
                t0 = time.perf_counter()
                W = np.concatenate([W, new])
                AW = np.hstack([AW, column(new)])
                spent += time.perf_counter() - t0
            continue
        x = None
        if reason == "converged":
            assert out.x is not None
            x = np.zeros(n, dtype=np.result_type(dtype, out.x))
            x[W] = out.x
        status = out.status if reason in ("converged", "solver") else "failed"
        if status in ("optimal", "inaccurate") and x is None:
            status = "failed"
        end = replace(out, status=status, x=x, seconds=spent, setup_seconds=setup,
                      iterations=iters, message=msg)
        if not out.solver:
            end = replace(end, solver=cvxpy_.NAME, version=cvxpy_.version())
        return LoopEnd(end, W, rounds, reason, AW)
