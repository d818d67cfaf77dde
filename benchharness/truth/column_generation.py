"""Column generation for basis pursuit: solve on a few columns, prove optimality on all.

BP restricted to a working set W of columns, ``min ||x_W||_1 s.t. A_W x_W = y``, has
the dual ``max Re(y^* w) s.t. ||A_W^* w||_inf <= 1``. Its optimal w is dual feasible
for the whole problem exactly when

.. math::

    |a_j^* w| \\le 1 \\qquad (j \\notin W),

and then weak duality closes the gap: ``Re(y^* w) = ||x_W||_1`` is a lower bound on
every feasible x (:func:`~.bp_certificate.lower_bound`), so x (zero off W) is a BP
solution of the whole problem. One adjoint ``A^* w`` checks all n columns; the most
violating ones join W and the restricted problem is solved again (the pricing step of
Dantzig-Wolfe / delayed column generation for the LP ``min 1^T (u + v), A u - A v = y``).
W grows strictly each round, so the loop ends, at worst with all n columns.

A restricted problem can be *infeasible* (``y`` not in the range of ``A_W``; noisy
data need ``rank A_W = m``). Then ``r = y - P_{range A_W} y`` is a Farkas vector:
``A_W^* r = 0`` and ``Re(y^* r) = ||r||^2 > 0``. The columns with the largest
``|a_j^* r|`` are added; if every ``|a_j^* r|`` is at round-off, y is outside the
range of A and the whole BP is infeasible.

Each round's restricted problem is posed and solved by :mod:`.bp_restricted` (the
smaller of a range and a null-space form; CVXPY + Clarabel), in closed form when it has
one feasible point (:mod:`.bp_one_point`).

*Loose rounds.* A working set that is a guess (complex data, a given start) prices
with duals solved at ``LOOSE_TOL`` (any dual that prices the right columns in keeps the
loop exact); once no column violates, W is solved again at the truth's tolerance and
priced with that dual, and only that ends the loop. Measured on the imaging instance
(100 x 1681 complex, fig1_four): the first restricted solve took 172 interior-point
iterations (1.6 s) at 1e-10 and 22 (0.25 s) at 1e-6, pricing in about the same columns
(488 violating against 481).

*The whole problem at once* (:mod:`.bp_whole`): on a coherent dictionary every
restricted dual prices in a large share of the columns; a round that would take W past
``WHOLE_SHARE`` of n on a problem whose size allows it sends every column in, and the
next solve is the whole problem (Clarabel on BP's dual).

Nothing here is trusted: :mod:`.bp_truth` certifies the final x on the original A and
y with all columns (:mod:`.bp_certificate`), exactly as after a full-size solve.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from . import restricted
from .bp_one_point import solve_one_point
from .bp_restricted import Restricted, restrict, solve_by_cvxpy
from .bp_whole import solve_whole, whole_pays
from .compression import Block, least_norm_dual
from .refine import sign
from .restricted import Step
from .settings import TruthSettings
from .solvers import SolveOutcome

__all__ = [
    "PRICE_TOL",
    "ADD_MIN",
    "LOOSE_TOL",
    "ColumnGenerationRun",
    "BPPricing",
    "solve_restricted",
    "solve_bp",
]

#: A column outside W joins it when ``|a_j^* w| > 1 + PRICE_TOL`` (the interior-point
#: dual is accurate to about the solver tolerance; a smaller true violation leaves an x
#: the certificate then refuses, never a wrong ``certified``).
PRICE_TOL = 1e-7

#: Each round adds the ``max(ADD_MIN, |W| // 2)`` most violating columns (at most).
ADD_MIN = 16

#: Tolerance of the restricted solves of a loose round (see the module docstring).
LOOSE_TOL = 1e-6

#: Dual of a Farkas vector: ``|a_j^* r| <= _FARKAS_RTOL ||r||`` (``||A|| = 1``) on all
#: columns means r is orthogonal to the range of A.
_FARKAS_RTOL = 1e-10


def solve_restricted(
    sys: Restricted, settings: TruthSettings
) -> tuple[SolveOutcome, np.ndarray | None]:
    """The restricted BP in the form of ``sys``; (outcome on W, w): in closed form when
    it has one feasible point (:func:`.solve_one_point`), else by CVXPY + Clarabel."""
    direct = solve_one_point(sys)
    if direct is not None:
        return direct
    return solve_by_cvxpy(sys, settings)


@dataclass(eq=False)
class BPPricing:
    """BP's pricing rule for :func:`~.restricted.solve_on_working_sets`.

    Each round poses ``A_W`` (:func:`restrict`); an infeasible W grows along its Farkas
    vector, a feasible one is solved (loosely first when ``loose``) and priced by
    ``|a_j^* w| - 1 - PRICE_TOL`` with the restricted dual w (:func:`_pricing_dual`).
    Only a solve at the truth's tolerance is ``final``. A round with more columns to add
    than it may, enough to take W past ``WHOLE_SHARE`` of n, sends every column in, and
    the whole problem is solved by :func:`solve_whole` (``whole``; ``whole_after`` is the
    size of W then). What it saw is recorded in its fields (``forms``,
    ``pricing_duals``, ``tolerances`` per solve).
    """

    adjoint: Callable[[np.ndarray], np.ndarray]
    y: np.ndarray
    n: int
    settings: TruthSettings
    loose: bool = False
    forms: list[str] = field(default_factory=list)
    pricing_duals: list[str] = field(default_factory=list)
    tolerances: list[float] = field(default_factory=list)
    feasibility_rounds: int = 0
    pricing_seconds: float = 0.0
    max_violation: float = float("nan")
    whole: bool = False
    whole_after: int = -1
    whole_failure: str = ""

    def __post_init__(self) -> None:
        self.loose_settings = replace(self.settings, tol=max(self.settings.tol, LOOSE_TOL))
        self.loose = self.loose and self.loose_settings.tol > self.settings.tol
        self.confirm = not self.loose  # the next restricted solve is at the truth's tolerance

    def _adjoint(self, v: np.ndarray) -> np.ndarray:
        t0 = time.perf_counter()
        g = np.abs(self.adjoint(v))
        self.pricing_seconds += time.perf_counter() - t0
        return g

    def step(self, W: np.ndarray, AW: Block) -> Step:
        if self.whole and W.size == self.n:
            # all n > m / 2 columns: the loop holds the dense block (compression.use_gram)
            assert isinstance(AW, np.ndarray)
            return self._price(W, AW, *self._solve_whole(AW))
        sys = restrict(AW, self.y)
        if not sys.feasible:
            return self._farkas(W, sys)
        self.forms.append(sys.form)
        settings = self.settings if self.confirm else self.loose_settings
        self.tolerances.append(settings.tol)
        out, w = solve_restricted(sys, settings)
        if not out.found and not self.confirm:  # a loose solve that fails is not the last word
            self.confirm = True
            self.tolerances[-1] = self.settings.tol
            out, w = solve_restricted(sys, self.settings)
        return self._price(W, AW, out, w)

    def _price(self, W: np.ndarray, AW: Block, out: SolveOutcome,
               w: np.ndarray | None) -> Step:
        """Price the solve ``out`` of W by its dual w on all n columns."""
        if not out.found or w is None:
            return Step(out if not out.found else replace(
                out, status="failed", x=None,
                message=f"{out.message}; no dual from the restricted solve"))
        t0 = time.perf_counter()
        w, kind = _pricing_dual(AW, self.y, out.x, w)  # type: ignore[arg-type]
        self.pricing_seconds += time.perf_counter() - t0
        self.pricing_duals.append(kind)
        g = self._adjoint(w)
        self.max_violation = float(g.max()) - 1.0 if g.size else -1.0
        g[W] = 0.0
        excess = g - (1.0 + PRICE_TOL)
        final = self.confirm
        violating = int(np.count_nonzero(excess > 0))
        if violating:
            self.confirm = not self.loose
        elif not final:
            # nothing violates a loose dual: solve W again at the truth's tolerance,
            # whose dual alone may end the loop
            self.confirm = True
        msg = f"{out.message}; max |A^* w| - 1 = {self.max_violation:.1e}"
        step = Step(replace(out, dual=w, message=msg), scores=excess,
                    count=max(ADD_MIN, W.size // 2), final=final)
        # only when more columns violate than one round adds: a W that starts large
        # (complex data: a basis of the range) with a few violators stays a working set
        # (Sparco 008, 600 x 2560 complex Gaussian: 125 violators on a W of 647)
        return self._whole_if(W, violating if violating > step.count else 0, step)

    def _whole_if(self, W: np.ndarray, joining: int, step: Step) -> Step:
        """``step``, or every column at once when ``joining`` columns would take W past
        ``WHOLE_SHARE`` of n on a problem whose size allows it (:func:`.whole_pays`):
        the restricted problems would approach the whole one round after round."""
        if (joining and not self.whole
                and whole_pays(W.size + joining, self.y.size, self.n)):
            self.whole = True
            self.whole_after = int(W.size)
            return replace(step, scores=np.where(np.isin(np.arange(self.n), W), 0.0, 1.0),
                           count=self.n)
        return step

    def _solve_whole(self, A: np.ndarray) -> tuple[SolveOutcome, np.ndarray | None]:
        """The whole problem (W holds every column) by :func:`solve_whole`; should that
        fail, CVXPY + Clarabel on it as on any W."""
        self.forms.append("whole")
        self.tolerances.append(self.settings.tol)
        self.confirm = True
        out = solve_whole(A, self.y, self.settings)
        if out.found and out.dual is not None:
            return out, out.dual
        self.whole_failure = out.message
        sys = restrict(A, self.y)
        self.forms[-1] = sys.form
        return solve_restricted(sys, self.settings)

    def _farkas(self, W: np.ndarray, sys: Restricted) -> Step:
        """Grow an infeasible W along ``r = y - P y`` (``A_W^* r = 0``, ``Re(y^* r) > 0``)."""
        self.feasibility_rounds += 1
        assert sys.farkas is not None

        def message(ratio: float) -> str:
            return (f"column generation: y has a relative part {sys.residual:.2e} outside the "
                    f"range of A_W ({W.size} of {self.n} columns) and max |a_j^* r| / ||r|| "
                    f"= {ratio:.1e} off W")

        # at most half again per round, as a priced round (ADD_MIN): a large operator's
        # deficit m - rank can be far beyond what any block holds, and doubling W
        # overshoots its end (a drawn partial DCT, k = 1000: 975 of the 1000 support
        # columns in W = 2048, the next step 4096)
        count = max(ADD_MIN, min(self.y.size - sys.rank, W.size // 2))
        step = restricted.grow_along(self._adjoint_signed, sys.farkas, W, count, message,
                                     _FARKAS_RTOL)
        if step.scores is None:  # infeasible: no W reaches y
            return step
        joining = min(count, int(np.count_nonzero(step.scores > 0)))
        return self._whole_if(W, joining, step)

    def _adjoint_signed(self, v: np.ndarray) -> np.ndarray:
        t0 = time.perf_counter()
        g = self.adjoint(v)
        self.pricing_seconds += time.perf_counter() - t0
        return g


@dataclass(frozen=True, eq=False)
class ColumnGenerationRun(restricted.EndView):
    """How the BP loop ended (:class:`~.restricted.LoopEnd`) and what its rule saw.

    ``outcome.x`` has all n entries (zero off ``columns``) when the loop converged,
    ``outcome.dual`` is the last restricted dual w (m,); ``seconds`` and ``iterations``
    add up every round. ``max_violation`` is ``max_j |a_j^* w| - 1`` over all columns at
    the end (``<= PRICE_TOL`` when the loop converged; nan otherwise). ``forms`` lists
    the form of each solve, ``pricing_duals`` which dual priced it (``least_squares`` or
    ``solver``), ``tolerances`` the solver tolerance of each (the last is the truth's).
    """

    end: restricted.LoopEnd
    rule: BPPricing

    @property
    def feasibility_rounds(self) -> int:
        return self.rule.feasibility_rounds

    @property
    def max_violation(self) -> float:
        return self.rule.max_violation if self.end.converged else float("nan")

    def info(self) -> dict[str, object]:
        """The facts ``Truth.info`` records about the loop."""
        return {"working_set": int(self.columns.size), "working_set_rounds": self.rounds,
                "working_set_end": self.end.reason,
                "feasibility_rounds": self.rule.feasibility_rounds,
                "restricted_forms": list(self.rule.forms),
                "pricing_duals": list(self.rule.pricing_duals),
                "restricted_tolerances": list(self.rule.tolerances),
                "max_violation": self.max_violation,
                "pricing_seconds": self.rule.pricing_seconds,
                "whole_problem_after": self.rule.whole_after if self.rule.whole else None,
                "whole_problem_failure": self.rule.whole_failure or None}


def _pricing_dual(AW: Block, y: np.ndarray, xW: np.ndarray, w: np.ndarray
                  ) -> tuple[np.ndarray, str]:
    """The restricted dual to price with: the least-squares (Fuchs) one when it is optimal.

    Every w with ``||A_W^* w||_inf <= 1`` and ``Re(y^* w) = ||x_W||_1`` is an optimal
    restricted dual, and any of them keeps column generation exact. When ``|W| < m`` the
    solver's w is pinned to the range of ``A_W`` (the compressed rows), i.e. it must be
    orthogonal to everything else, a poor guess off W: measured on 1000 x 5000, it
    priced in 1300 columns over 10 rounds for a 40-sparse solution. The minimum-norm
    ``w_F`` with ``A_S^* w_F = sign(x_S)`` on the support S of x -- the certificate that
    proves most sparse solutions -- is used instead whenever it is optimal on W.
    """
    a = np.abs(xW)
    top = float(a.max()) if a.size else 0.0
    if top == 0.0:
        return w, "solver"
    S = np.flatnonzero(a > 1e-9 * top)
    if S.size > AW.shape[0]:
        return w, "solver"
    wf, g = least_norm_dual(AW, S, sign(xW[S]))
    l1 = float(a.sum())
    g = np.abs(g)
    if float(g.max()) <= 1.0 + PRICE_TOL and abs(float(np.vdot(y, wf).real) - l1) <= 1e-9 * l1:
        return wf, "least_squares"
    return w, "solver"


def solve_bp(
    column: Callable[[np.ndarray], np.ndarray],
    adjoint: Callable[[np.ndarray], np.ndarray],
    y: np.ndarray,
    n: int,
    settings: TruthSettings,
    *,
    initial: np.ndarray,
    max_rounds: int = restricted.MAX_ROUNDS,
    loose: bool = False,
) -> ColumnGenerationRun:
    """BP on all n columns by column generation from the working set ``initial``.

    Parameters
    ----------
    column : callable
        ``column(idx)`` returns the dense block ``A[:, idx]`` (m x len(idx)) of the data
        the solvers see (scaled).
    adjoint : callable
        ``adjoint(w)`` returns ``A^* w`` (n,) for the same data: the pricing product.
    y : ndarray (m,)
        The data, same scaling.
    initial : ndarray of int
        The first working set (any columns, possibly infeasible or missing part of the
        solution: the loop repairs both).
    loose : bool
        Price with restricted solves at ``LOOSE_TOL`` until no column violates, then
        confirm at ``settings.tol`` (for a guessed W; a W expected to be final, such as
        a homotopy's support, is better solved at ``settings.tol`` at once).

    A failed restricted solve (timeout, numerical failure) ends the loop with its status;
    a y outside the range of A gives status ``infeasible``.
    """
    rule = BPPricing(adjoint, y, n, settings, loose=loose)
    end = restricted.solve_on_working_sets(
        rule, column, y.size, n, initial, dtype=np.result_type(y, float),
        max_rounds=max_rounds, what="column generation")
    return ColumnGenerationRun(end, rule)
