"""Exact basis pursuit, ``min ||x||_1 s.t. A x = y``, cross-validated and certified.

Pipeline of :func:`basis_pursuit` (each step recorded in ``Truth.info``):

1. **Dense A.** A LinearOperator is densified when ``m n <= DENSE_LIMIT`` (4e6);
   beyond that the truth is ``solver_failed`` with a message (the interior-point cost
   ``n m^2`` is out of reach there anyway).
2. **Feasibility.** The noise-free data b (y when there is no b) outside the exact
   range of A (relative part above ``FEASIBILITY_RTOL``) is ``infeasible``, without a
   solve -- the rule of :class:`~benchharness.problem.Problem`.
3. **Conditioning** (:mod:`.conditioning`): ``||A'|| = ||y'|| = 1``, rows compressed
   to the numerical range. If y has more than ``FEASIBILITY_RTOL`` outside that range
   (noisy data on the paper's imaging matrix) the status is ``infeasible``: BP would
   fit that part of y with an x of size up to ``1 / RANK_RTOL`` times it (measured:
   see the comment in ``_solve``).
4. **Primary**: CVXPY + Clarabel on ``min ||x'||_1 s.t. A' x' = y'``
   (``cp.Variable(n, complex=True)`` and ``cp.norm1`` -- the sum of moduli -- for
   complex data), on all columns. (Column generation on a working set, which pays
   off for LASSO, did not for BP: measured on imaging 100 x 1681 and Gaussian
   200 x 800, the first restricted BP took 130-180 interior-point iterations instead
   of 11-19 and the total was 1.0-2.5x *slower*.)
5. **Second solver** (:mod:`.backends`): HiGHS on the LP split (real) or Clarabel
   called directly on our own SOCP (complex).
6. **Certificate** (:mod:`.certificate`): the heuristic optimality check on the
   original A and y, with the solvers' duals and the LP certificate as fall-backs.
7. **Verdict** (:mod:`.verdict`).
"""

from __future__ import annotations

import os
import time
from typing import Any

import cvxpy as cp
import numpy as np

from ..problem import FEASIBILITY_RTOL, RANK_RTOL, Problem
from . import clarabel_, cvxpy_, highs_
from .backends import resolve_primary, resolve_second
from .cache import TruthCache, resolve_cache
from .certificate import heuristic_optimality_check
from .conditioning import Conditioned, condition, dense_matrix, range_residuals
from .outcome import SolveOutcome
from .result import Truth
from .settings import DEFAULT_TIME_LIMIT, DEFAULT_TOL, DENSE_LIMIT, TruthSettings
from .verdict import decide, failure

__all__ = ["basis_pursuit", "solve_primary_bp", "bp_program"]


def bp_program(A: np.ndarray, y: np.ndarray) -> tuple[cp.Problem, cp.Variable, cp.Constraint]:
    """The CVXPY program ``min ||x||_1 s.t. A x = y`` (complex x when A or y is complex)."""
    cplx = bool(np.iscomplexobj(A) or np.iscomplexobj(y))
    x = cp.Variable(A.shape[1], complex=cplx)
    eq = A @ x == y
    return cp.Problem(cp.Minimize(cp.norm1(x)), [eq]), x, eq


def solve_primary_bp(cond: Conditioned, settings: TruthSettings) -> SolveOutcome:
    """CVXPY + Clarabel on the conditioned BP; x and w in conditioned variables."""
    t0 = time.perf_counter()
    prob, x, eq = bp_program(cond.A, cond.y)
    build = time.perf_counter() - t0
    run = cvxpy_.run(prob, settings)
    found = run.status in ("optimal", "inaccurate") and x.value is not None
    dual = None
    if found and eq.dual_value is not None:
        # CVXPY's multiplier has the opposite sign of w (A^* w in d||x||_1).
        dual = -np.asarray(eq.dual_value).ravel()
    return SolveOutcome(
        solver=cvxpy_.NAME, version=cvxpy_.version(), status=run.status,
        x=np.asarray(x.value).ravel() if found else None, dual=dual,
        seconds=time.perf_counter() - t0, setup_seconds=build + run.compile_seconds,
        iterations=run.iterations, message=run.message,
    )


def _solve_second(name: str, cond: Conditioned, settings: TruthSettings) -> SolveOutcome:
    if name == "highs":
        return highs_.solve_bp(cond.A, cond.y, settings)
    return clarabel_.solve_bp(cond.A, cond.y, settings)


def _spectrum(problem: Problem, A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Left singular vectors and singular values (the Problem's cached SVD when dense)."""
    if not problem.is_operator:
        s = problem.singular_values
        assert s is not None
        U = problem.range_basis(0.0)
        return U, s[: U.shape[1]]
    U, s, _ = np.linalg.svd(A, full_matrices=False)
    return U, s


def _solve(problem: Problem, settings: TruthSettings, second_name: str) -> Truth:
    t_all = time.perf_counter()
    m, n = problem.shape
    A = dense_matrix(problem, DENSE_LIMIT)
    if A is None:
        return failure("bp", "solver_failed",
                       f"A is a {m} x {n} LinearOperator (m*n = {m * n:.2e} > {DENSE_LIMIT:.0e}): "
                       "the exact BP truth needs a dense A; use a smaller instance")
    y = problem.y
    U, s = _spectrum(problem, A)
    # Feasibility is judged as Problem judges it: on the noise-free data b when the
    # family gives it (noise is a stated perturbation), else on y.
    data, name = (problem.b, "b (the noise-free data)") if problem.b is not None else (y, "y")
    exact_out = range_residuals(U, s, data, n)[0]
    if exact_out > FEASIBILITY_RTOL:
        return failure("bp", "infeasible",
                       f"{name} is outside the range of A (relative distance {exact_out:.2e} > "
                       f"{FEASIBILITY_RTOL:g}): A x = {name.split()[0]} has no solution",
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
        return failure("bp", "infeasible",
                       f"numerically infeasible: y has a relative component {numeric_out:.2e} "
                       f"(> {FEASIBILITY_RTOL:g}) outside the numerical range of A (rank "
                       f"{cond.rank} of {m} at rtol {RANK_RTOL:g}); BP would fit it with x of "
                       "size ~1/rtol. Use the LASSO truth for noisy data on this matrix",
                       info=info)
    primary = solve_primary_bp(cond, settings)
    info["canonicalize_seconds"] = primary.setup_seconds
    info["solve_seconds"] = primary.seconds - primary.setup_seconds
    info["primary_iterations"] = primary.iterations
    if not primary.found:
        skipped = SolveOutcome(solver=second_name, version="", status="failed",
                               message="not run: the primary solver gave no solution")
        info["total_seconds"] = time.perf_counter() - t_all
        return decide("bp", primary=primary, second=skipped, x_primary=None, x_second=None,
                      x_refined=np.zeros(n), certificate=None, objective=_l1,
                      settings=settings, scale=cond.x_scale, info=info)
    second = _solve_second(second_name, cond, settings)
    x1 = cond.x_out(primary.x)  # type: ignore[arg-type]
    x2 = cond.x_out(second.x) if second.found else None  # type: ignore[arg-type]
    duals = [cond.w_out(o.dual) for o in (primary, second) if o.found and o.dual is not None]
    t_cert = time.perf_counter()
    x_hat, cert = heuristic_optimality_check(
        A, y, x1, duals=duals, basis=cond.basis, max_size=cond.rank,
        scale=cond.x_scale, tol=settings.cert_tol, settings=settings,
    )
    info["certificate_seconds"] = time.perf_counter() - t_cert
    info["certificate_method"] = cert.method
    info["unique"] = cert.unique
    info["total_seconds"] = time.perf_counter() - t_all
    return decide("bp", primary=primary, second=second, x_primary=x1, x_second=x2,
                  x_refined=x_hat, certificate=cert, objective=_l1, settings=settings,
                  scale=cond.x_scale, info=info)


def _l1(x: np.ndarray) -> float:
    return float(np.abs(x).sum())


def basis_pursuit(
    problem: Problem,
    *,
    solver: str = "clarabel",
    second_solver: str = "auto",
    tol: float = DEFAULT_TOL,
    time_limit: float = DEFAULT_TIME_LIMIT,
    cache: TruthCache | str | os.PathLike[str] | bool | None = None,
) -> Truth:
    """The exact BP solution ``argmin ||x||_1 s.t. A x = y``, cross-validated and certified.

    Parameters
    ----------
    problem : Problem
        Real or complex; dense A, or a LinearOperator with ``m n <= DENSE_LIMIT``.
    solver : str
        The primary solver (``"clarabel"``: CVXPY + Clarabel).
    second_solver : str
        ``"auto"`` (HiGHS for real, direct Clarabel for complex), or a name of
        :data:`~benchharness.truth.backends.SECOND` that fits the problem.
    tol : float
        Solver tolerance (Clarabel's gap and feasibility; HiGHS's feasibility).
    time_limit : float
        Seconds allowed to *each* solver call; reaching it gives status ``timeout``.
    cache : path, TruthCache, False or None
        Where to keep the result (None: ``$BENCHHARNESS_CACHE`` if set, else nowhere).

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
    cplx = problem.is_complex or bool(np.iscomplexobj(problem.y))
    settings = TruthSettings.for_data(
        is_complex=cplx,
        solver=resolve_primary(solver),
        second_solver=resolve_second(second_solver, "bp", cplx),
        tol=float(tol), time_limit=float(time_limit), working_set=False,
    )
    store = resolve_cache(cache)
    key = store.key(problem, "bp", None, settings) if store is not None else ""
    if store is not None:
        hit = store.get(key)
        if hit is not None:
            return hit
    truth = _solve(problem, settings, settings.second_solver)
    if store is not None:
        store.put(key, truth)
    return truth
