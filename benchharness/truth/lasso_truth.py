"""Exact LASSO solutions ``argmin tau ||x||_1 + 1/2 ||A x - y||^2`` for many tau at once.

Pipeline of :func:`lasso`, per problem and then per tau (recorded in ``Truth.info``):

1. **Dense A** (an operator is densified up to ``DENSE_LIMIT`` entries; beyond, it
   stays an operator: scaled only, its columns taken by products with unit vectors)
   and **conditioning** (:mod:`.conditioning`): scaled
   (``tau' = tau / (||A|| ||y||)``) and, for a numerically rank-deficient A,
   row-compressed to ``U_r^* A``. For LASSO the compression is not needed for
   solvability (``[A, -I]`` has full row rank) but for speed: the interior-point cost
   grows like ``n m^2`` and the imaging matrix keeps 63 of 100 rows. It changes the
   objective by a constant and terms of size ``sigma_{r+1} <= 1e-8 ||A||``; the
   refinement and the certificate work on the original A and y, so the truth is the
   original problem's.
2. **Primary**: CVXPY + Clarabel through :class:`~.lasso_program.LassoProgram`, whose
   tau is a ``cp.Parameter`` (DPP: canonicalized once, re-solved per tau). By default
   on a working set of columns grown until the KKT condition holds on all of them
   (:mod:`.working_set`); ``working_set=False`` solves on all n columns.
3. **Certificate**: the KKT check on a refined x, on the original A and *all* its
   columns (:mod:`.lasso_certificate`, :mod:`.refine`) -- what makes a working set safe.
4. **Second solver**: the LARS homotopy (real: one path for every tau, on all columns of
   a dense A, :func:`.solvers.lars_.solve_lasso`; its x is a certificate candidate too),
   OSQP by name (warm-started from the certified x, see :mod:`.solvers.osqp_`) or direct
   Clarabel (complex), on the working sets' columns.
5. **Verdict** (:mod:`.verdict`).
"""

from __future__ import annotations

import os
import time
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from ..linalg import Matrix
from ..problem import Problem, check_taus
from . import bp_truth, working_set
from .cache import TruthCache, cached_each, resolve_cache
from .compression import compress_columns, compression_of
from .conditioning import Conditioned, condition, dense_matrix, scale_only, scale_operator
from .lasso_certificate import lasso_objective, lasso_optimality_check
from .lasso_program import LassoProgram
from .result import Truth, TruthStatus
from .settings import (
    AGREE_RTOL_COMPLEX,
    DEFAULT_TIME_LIMIT,
    DEFAULT_TOL,
    DENSE_LIMIT,
    TruthSettings,
)
from .solvers import SolveOutcome, clarabel_, lars_, osqp_, resolve_primary, resolve_second
from .verdict import decide, failure

__all__ = ["lasso"]


def _second(name: str, A: np.ndarray, y: np.ndarray, taus_c: np.ndarray,
            settings: TruthSettings, starts: list[np.ndarray | None]) -> list[SolveOutcome]:
    if name == "osqp":
        # OSQP is warm-started from the primary's x (see osqp_ on why that is sound)
        return osqp_.solve_lasso(A, y, taus_c, settings, starts=starts)
    return clarabel_.solve_lasso(A, y, taus_c, settings)


def _primary(cond: Conditioned, taus_c: np.ndarray, settings: TruthSettings
             ) -> tuple[list[SolveOutcome], np.ndarray, list[dict[str, Any]]]:
    """Primary outcomes (x over all n columns), the columns used, per-tau facts."""
    n = cond.A.shape[1]
    if not settings.working_set:
        assert isinstance(cond.A, np.ndarray)
        program = LassoProgram(cond.A, cond.y)
        outs = [program.solve(t, settings) for t in taus_c]
        return outs, np.arange(n), [{"working_set": n} for _ in outs]
    runs = working_set.solve_lasso(cond.A, cond.y, taus_c, settings)
    columns = np.unique(np.concatenate([r.columns for r in runs]))
    facts = [{"working_set": int(r.columns.size), "working_set_rounds": r.rounds,
              "compression": compression_of(r.end.block)} for r in runs]
    return [r.outcome for r in runs], columns, facts


def _on_columns(out: SolveOutcome, cols: np.ndarray, n: int) -> SolveOutcome:
    """``out`` with its x (on the columns ``cols``) put on all n columns."""
    if out.x is None or cols.size == n:
        return out
    x = np.zeros(n, dtype=out.x.dtype)
    x[cols] = out.x
    return replace(out, x=x)


def _conditioned(problem: Problem, settings: TruthSettings, taus: np.ndarray
                 ) -> tuple[Matrix, Conditioned] | list[Truth]:
    """The A the certificates use and the conditioned data the solvers see; or a failure
    per tau when an operator needs a dense solve."""
    m, n = problem.shape
    A_dense = dense_matrix(problem, DENSE_LIMIT)
    if A_dense is None:
        if not settings.working_set:
            msg = (f"A is a {m} x {n} LinearOperator (m*n = {m * n:.2e} > {DENSE_LIMIT:.0e}): "
                   "the LASSO solve on all columns needs a dense A; use working_set=True")
            return [failure("lasso", TruthStatus.SOLVER_FAILED, msg, tau=float(t)) for t in taus]
        # An operator beyond DENSE_LIMIT stays one: scaled, not compressed; the working
        # sets take its columns (A applied to unit vectors) and the KKT check is one
        # adjoint per round and per certificate.
        return problem.A, scale_operator(problem)
    if problem.has_spectrum or m * m * n <= bp_truth.SVD_WORK:
        svd = None
        if not problem.is_operator:
            s = problem.singular_values
            assert s is not None
            U = problem.range_basis(0.0)
            svd = (U, s[: U.shape[1]])
        return A_dense, condition(A_dense, problem.y, compress=True, svd=svd)
    # Past bp_truth.SVD_WORK the SVD (for row compression of a rank-deficient A) costs more
    # than the truth: 2-4 s of a 26 s truth at 1000 x 5000. Scaled only; the working
    # sets compress their own rows.
    cond = scale_only(problem)
    if problem.is_operator:
        cond = replace(cond, A=A_dense / cond.sigma1)
    return A_dense, cond


#: Per tau found: (the primary's x, the certified x, the certificate, its seconds).
Refined = dict[int, tuple[np.ndarray, np.ndarray, Any, float]]


def _certify(A: Matrix, y: np.ndarray, cond: Conditioned, taus: np.ndarray, found: list[int],
             primaries: list[SolveOutcome], second_outs: list[SolveOutcome | None],
             settings: TruthSettings) -> tuple[Refined, set[int]]:
    """The certificates (original A and y, all columns) of every found tau, from the
    primary's x, or from the second solver's where only that one certifies; and the taus
    certified from the second solver's x."""
    refined: Refined = {}
    from_second: set[int] = set()
    for i in found:
        x1 = cond.x_out(primaries[i].x)  # type: ignore[arg-type]
        t_cert = time.perf_counter()
        x_hat, cert = lasso_optimality_check(A, y, x1, float(taus[i]),
                                             scale=cond.x_scale, tol=settings.cert_tol)
        other = second_outs[i]
        if not cert.certified and other is not None and other.found:
            x_alt, alt = lasso_optimality_check(A, y, cond.x_out(other.x), float(taus[i]),  # type: ignore[arg-type]
                                                scale=cond.x_scale, tol=settings.cert_tol)
            if (alt.certified, alt.passed) > (cert.certified, cert.passed):
                x_hat, cert = x_alt, alt
                from_second.add(i)
        refined[i] = (x1, x_hat, cert, time.perf_counter() - t_cert)
    return refined, from_second


def _solve(problem: Problem, taus: np.ndarray, settings: TruthSettings) -> list[Truth]:
    t_all = time.perf_counter()
    n = problem.shape[1]
    y = problem.y
    prepared = _conditioned(problem, settings, taus)
    if isinstance(prepared, list):
        return prepared
    A, cond = prepared
    base_info: dict[str, Any] = {**cond.info(), "operator": not isinstance(A, np.ndarray),
                                 "conditioning_seconds": time.perf_counter() - t_all}
    taus_c = np.array([cond.tau_in(t) for t in taus])
    primaries, columns, facts = _primary(cond, taus_c, settings)
    found = [i for i, o in enumerate(primaries) if o.found]
    second_outs: list[SolveOutcome | None] = [None] * taus.size
    lars_first = settings.second_solver == lars_.NAME and bool(found)
    if lars_first:
        # One homotopy for every tau, on all n columns when A is an array (else on the
        # union of the working sets); run first, so that its x is one more candidate of
        # the certificate (which trusts it no more than the primary's).
        cols = np.arange(n) if isinstance(cond.A, np.ndarray) else columns
        rows = compress_columns(cond.A, cols, cond.y)
        for i, o in zip(found, lars_.solve_lasso(rows.B, rows.c, taus_c[found], settings),
                        strict=True):
            second_outs[i] = _on_columns(o, cols, n)
    # Certificates before OSQP, so that OSQP can start from the certified x: see osqp_
    # on why a warm start is sound.
    refined, from_second = _certify(A, y, cond, taus, found, primaries, second_outs, settings)
    if found and not lars_first:
        # The second solver works on the union of the working sets: every tau's
        # solution is supported there, and the certificate checks all columns anyway.
        starts = []
        for i in found:
            x1, x_hat, cert, _ = refined[i]
            starts.append((x_hat if cert.passed else x1)[columns] / cond.x_scale)
        rows = compress_columns(cond.A, columns, cond.y)
        outs = _second(settings.second_solver, rows.B, rows.c, taus_c[found], settings, starts)
        for i, o in zip(found, outs, strict=True):
            second_outs[i] = _on_columns(o, columns, n)
    out = []
    for i, tau in enumerate(taus):
        primary = primaries[i]
        info = {**base_info, **facts[i], "tau_scaled": float(taus_c[i]),
                "canonicalize_seconds": primary.setup_seconds,
                "solve_seconds": primary.seconds - primary.setup_seconds,
                "primary_iterations": primary.iterations}
        second = second_outs[i] or SolveOutcome(
            solver=settings.second_solver, version="", status="failed",
            message="not run: the primary solver gave no solution")
        out.append(_verdict(A, y, float(tau), primary, second, refined.get(i),
                            i in from_second, cond, settings, info))
    return out


def _verdict(A: Matrix, y: np.ndarray, tau: float, primary: SolveOutcome,
             second: SolveOutcome, refined: tuple[np.ndarray, np.ndarray, Any, float] | None,
             certified_from_second: bool, cond: Conditioned, settings: TruthSettings,
             info: dict[str, Any]) -> Truth:
    """The truth at one tau from its solves and certificate (:func:`.verdict.decide`)."""
    n = A.shape[1]

    def objective(x: np.ndarray) -> float:
        return lasso_objective(A, y, x, tau)

    if not primary.found or refined is None:
        return decide("lasso", primary=primary, second=second, x_primary=None,
                      x_second=None, x_refined=np.zeros(n), certificate=None,
                      objective=objective, settings=settings, scale=cond.x_scale,
                      tau=tau, info=info)
    x1, x_hat, cert, cert_seconds = refined
    x2 = cond.x_out(second.x) if second.found else None  # type: ignore[arg-type]
    info["certificate_seconds"] = cert_seconds
    info["unique"] = cert.unique
    info["certified_from"] = "second" if certified_from_second else "primary"
    truth = decide("lasso", primary=primary, second=second, x_primary=x1, x_second=x2,
                   x_refined=x_hat, certificate=cert, objective=objective,
                   settings=settings, scale=cond.x_scale, tau=tau, info=info)
    return _primary_confirms(truth)


def _primary_confirms(truth: Truth) -> Truth:
    """A truth refined from the second solver's x needs the primary to confirm it.

    The second solver cannot confirm its own point; the primary's raw x then must be
    within ``AGREE_RTOL_COMPLEX`` (1e-4: an interior point near a degenerate solution is
    about the square root of its gap away -- measured 5e-6 at alpha = 1e-3 on the noisy
    1000 x 5000 Gaussian, whose refinement the certificate could not find).
    """
    gap = truth.info.get("primary_to_truth", float("nan"))
    if truth.info.get("certified_from") != "second" or not truth.ok or gap <= AGREE_RTOL_COMPLEX:
        return truth
    return replace(truth, status=TruthStatus.DISAGREEMENT,
                   message=f"{truth.message}; but the primary's x is {gap:.2e} > "
                           f"{AGREE_RTOL_COMPLEX:g} from this truth, refined from "
                           f"{truth.second_solver}'s x")


def lasso_settings(problem: Problem, *, solver: str = "clarabel", second_solver: str = "auto",
                   tol: float = DEFAULT_TOL, time_limit: float = DEFAULT_TIME_LIMIT,
                   working_set: bool = True) -> TruthSettings:
    """What :func:`lasso` is asked to do, as its cache key sees it."""
    cplx = problem.is_complex or bool(np.iscomplexobj(problem.y))
    # auto: the LARS homotopy for real data (one path for every tau), Clarabel directly
    # for complex data
    second = lars_.NAME if second_solver == "auto" and not cplx else resolve_second(
        second_solver, "lasso", cplx)
    return TruthSettings.for_data(
        is_complex=cplx,
        solver=resolve_primary(solver),
        second_solver=second,
        tol=float(tol), time_limit=float(time_limit), working_set=bool(working_set),
    )


def lasso(
    problem: Problem,
    taus: Sequence[float] | np.ndarray,
    *,
    solver: str = "clarabel",
    second_solver: str = "auto",
    tol: float = DEFAULT_TOL,
    time_limit: float = DEFAULT_TIME_LIMIT,
    cache: TruthCache | str | os.PathLike[str] | bool | None = None,
    working_set: bool = True,
) -> list[Truth]:
    """Exact LASSO solutions, one :class:`Truth` per tau, cross-validated and certified.

    Parameters
    ----------
    problem : Problem
    taus : sequence of float
        Absolute values of tau (> 0); convert the paper's alpha with ``problem.tau(alpha)``.
        For ``tau >= ||A^* y||_inf`` the solution is exactly 0.
    solver, second_solver, tol, time_limit, cache
        As for :func:`~benchharness.truth.basis_pursuit` (``auto`` second solver:
        the LARS path for real data, ``"osqp"`` by name, direct Clarabel for complex).
        ``time_limit`` applies to each solver call (each working-set round is one).
    working_set : bool
        Solve on a working set of columns grown until the KKT condition holds on all
        of them (:mod:`~benchharness.truth.working_set`); False solves on all columns.
        The certificate checks all columns either way.

    Returns
    -------
    list of Truth
        ``kind='lasso'``, in the order of ``taus``. Failed solves are statuses, not
        exceptions. Cached taus are not solved again.

    Raises
    ------
    InvalidParameter
        A tau that is not finite and positive; an unknown or unfitting solver name.
    """
    from ..problem import check_problem

    check_problem(problem)
    t = check_taus(np.atleast_1d(taus))
    settings = lasso_settings(problem, solver=solver, second_solver=second_solver, tol=tol,
                              time_limit=time_limit, working_set=working_set)
    store = resolve_cache(cache)
    return cached_each(store, problem, "lasso", t, settings,
                       lambda todo: _solve(problem, todo, settings))
