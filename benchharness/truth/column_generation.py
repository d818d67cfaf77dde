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

The restricted solve (CVXPY + Clarabel, as the full-size primary) uses the smaller of
two equivalent forms, so that the dense block Clarabel factorizes has
``min(r, d)`` rows, ``r = rank A_W`` and ``d = |W| - r``:

* *range form* (``d >= r``, or ``A_W`` rank-deficient): the rows compressed to the
  range of ``A_W``, ``min ||x||_1 s.t. B x = c`` with ``B = U^* A_W`` (r x |W|),
  ``c = U^* y``; the dual maps back as ``w = U w'``.
* *null-space form* (``A_W`` of full row rank and ``d < r``: noisy data, whose BP
  solution has about m nonzeros): with ``A_W^* = Q_1 R_1`` (QR), ``N = Q_2`` a basis
  of the null space and ``x_p = Q_1 R_1^{-*} y``, ``min ||x||_1 s.t. x - N z = x_p``.
  Its multiplier g is a subgradient of ``||x||_1`` with ``N^* g = 0``, i.e.
  ``g = A_W^* w`` with ``w = R_1^{-1} Q_1^* g``. On the 1000 x 5000 noisy Gaussian
  (``|W| ~ 1080``, d ~ 80) this replaces a 1000-row dense block by an 80-column one.

*Loose rounds.* A working set that is a guess (complex data, a given start) prices
with duals solved at ``LOOSE_TOL`` (any dual that prices the right columns in keeps the
loop exact); once no column violates, W is solved again at the truth's tolerance and
priced with that dual, and only that ends the loop. Measured on the imaging instance
(100 x 1681 complex, fig1_four): the first restricted solve took 172 interior-point
iterations (1.6 s) at 1e-10 and 22 (0.25 s) at 1e-6, pricing in about the same columns
(488 violating against 481).

Nothing here is trusted: :mod:`.bp_truth` certifies the final x on the original A and
y with all columns (:mod:`.bp_certificate`), exactly as after a full-size solve.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import cvxpy as cp
import numpy as np
import scipy.linalg as sla

from ..linalg import rcond_triangular
from ..problem import FEASIBILITY_RTOL, RANK_RTOL
from .bp_certificate import least_squares_dual
from .refine import sign
from .settings import MAX_BLOCK_ENTRIES, TruthSettings
from .solvers import SolveOutcome, cvxpy_

__all__ = [
    "PRICE_TOL",
    "ADD_MIN",
    "MAX_ROUNDS",
    "MAX_ENTRIES",
    "LOOSE_TOL",
    "ColumnGenerationRun",
    "Restricted",
    "restrict",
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

#: Rounds before the loop gives up (status ``failed``): W then has grown at least
#: ``ADD_MIN * MAX_ROUNDS`` columns, far beyond what a sparse solution needs.
MAX_ROUNDS = 60

#: Largest working set, in entries of the dense block ``A_W`` (m x |W|). Beyond, the
#: loop stops with status ``failed`` and says so (an operator with m = 10^5 rows and
#: noisy data would need |W| >= m: 10^10 entries).
MAX_ENTRIES = MAX_BLOCK_ENTRIES

#: Reciprocal condition number below which a triangular factor counts as singular.
_RCOND = 1e-10

#: Dual of a Farkas vector: ``|a_j^* r| <= _FARKAS_RTOL ||r||`` (``||A|| = 1``) on all
#: columns means r is orthogonal to the range of A.
_FARKAS_RTOL = 1e-10


@dataclass(frozen=True, eq=False)
class Restricted:
    """``A_W`` factored for one restricted solve (see the module docstring).

    ``form`` is ``"range"`` (``B``, ``c``, ``basis``: ``w = basis w'``, None for the
    identity) or ``"null"`` (``N``, ``x_p``, ``Q1``, ``R1``: ``w = R1^{-1} Q1^* g``).
    ``residual`` is ``||y - P y|| / ||y||`` with P the projector on the range of
    ``A_W``; ``farkas`` the vector ``y - P y`` when that exceeds ``FEASIBILITY_RTOL``.
    """

    form: str
    rank: int
    residual: float
    farkas: np.ndarray | None = None
    B: np.ndarray | None = None
    c: np.ndarray | None = None
    basis: np.ndarray | None = None
    N: np.ndarray | None = None
    x_p: np.ndarray | None = None
    Q1: np.ndarray | None = None
    R1: np.ndarray | None = None

    @property
    def feasible(self) -> bool:
        return self.farkas is None

    def dual(self, multiplier: np.ndarray) -> np.ndarray:
        """The restricted dual w (m,) from the solver's multiplier of this form."""
        if self.form == "null":
            assert self.Q1 is not None and self.R1 is not None
            return np.asarray(sla.solve_triangular(self.R1, self.Q1.conj().T @ multiplier))
        return multiplier if self.basis is None else self.basis @ multiplier


def _range_form(AW: np.ndarray, y: np.ndarray, basis: np.ndarray | None, B: np.ndarray,
                rank: int) -> Restricted:
    ny = max(float(np.linalg.norm(y)), np.finfo(float).tiny)
    c = y if basis is None else basis.conj().T @ y
    res = y - (y if basis is None else basis @ c)
    rel = float(np.linalg.norm(res)) / ny
    farkas = res if rel > FEASIBILITY_RTOL else None
    return Restricted(form="range", rank=rank, residual=rel, farkas=farkas, B=B, c=c,
                      basis=basis)


def restrict(AW: np.ndarray, y: np.ndarray) -> Restricted:
    """Factor ``A_W`` (m x k) for the restricted BP: QR when well conditioned, else SVD."""
    m, k = AW.shape
    if k >= m:
        Q, R = np.linalg.qr(AW.conj().T, mode="complete")
        R1 = R[:m]
        if rcond_triangular(R1) > _RCOND:
            d = k - m
            if d < m:
                Q1 = Q[:, :m]
                x_p = Q1 @ sla.solve_triangular(R1, y, trans="C")
                return Restricted(form="null", rank=m, residual=0.0, N=Q[:, m:], x_p=x_p,
                                  Q1=Q1, R1=R1)
            return _range_form(AW, y, None, AW, m)
    elif k > 0:
        Q1, R1 = np.linalg.qr(AW, mode="reduced")
        if rcond_triangular(R1) > _RCOND:
            return _range_form(AW, y, Q1, R1, k)
    if k == 0:
        return _range_form(AW, y, np.zeros((m, 0), dtype=AW.dtype), AW[:0], 0)
    U, s, Vh = np.linalg.svd(AW, full_matrices=False)
    r = int(np.count_nonzero(s > RANK_RTOL * s[0])) if s.size and s[0] > 0 else 0
    basis = U[:, :r]
    return _range_form(AW, y, basis, s[:r, None] * Vh[:r], r)


def solve_restricted(
    sys: Restricted, settings: TruthSettings
) -> tuple[SolveOutcome, np.ndarray | None]:
    """CVXPY + Clarabel on the restricted BP in the form of ``sys``; (outcome on W, w)."""
    t0 = time.perf_counter()
    if sys.form == "null":
        assert sys.N is not None and sys.x_p is not None
        k, d = sys.N.shape
        cplx = bool(np.iscomplexobj(sys.N) or np.iscomplexobj(sys.x_p))
        x = cp.Variable(k, complex=cplx)
        z = cp.Variable(d, complex=cplx)
        eq = x - sys.N @ z == sys.x_p
    else:
        assert sys.B is not None and sys.c is not None
        k = sys.B.shape[1]
        cplx = bool(np.iscomplexobj(sys.B) or np.iscomplexobj(sys.c))
        x = cp.Variable(k, complex=cplx)
        eq = sys.B @ x == sys.c
    prob = cp.Problem(cp.Minimize(cp.norm1(x)), [eq])
    build = time.perf_counter() - t0
    run = cvxpy_.run(prob, settings)
    found = run.status in ("optimal", "inaccurate") and x.value is not None
    w = None
    if found and eq.dual_value is not None:
        # CVXPY's multiplier has the opposite sign of w (A^* w in d||x||_1).
        w = sys.dual(-np.asarray(eq.dual_value).ravel())
    out = SolveOutcome(
        solver=cvxpy_.NAME, version=cvxpy_.version(), status=run.status,
        x=np.asarray(x.value).ravel() if found else None, dual=w,
        seconds=time.perf_counter() - t0, setup_seconds=build + run.compile_seconds,
        iterations=run.iterations, message=run.message,
    )
    return out, w


@dataclass(frozen=True, eq=False)
class ColumnGenerationRun:
    """The primary's outcome on the whole column space and how it was reached.

    ``outcome.x`` has all n entries (zero off ``columns``), ``outcome.dual`` is the last
    restricted dual w (m,); ``seconds`` and ``iterations`` add up every round.
    ``max_violation`` is ``max_j |a_j^* w| - 1`` over all columns at the end
    (``<= PRICE_TOL`` when the loop converged). ``forms`` lists the form of each round,
    ``pricing_duals`` which dual priced it (``least_squares`` or ``solver``),
    ``tolerances`` the solver tolerance of each round (the last is the truth's).
    """

    outcome: SolveOutcome
    columns: np.ndarray
    rounds: int
    max_violation: float
    forms: tuple[str, ...]
    feasibility_rounds: int
    pricing_seconds: float
    pricing_duals: tuple[str, ...] = ()
    tolerances: tuple[float, ...] = ()


def _pricing_dual(AW: np.ndarray, y: np.ndarray, xW: np.ndarray, w: np.ndarray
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
    wf = least_squares_dual(AW[:, S], sign(xW[S]))
    l1 = float(a.sum())
    g = np.abs(wf.conj() @ AW)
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
    max_rounds: int = MAX_ROUNDS,
    loose: bool = False,
) -> ColumnGenerationRun:
    """BP on all n columns by column generation from the working set ``initial``.

    Parameters
    ----------
    column : callable
        ``column(idx)`` returns the dense block ``A[:, idx]`` (m x len(idx)) of the data
        the solvers see (scaled, possibly row-compressed).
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
    W = np.unique(np.asarray(initial, dtype=np.int64))
    W = W[(W >= 0) & (W < n)]
    AW = column(W) if W.size else np.zeros((y.size, 0), dtype=np.result_type(y, float))
    spent = setup = pricing = 0.0
    iters, rounds, feas_rounds = 0, 0, 0
    forms: list[str] = []
    duals: list[str] = []
    tols: list[float] = []
    loose_settings = replace(settings, tol=max(settings.tol, LOOSE_TOL))
    loose = loose and loose_settings.tol > settings.tol
    confirm = not loose  # the next restricted solve is at the truth's tolerance
    dtype = np.result_type(AW, y, float)
    last: SolveOutcome | None = None

    def grow(scores: np.ndarray, count: int) -> bool:
        """Add the ``count`` best-scoring columns; False when W would exceed MAX_ENTRIES."""
        nonlocal W, AW
        order = np.argsort(-scores, kind="stable")[:count]
        new = order[scores[order] > 0]
        if y.size * (W.size + new.size) > MAX_ENTRIES:
            return False
        W = np.concatenate([W, new])
        AW = np.hstack([AW, column(new)])
        return True

    def too_large(count: int) -> ColumnGenerationRun:
        msg = (f"column generation: the working set would grow past {MAX_ENTRIES:.0e} "
               f"entries (m = {y.size}, |W| = {W.size} + {count}); no dense restricted "
               "solve is attempted at that size")
        out = SolveOutcome(solver=cvxpy_.NAME, version=cvxpy_.version(), status="failed",
                           seconds=spent, setup_seconds=setup, iterations=iters, message=msg)
        return ColumnGenerationRun(out, W, rounds, float("nan"), tuple(forms), feas_rounds,
                                   pricing, tuple(duals), tuple(tols))

    while True:
        rounds += 1
        t0 = time.perf_counter()
        sys = restrict(AW, y)
        spent += time.perf_counter() - t0
        if not sys.feasible:
            feas_rounds += 1
            t0 = time.perf_counter()
            r = sys.farkas
            assert r is not None
            v = np.abs(adjoint(r))
            v[W] = 0.0
            pricing += time.perf_counter() - t0
            spent += time.perf_counter() - t0
            top = float(v.max()) if v.size else 0.0
            if top <= _FARKAS_RTOL * float(np.linalg.norm(r)) or W.size >= n \
                    or rounds >= max_rounds:
                status = "infeasible" if top <= _FARKAS_RTOL * float(np.linalg.norm(r)) \
                    else "failed"
                msg = (f"column generation: y has a relative part {sys.residual:.2e} outside "
                       f"the range of A_W ({W.size} of {n} columns) and max |a_j^* r| / ||r|| "
                       f"= {top / float(np.linalg.norm(r)):.1e} off W")
                out = SolveOutcome(solver=cvxpy_.NAME, version=cvxpy_.version(),
                                   status=status, seconds=spent, setup_seconds=setup,
                                   iterations=iters, message=msg)
                return ColumnGenerationRun(out, W, rounds, float("nan"), tuple(forms),
                                           feas_rounds, pricing, tuple(duals), tuple(tols))
            # at most doubling W per round: a large operator's deficit m - rank can be
            # far beyond what any dense block holds
            count = max(ADD_MIN, min(y.size - sys.rank, W.size))
            if not grow(v, count):
                return too_large(count)
            continue
        forms.append(sys.form)
        round_settings = settings if confirm else loose_settings
        tols.append(round_settings.tol)
        out, w = solve_restricted(sys, round_settings)
        if not out.found and not confirm:  # a loose solve that fails is not the last word
            spent += out.seconds
            confirm = True
            tols[-1] = settings.tol
            out, w = solve_restricted(sys, settings)
        spent += out.seconds
        setup += out.setup_seconds
        iters += max(out.iterations, 0)
        last = out
        if not out.found or w is None:
            failed = out if not out.found else SolveOutcome(
                solver=out.solver, version=out.version, status="failed",
                message=f"{out.message}; no dual from the restricted solve")
            return ColumnGenerationRun(
                SolveOutcome(solver=failed.solver, version=failed.version,
                             status=failed.status, seconds=spent, setup_seconds=setup,
                             iterations=iters, message=failed.message),
                W, rounds, float("nan"), tuple(forms), feas_rounds, pricing, tuple(duals),
                tuple(tols))
        t0 = time.perf_counter()
        w, kind = _pricing_dual(AW, y, out.x, w)  # type: ignore[arg-type]
        duals.append(kind)
        g = np.abs(adjoint(w))
        max_viol = float(g.max()) - 1.0 if g.size else -1.0
        g[W] = 0.0
        excess = g - (1.0 + PRICE_TOL)
        pricing += time.perf_counter() - t0
        spent += time.perf_counter() - t0
        if not confirm and not np.any(excess > 0) and rounds < max_rounds:
            # nothing violates a loose dual: solve W again at the truth's tolerance,
            # whose dual alone may end the loop
            confirm = True
            continue
        if not np.any(excess > 0) or W.size >= n or rounds >= max_rounds:
            converged = confirm and not np.any(excess > 0)
            x = np.zeros(n, dtype=np.result_type(dtype, out.x))  # type: ignore[arg-type]
            x[W] = out.x
            msg = (f"{out.message}; column generation: {W.size} of {n} columns, {rounds} "
                   f"round(s), max |A^* w| - 1 = {max_viol:.1e}")
            status = last.status if converged else "failed"
            if not converged:
                msg += (f"; stopped after {rounds} rounds with violated columns left"
                        if np.any(excess > 0) else
                        f"; stopped after {rounds} rounds before a solve at tolerance "
                        f"{settings.tol:g}")
            res = SolveOutcome(solver=out.solver, version=out.version, status=status,
                               x=x if converged else None, dual=w, seconds=spent,
                               setup_seconds=setup, iterations=iters, message=msg)
            return ColumnGenerationRun(res, W, rounds, max_viol, tuple(forms), feas_rounds,
                                       pricing, tuple(duals), tuple(tols))
        confirm = not loose
        count = max(ADD_MIN, W.size // 2)
        if not grow(np.maximum(excess, 0.0), count):
            return too_large(count)
