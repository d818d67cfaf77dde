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

The restricted problems see A_W through one row compression (:mod:`.compression`,
:func:`compress_rows`): for ``|W| < m`` the problem posed on ``R`` and ``Q^* y`` of
``A_W = Q R``, which changes ``||A_W x - y||^2`` by the constant ``||y - Q Q^* y||^2``
only. R comes from a thin QR of the dense block, or -- where the operator states its
Gram matrix in closed form (the partial DCT) and the block would be large -- from a
Cholesky factor of ``A_W^* A_W``, the loop then holding a :class:`~.compression.GramBlock`
(|W|^2 entries) instead of the m x |W| block. That residual is kept: it is BP's Farkas
vector (y outside the range of A_W) and BPDN's floor (no x on W fits y better). Every
rule then checks its answer with the full operator (the pricing adjoint of ``y - A x``
or of w).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Protocol

import numpy as np

from .compression import (
    Block,
    Columns,
    Rows,
    block_of,
    compress_rows,
    grow_block,
    range_rows,
    use_gram,
)
from .settings import MAX_BLOCK_ENTRIES, MAX_GRAM_ENTRIES
from .solvers import SolveOutcome, cvxpy_

__all__ = ["INITIAL_SIZE", "MAX_ENTRIES", "MAX_GRAM", "MAX_ROUNDS", "END_REASONS", "Rows",
           "Columns", "compress_rows", "range_rows", "Step", "PricingRule", "LoopEnd",
           "EndView", "solve_on_working_sets", "grow_along", "top_columns"]

#: Size of a first working set that is a guess: the columns most correlated with y.
INITIAL_SIZE = 64

#: Largest working set, in entries of the dense block ``A_W`` (m x |W|). Beyond, the
#: loop stops (reason ``too_large``) and says so: an operator with m = 10^5 rows and
#: noisy data would need |W| >= m, 10^10 entries.
MAX_ENTRIES = MAX_BLOCK_ENTRIES

#: Largest working set on the Gram path, in entries of ``A_W^* A_W`` (|W|^2).
MAX_GRAM = MAX_GRAM_ENTRIES

#: Rounds before the loop gives up (reason ``max_rounds``).
MAX_ROUNDS = 60

#: How a loop can end: the rule found nothing to add on a final W (``converged``), the
#: restricted solve (or the rule) gave no solution (``solver``, the outcome's status says
#: which), W would outgrow ``MAX_ENTRIES`` or ``MAX_GRAM`` (``too_large``), or
#: ``MAX_ROUNDS`` were spent.
END_REASONS = ("converged", "solver", "too_large", "max_rounds")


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

    def step(self, W: np.ndarray, AW: Block) -> Step: ...


@dataclass(frozen=True, eq=False)
class LoopEnd:
    """How the loop ended (``reason``, one of ``END_REASONS``) and with what.

    ``outcome.x`` has all n entries (zero off ``columns``) when the loop converged and
    is None otherwise; ``outcome.seconds``, ``setup_seconds`` and ``iterations`` add up
    every round (pricing and compression included in the seconds). ``block`` is
    ``A_W`` as the loop held it (columns in the order of ``columns``): the dense block
    or a :class:`~.compression.GramBlock`.
    """

    outcome: SolveOutcome
    columns: np.ndarray
    rounds: int
    reason: str
    block: Block = field(repr=False, default_factory=lambda: np.zeros((0, 0)))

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
    # sorting the positive scores only: at n = 10^6 a sort of all n took 0.3 s a round
    positive = np.flatnonzero(scores > 0)
    return positive[np.argsort(-scores[positive], kind="stable")[:count]]


def _too_large(column: object, m: int, k: int, new: int) -> str | None:
    """Why a working set of ``k + new`` columns is refused (None: it is not)."""
    size = k + new
    if use_gram(column, m, size):
        if size * size <= MAX_GRAM:
            return None
        return (f"the Gram matrix of the working set would grow past {MAX_GRAM:.2g} entries "
                f"(|W| = {k} + {new}, m = {m}); no restricted solve is attempted at that size")
    if m * size <= MAX_ENTRIES:
        return None
    return (f"the working set would grow past {MAX_ENTRIES:.0e} entries (m = {m}, |W| = "
            f"{k} + {new}); no dense restricted solve is attempted at that size")


def solve_on_working_sets(
    rule: PricingRule,
    column: Columns | Callable[[np.ndarray], np.ndarray],
    m: int,
    n: int,
    initial: np.ndarray,
    *,
    block: Block | None = None,
    dtype: np.dtype | type = np.float64,
    max_rounds: int = MAX_ROUNDS,
    what: str = "working set",
) -> LoopEnd:
    """Grow W from ``initial`` until ``rule`` prices nothing in on a final W.

    ``column(idx)`` gives the dense block ``A[:, idx]`` of the data the rule solves
    (scaled as it sees them); a :class:`~.compression.Columns` also tells whether the
    operator has a closed-form Gram, and then large working sets are held as
    :class:`~.compression.GramBlock` (:func:`~.compression.grow_block`). ``block`` is
    the block of ``initial`` when already at hand (a loop that continues from
    another's W), with ``initial`` then taken as it is. ``what`` names the loop in
    messages.
    """
    W, AW = _first_working_set(column, m, n, initial, block, dtype)
    tally = _Tally()
    while True:
        tally.rounds += 1
        t0 = time.perf_counter()
        step = rule.step(W, AW)
        tally.add(step.outcome, time.perf_counter() - t0)
        new = _joining(step, W)
        stop = _stop(step, new, W, tally.rounds, column, m, n, max_rounds, what)
        if stop is not None:
            return _loop_end(step.outcome, stop, W, AW, tally, n, dtype)
        if new.size:
            t0 = time.perf_counter()
            AW = grow_block(column, AW, W, new)
            W = np.concatenate([W, new])
            tally.seconds += time.perf_counter() - t0


def _first_working_set(column: Columns | Callable[[np.ndarray], np.ndarray], m: int, n: int,
                       initial: np.ndarray, block: Block | None, dtype: np.dtype | type
                       ) -> tuple[np.ndarray, Block]:
    """W and A_W to start from: ``initial`` as given with its ``block``, else its distinct
    columns within 0..n-1 and their block."""
    if block is not None:
        return np.asarray(initial, dtype=np.int64), block
    W = np.unique(np.asarray(initial, dtype=np.int64))
    W = W[(W >= 0) & (W < n)]
    return W, block_of(column, W, m, dtype)


@dataclass
class _Tally:
    """What the rounds add up to in the loop's end: the seconds (pricing and compression
    included), the restricted solves' setup seconds and iterations, the rounds."""

    seconds: float = 0.0
    setup_seconds: float = 0.0
    iterations: int = 0
    rounds: int = 0

    def add(self, out: SolveOutcome, seconds: float) -> None:
        """Count one round's step that took ``seconds`` and solved to ``out``."""
        self.seconds += seconds
        # an outcome that measured none says NaN (setup) or -1 (iterations): it adds nothing
        if np.isfinite(out.setup_seconds):
            self.setup_seconds += max(out.setup_seconds, 0.0)
        self.iterations += max(out.iterations, 0)


def _joining(step: Step, W: np.ndarray) -> np.ndarray:
    """The columns the step lets join W: its best-scoring ones off W, at most ``count``."""
    if step.scores is None:
        return np.zeros(0, dtype=np.int64)
    scores = np.asarray(step.scores, dtype=float).copy()
    scores[W] = 0.0
    return top_columns(scores, step.count)


@dataclass(frozen=True)
class _Stop:
    """Why the loop ends (one of ``END_REASONS``) and the end's message."""

    reason: str
    message: str


def _stop(step: Step, new: np.ndarray, W: np.ndarray, rounds: int,
          column: Columns | Callable[[np.ndarray], np.ndarray], m: int, n: int,
          max_rounds: int, what: str) -> _Stop | None:
    """Whether the loop ends after this round's ``step`` (``new`` the columns that would
    join W), the reasons in the order they are checked; None: it goes on."""
    out = step.outcome
    # the size reached, so that a timeout at scale says where it stopped
    reached = f"{what}: {W.size} of {n} columns, {rounds} round(s)"
    if not out.found and new.size == 0:
        return _Stop("solver", f"{out.message}; {reached}")
    if out.found and new.size == 0 and step.final:
        return _Stop("converged", f"{out.message}; {reached}")
    if rounds >= max_rounds:
        return _Stop("max_rounds", f"{what}: stopped after {rounds} rounds "
                     + ("with violated columns left" if new.size else
                        "before a final restricted solve"))
    size = _too_large(column, m, W.size, new.size)
    if size is not None:
        return _Stop("too_large", f"{what}: {size}")
    return None


def _loop_end(out: SolveOutcome, stop: _Stop, W: np.ndarray, AW: Block, tally: _Tally,
              n: int, dtype: np.dtype | type) -> LoopEnd:
    """The :class:`LoopEnd` of a loop stopped after the round that solved to ``out``: x on
    all n columns when it converged, the status of its last solve when that solve (not
    the loop's limits) decided, the tally's totals."""
    x = None
    if stop.reason == "converged":
        assert out.x is not None
        x = np.zeros(n, dtype=np.result_type(dtype, out.x))
        x[W] = out.x
    status = out.status if stop.reason in ("converged", "solver") else "failed"
    if status in ("optimal", "inaccurate") and x is None:
        status = "failed"
    end = replace(out, status=status, x=x, seconds=tally.seconds,
                  setup_seconds=tally.setup_seconds, iterations=tally.iterations,
                  message=stop.message)
    if not out.solver:
        end = replace(end, solver=cvxpy_.NAME, version=cvxpy_.version())
    return LoopEnd(end, W, tally.rounds, stop.reason, AW)
