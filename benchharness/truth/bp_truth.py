"""Exact basis pursuit, ``min ||x||_1 s.t. A x = y``, cross-validated and certified.

Pipeline of :func:`basis_pursuit` (each step recorded in ``Truth.info``):

1. **Spectrum, when affordable** (``m^2 n <= SVD_WORK``, or the problem already has
   its SVD): the noise-free data b (y when there is no b) outside the exact range of
   A is ``infeasible`` without a solve (the rule of
   :class:`~benchharness.problem.Problem`); the data are scaled to
   ``||A'|| = ||y'|| = 1`` and the rows compressed to the numerical range
   (:mod:`.conditioning`); y with more than ``FEASIBILITY_RTOL`` outside that range
   (noisy data on the paper's imaging matrix) is ``infeasible``: BP would fit that part
   with an x of size up to ``1 / RANK_RTOL`` times it (see ``_condition_dense``).
   Otherwise (large dense A, operators) only the scale: a short power iteration.
2. **Homotopy** (real data): the LASSO path followed to ``tau = 0`` (:mod:`.solvers.lars_`),
   the second solver; its support (plus the ``ADD_MIN`` columns most correlated with
   y) is the first working set. Complex data start from the ``INITIAL_SIZE`` columns
   most correlated with y and, when the SVD was affordable, a pivoted-QR basis of the
   range.
3. **Primary by column generation** (:mod:`.column_generation`): CVXPY + Clarabel on
   the working set, priced on all n columns with one adjoint per round; an infeasible
   working set grows along a Farkas vector; a guessed working set (not the homotopy's
   support) is priced by loose rounds at ``column_generation.LOOSE_TOL`` first. Its end
   is a restricted solve at the truth's tolerance whose dual w has
   ``||A^* w||_inf <= 1 + PRICE_TOL``: the restricted x is the BP solution of the
   whole problem (weak duality), recorded as ``cg_lower_bound``.
4. **Second solver** for complex data (or a named one): direct Clarabel (or HiGHS) on
   the final working set.
5. **Certificate** (:mod:`.bp_certificate`): the heuristic optimality check on the
   original A and y and all columns, with the column-generation dual, the second
   solver's dual, a family's stored certificate (``meta["certificate_w"]``, checked,
   never trusted) and -- for ``m n <= DENSE_LIMIT`` -- the LP certificate as candidates.
6. **Verdict** (:mod:`.verdict`).

The tests compare it with one dense solve on all n columns (their reference, written in
``tests/truth/conftest.py``); docs/truth.md has both timed on the 1000 x 5000 Gaussian
(``benchmarks/bench_truth.py --cg``).
"""

from __future__ import annotations

import os
import time
from dataclasses import replace
from typing import Any

import numpy as np
import scipy.linalg as sla

from ..errors import InvalidParameter
from ..linalg import (
    FEASIBILITY_RTOL,
    RANK_RTOL,
    Matrix,
    bp_infeasibility,
    range_residuals,
    thin_svd,
)
from ..problem import Problem
from . import column_generation, restricted
from .bp_certificate import heuristic_optimality_check, lower_bound
from .bp_restricted import restrict
from .cache import TruthCache, resolve_cache
from .compression import Block, Columns, block_of, compression_of
from .conditioning import Conditioned, condition, dense_matrix, norm_scale
from .result import Truth, TruthStatus
from .settings import DEFAULT_TIME_LIMIT, DEFAULT_TOL, DENSE_LIMIT, TruthSettings
from .solvers import SolveOutcome, clarabel_, highs_, lars_, resolve_primary, resolve_second
from .verdict import decide, failure

__all__ = ["basis_pursuit", "bp_settings", "SVD_WORK", "INITIAL_SIZE"]

#: The full SVD of a dense A (exact feasibility test, row compression to the numerical
#: range) is computed when ``m^2 n`` is at most this; above it, column generation scales
#: by ``||A||_2`` alone and finds infeasibility from Farkas vectors (its SVD would cost
#: more than the truth: 1000 x 5000 is 5e9).
SVD_WORK = 1e9

#: After a whole-problem primary, the second solver's working set holds the columns
#: with ``|a_j^* w| >= 1 - SECOND_BAND`` (:func:`_second_columns`).
SECOND_BAND = 1e-3

#: Size of the first working set when no homotopy support is at hand: the columns most
#: correlated with y.
INITIAL_SIZE = restricted.INITIAL_SIZE


def _spectrum(problem: Problem, A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Left singular vectors and singular values (the Problem's cached SVD when dense)."""
    if not problem.is_operator:
        s = problem.singular_values
        assert s is not None
        U = problem.range_basis(0.0)
        return U, s[: U.shape[1]]
    return thin_svd(A)


def _condition_dense(problem: Problem, A: np.ndarray, t_all: float
                     ) -> tuple[Conditioned, dict[str, Any]] | Truth:
    """Exact feasibility from the SVD, then scaling and row compression (steps 2-3)."""
    m, n = problem.shape
    y = problem.y
    U, s = _spectrum(problem, A)
    # Feasibility is judged as Problem judges it: on the noise-free data b when the
    # family gives it (noise is a stated perturbation), else on y.
    data, name = (problem.b, "b (the noise-free data)") if problem.b is not None else (y, "y")
    exact_out, reason = bp_infeasibility(U, s, data, n, name)
    if reason is not None:
        return failure("bp", TruthStatus.INFEASIBLE, reason,
                       info={"range_residual_exact": exact_out})
    numeric_out = range_residuals(U, s, y, n)[1]
    cond = condition(A, y, compress=True, svd=(U, s))
    info: dict[str, Any] = {**cond.info(), "range_residual_exact": exact_out,
                            "conditioning_seconds": time.perf_counter() - t_all}
    if numeric_out > FEASIBILITY_RTOL:
        # Noisy data on a numerically rank-deficient A (the paper's imaging matrix): the
        # exact BP solution fits the noise along singular values down to ~1e-14 ||A||.
        # Measured on array_imaging (seed 0): even the data projected on the numerical
        # range gives ||x_bp||_1 = 580x (beta = 1e-4) and 3e5x (beta = 0.05) the planted
        # one. That is no reference; the LASSO truth is the one to use.
        info["range_residual"] = numeric_out
        return failure("bp", TruthStatus.INFEASIBLE,
                       f"numerically infeasible: y has a relative component {numeric_out:.2e} "
                       f"(> {FEASIBILITY_RTOL:g}) outside the numerical range of A (rank "
                       f"{cond.rank} of {m} at rtol {RANK_RTOL:g}); BP would fit it with x of "
                       "size ~1/rtol. Use the LASSO truth for noisy data on this matrix",
                       info=info)
    return cond, info


def _scaled(problem: Problem) -> Conditioned:
    """Scaling only (no SVD): ``A' = A / ||A||_2``, ``y' = y / ||y||``, rank taken as m.

    ``||A||_2`` is :attr:`Problem.norm` when the problem already has it, else the
    estimate of :func:`~.conditioning.norm_scale`: the scale only has to be right to a small
    factor (the certificate works on the original data). ``A`` of the result is empty
    for an operator: its columns come from the operator itself.
    """
    m, n = problem.shape
    sigma1 = norm_scale(problem)
    y_norm = float(np.linalg.norm(problem.y)) or 1.0
    if problem.is_operator:
        Ac = np.zeros((m, 0), dtype=problem.dtype)
    else:
        Ac = np.asarray(problem.A) / sigma1
    rank = problem.rank if problem.is_operator and problem.rank is not None else m
    return Conditioned(A=Ac, y=problem.y / y_norm, basis=None, sigma1=sigma1,
                       x_scale=y_norm / sigma1, y_norm=y_norm, rank=int(rank), m=m,
                       range_residual=0.0)


def _stored_certificate(problem: Problem) -> np.ndarray | None:
    """The planted dual ``meta['certificate_w']`` when it is about these data (y = b).

    Families of the ``certified`` kind store the w that proves x_true the unique solution
    of ``A z = b``; it proves nothing about noisy y. It is only a *candidate*: the
    certificate recomputes ``A^* w`` (one product) and checks every condition.
    """
    w = problem.meta.get("certificate_w")
    if w is None:
        return None
    w = np.asarray(w)
    if w.shape != (problem.m,) or not np.all(np.isfinite(w)):
        return None
    if problem.b is not None and not np.array_equal(problem.b, problem.y):
        return None
    return w


def _top(scores: np.ndarray, count: int) -> np.ndarray:
    return np.sort(np.argsort(-scores, kind="stable")[: min(count, scores.size)])


def _prepared(problem: Problem, dense_svd: bool, t_all: float
              ) -> tuple[Matrix, Conditioned, dict[str, Any]] | Truth:
    """The A of the certificate, the conditioned data of the solves and their facts: an
    SVD-conditioned dense A where affordable, else the data scaled; or a Truth that ends
    the solve there (``_condition_dense``)."""
    if dense_svd:
        A = dense_matrix(problem, DENSE_LIMIT)
        assert A is not None
        prepared = _condition_dense(problem, A, t_all)
        if isinstance(prepared, Truth):
            return prepared
        return A, prepared[0], prepared[1]
    estimated = problem.norm_at_hand is None
    cond = _scaled(problem)
    info = {**cond.info(), "rank_known": problem.is_operator and problem.rank is not None,
            "norm_A_estimated": estimated, "conditioning_seconds": time.perf_counter() - t_all}
    return problem.A, cond, info


def _initial_set(cond: Conditioned, corr: np.ndarray, second: SolveOutcome | None,
                 initial: np.ndarray | None, dense_svd: bool, info: dict[str, Any]
                 ) -> np.ndarray:
    """Column generation's first W (``info["initial"]`` says which): the one given, the
    homotopy's support, or the columns most correlated with y (with a basis of the range
    for complex dense data)."""
    if initial is not None:
        info["initial"] = "given"
        return np.asarray(initial, dtype=np.int64)
    if second is not None and second.x is not None and np.any(second.x):
        info["initial"] = "lars support"
        return np.union1d(np.flatnonzero(second.x), _top(corr, column_generation.ADD_MIN))
    if dense_svd and cond.A.shape[0] > 0:
        # No homotopy support (complex data): the columns most correlated with y, plus
        # r columns spanning the range (pivoted QR of the conditioned A). Then the
        # restricted problem keeps all r rows and its dual is a vector of the whole
        # range: compressed to the range of a few coherent columns (the imaging matrix),
        # the dual lives in a subspace, prices badly, and the restricted solves took
        # 55-306 interior-point iterations instead of 15 (measured).
        piv = sla.qr(cond.A, mode="r", pivoting=True)[1]
        info["initial"] = "largest |A^* y| and a pivoted-QR basis"
        return np.union1d(_top(corr, INITIAL_SIZE), piv[: cond.A.shape[0]])
    info["initial"] = "largest |A^* y|"
    return _top(corr, INITIAL_SIZE)


def _solve_cg(problem: Problem, settings: TruthSettings, second_name: str,
              initial: np.ndarray | None) -> Truth:
    t_all = time.perf_counter()
    m, n = problem.shape
    y = problem.y
    dense_svd = _svd_affordable(problem)  # once: conditioning may compute the spectrum
    prepared = _prepared(problem, dense_svd, t_all)
    if isinstance(prepared, Truth):
        return prepared
    A_orig, cond, info = prepared
    operator = cond.A.shape[1] == 0 and n > 0
    # the columns the loop draws (an operator's own, scaled; its closed-form Gram too)
    column = Columns(A_orig, 1.0 / cond.sigma1) if operator else Columns(cond.A)
    adjoint = column.adjoint

    lars_first = second_name == "lars" and not operator
    second: SolveOutcome | None = None
    if lars_first:
        second = lars_.solve_bp(cond.A, cond.y, settings)
    corr = np.abs(adjoint(cond.y))
    W0 = _initial_set(cond, corr, second, initial, dense_svd, info)
    info["initial_size"] = int(np.unique(W0).size)
    # A homotopy's support is usually the final W (one round at the truth's tolerance);
    # a guessed W is priced by loose rounds first (column_generation.LOOSE_TOL)
    run = column_generation.solve_bp(column, adjoint, cond.y, n, settings, initial=W0,
                                     loose=info["initial"] != "lars support")
    primary = run.outcome
    info.update(run.info(), compression=compression_of(run.end.block),
                canonicalize_seconds=primary.setup_seconds,
                solve_seconds=primary.seconds - primary.setup_seconds,
                primary_iterations=primary.iterations)
    if not primary.found:
        return _primary_failed(primary, second, second_name, n, cond, settings, info, t_all)
    if second is None:
        second = _second_on_final(run, second_name, column, cond, n, settings, info)
    x1 = cond.x_out(primary.x)  # type: ignore[arg-type]
    x2 = cond.x_out(second.x) if second.found else None  # type: ignore[arg-type]
    w_cg = cond.w_out(primary.dual)  # type: ignore[arg-type]
    duals = [w_cg]
    if second.found and second.dual is not None:
        duals.append(cond.w_out(second.dual))
    stored = _stored_certificate(problem)
    if stored is not None:
        duals.append(stored)
        info["stored_certificate"] = True
    info["cg_lower_bound"] = lower_bound(A_orig, y, w_cg)
    if run.rule.whole and operator:
        # the whole problem was small enough to solve at once, so it is small enough to
        # hold dense: the certificate may then search the dual of largest margin (a
        # simplex's vertex w proves optimality, not uniqueness)
        A_orig = problem.dense()
    return _certify(A_orig, y, cond, settings, primary, second, x1, x2, duals, info, t_all,
                    use_lp=m * n <= DENSE_LIMIT)


def _primary_failed(primary: SolveOutcome, second: SolveOutcome | None, second_name: str,
                    n: int, cond: Conditioned, settings: TruthSettings,
                    info: dict[str, Any], t_all: float) -> Truth:
    """The truth when column generation gave no x: ``infeasible`` (y outside the range
    of A), else the verdict on the failed primary."""
    info["total_seconds"] = time.perf_counter() - t_all
    if primary.status == "infeasible":
        return failure("bp", TruthStatus.INFEASIBLE,
                       f"y is outside the range of A: {primary.message}",
                       primary=primary, info=info)
    skipped = second or SolveOutcome(solver=second_name, version="", status="failed",
                                     message="not run: the primary solver gave no solution")
    return decide("bp", primary=primary, second=skipped, x_primary=None, x_second=None,
                  x_refined=np.zeros(n), certificate=None, objective=_l1,
                  settings=settings, scale=cond.x_scale, info=info)


def _second_on_final(run: column_generation.ColumnGenerationRun, second_name: str,
                     column: Columns, cond: Conditioned, n: int, settings: TruthSettings,
                     info: dict[str, Any]) -> SolveOutcome:
    """The second solver on column generation's final W, or -- when the whole problem
    was solved -- on the columns any solution can use, and as many again
    (:func:`_second_columns`)."""
    W2, AW2 = run.columns, run.end.block
    if run.rule.whole:
        primary = run.outcome
        W2 = _second_columns(primary.x, np.abs(column.adjoint(primary.dual)))  # type: ignore[arg-type]
        info["second_working_set"] = int(W2.size)
        AW2 = block_of(column, W2, cond.y.shape[0], cond.y.dtype)
    return _solve_second_on(second_name, AW2, cond.y, W2, n, settings)


def _certify(A: Any, y: np.ndarray, cond: Conditioned, settings: TruthSettings,
             primary: SolveOutcome, second: SolveOutcome, x1: np.ndarray,
             x2: np.ndarray | None, duals: list[np.ndarray], info: dict[str, Any],
             t_all: float, *, use_lp: bool = True) -> Truth:
    """The certificate on the original data, then the verdict (both pipelines end here)."""
    t_cert = time.perf_counter()
    x_hat, cert = heuristic_optimality_check(
        A, y, x1, duals=duals, basis=cond.basis, max_size=cond.rank,
        scale=cond.x_scale, tol=settings.cert_tol, settings=settings, use_lp=use_lp,
    )
    info["certificate_seconds"] = time.perf_counter() - t_cert
    info["certificate_method"] = cert.method
    info["unique"] = cert.unique
    info["total_seconds"] = time.perf_counter() - t_all
    return decide("bp", primary=primary, second=second, x_primary=x1, x_second=x2,
                  x_refined=x_hat, certificate=cert, objective=_l1, settings=settings,
                  scale=cond.x_scale, info=info)


def _svd_affordable(problem: Problem) -> bool:
    """Is the full SVD (exact feasibility, row compression) cheap here (``m^2 n <= SVD_WORK``)?"""
    m, n = problem.shape
    if problem.is_operator:
        return m * n <= DENSE_LIMIT and m * m * n <= SVD_WORK
    return problem.has_spectrum or m * m * n <= SVD_WORK


def _second_columns(x: np.ndarray, g: np.ndarray) -> np.ndarray:
    """The working set of a second solver after a whole-problem primary: the support of
    x, every column with ``|a_j^* w| >= 1 - SECOND_BAND`` (g = ``|A^* w|``), and as many
    again of the next largest g.

    By complementary slackness every BP solution lives on ``{j : |a_j^* w| = 1}`` for
    an optimal w, so BP restricted to these columns has the whole problem's solutions;
    the extra columns leave the second solver a choice to make (on Sparco 001 the
    interior-point w has exactly the 4 columns of the support within 1e-2 of 1).
    """
    a = np.abs(x)
    top = float(a.max()) if a.size else 0.0
    core = np.union1d(np.flatnonzero(a > 1e-9 * top) if top > 0 else np.zeros(0, np.int64),
                      np.flatnonzero(g >= 1.0 - SECOND_BAND))
    order = np.argsort(-g, kind="stable")
    rest = order[~np.isin(order, core)]
    extra = rest[: max(column_generation.ADD_MIN, core.size)]
    return np.union1d(core, extra).astype(np.int64)


def _solve_second_on(name: str, AW: Block, y: np.ndarray, W: np.ndarray, n: int,
                     settings: TruthSettings) -> SolveOutcome:
    """The second solver on the working set's columns; x mapped to all n, dual to m."""
    sys = restrict(AW, y)
    if sys.form == "range" and sys.basis is not None:
        B, c = sys.B, sys.c
    else:
        assert isinstance(AW, np.ndarray)  # |W| >= m: never a Gram block
        B, c = AW, y
    assert B is not None and c is not None
    if name == "lars":
        out = lars_.solve_bp(B, c, settings)
    elif name == "highs":
        out = highs_.solve_bp(B, c, settings)
    else:
        out = clarabel_.solve_bp(B, c, settings)
    if not out.found:
        return out
    x = np.zeros(n, dtype=np.result_type(out.x, float))  # type: ignore[arg-type]
    x[W] = out.x
    dual = out.dual
    if dual is not None and sys.form == "range" and sys.basis is not None:
        dual = sys.basis @ dual
    return replace(out, x=x, dual=dual)


def _check_columns(cols: np.ndarray, n: int) -> np.ndarray:
    c = np.asarray(cols)
    if c.ndim != 1 or not np.issubdtype(c.dtype, np.integer) or np.any((c < 0) | (c >= n)):
        raise InvalidParameter(
            f"initial_columns must be a 1-D array of column indices in [0, {n}), got {cols!r}")
    return c.astype(np.int64)


def _l1(x: np.ndarray) -> float:
    return float(np.abs(x).sum())


def bp_settings(problem: Problem, *, solver: str = "clarabel", second_solver: str = "auto",
                tol: float = DEFAULT_TOL, time_limit: float = DEFAULT_TIME_LIMIT
                ) -> TruthSettings:
    """What :func:`basis_pursuit` is asked to do, as its cache key sees it (one place, so
    that counting cached truths ahead of a run agrees with the run)."""
    cplx = problem.is_complex or bool(np.iscomplexobj(problem.y))
    if second_solver == "auto" and not cplx:
        second = "lars"
    else:
        second = resolve_second(second_solver, "bp", cplx)
    return TruthSettings.for_data(
        is_complex=cplx,
        solver=resolve_primary(solver),
        second_solver=second,
        tol=float(tol), time_limit=float(time_limit), working_set=True,
    )


def basis_pursuit(
    problem: Problem,
    *,
    solver: str = "clarabel",
    second_solver: str = "auto",
    tol: float = DEFAULT_TOL,
    time_limit: float = DEFAULT_TIME_LIMIT,
    cache: TruthCache | str | os.PathLike[str] | bool | None = None,
    initial_columns: np.ndarray | None = None,
) -> Truth:
    """The exact BP solution ``argmin ||x||_1 s.t. A x = y``, cross-validated and certified.

    Parameters
    ----------
    problem : Problem
        Real or complex; dense A, or a LinearOperator with ``m n <= DENSE_LIMIT``.
    solver : str
        The primary solver (``"clarabel"``: CVXPY + Clarabel).
    second_solver : str
        ``"auto"``: the LARS homotopy (real) or direct Clarabel on the working set
        (complex). Or a name of :data:`~benchharness.truth.solvers.SECOND` that fits.
    tol : float
        Solver tolerance (Clarabel's gap and feasibility; HiGHS's feasibility).
    time_limit : float
        Seconds allowed to *each* solver call; reaching it gives status ``timeout``.
    cache : path, TruthCache, False or None
        Where to keep the result (None: ``$BENCHHARNESS_CACHE`` if set, else nowhere).
    initial_columns : array of int, optional
        The first working set (e.g. the support of a LASSO truth at a small
        tau); by default the LARS support (real) or the columns most correlated with y.
        A set that is infeasible or misses columns of the solution is repaired. It
        changes the path, not the answer, and is not part of the cache key.

    Returns
    -------
    Truth
        ``kind='bp'``. Never raises for a failed, infeasible or timed-out solve: the
        status says what happened (x None, objective inf). ``x`` is the refined
        solution (least squares on the certified support) when the certificate
        passed, else the primary solver's x.

    Raises
    ------
    InvalidParameter
        An unknown solver name, or one that cannot solve this problem.
    """
    from ..problem import check_problem

    check_problem(problem)
    settings = bp_settings(problem, solver=solver, second_solver=second_solver, tol=tol,
                           time_limit=time_limit)
    store = resolve_cache(cache)
    key = store.key(problem, "bp", None, settings) if store is not None else ""
    if store is not None:
        hit = store.get(key)
        if hit is not None:
            return hit
    init = None if initial_columns is None else _check_columns(initial_columns, problem.n)
    truth = _solve_cg(problem, settings, settings.second_solver, init)
    if store is not None:
        store.put(key, truth)
    return truth
