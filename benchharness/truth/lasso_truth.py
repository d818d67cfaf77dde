"""Exact LASSO solutions ``argmin tau ||x||_1 + 1/2 ||A x - y||^2`` for many tau at once.

The primary is one CVXPY program with tau a ``cp.Parameter``: it is canonicalized
once (DPP) and re-solved per tau, the later solves reusing the parameter-to-data
map (:class:`LassoProgram`; the speed-up over rebuilding is measured by
``benchmarks/bench_truth.py``). Formulations, measured:

* Real data: ``cp.sum_squares(A @ x - y)``. CVXPY already introduces a residual
  variable ``r = A x - y`` with a diagonal quadratic -- identical, after
  canonicalization, to writing r by hand (450 variables both ways at 50 x 200). The
  Gram form ``x^T (A^T A) x`` puts a dense n x n block in the KKT matrix; it is kept
  as ``formulation="gram"`` for the benchmark only.
* Complex data: the real embedding ``z = (Re x, Im x)``, ``|x_j| = ||(z_j, z_{n+j})||``
  and ``A x -> [[A_r, -A_i], [A_i, A_r]] z``. CVXPY's own complex path
  (``cp.Variable(n, complex=True)`` with ``cp.sum_squares``) took 27-28 s to
  canonicalize the 100 x 1681 imaging LASSO, the embedding 1.2 s, for the same
  Clarabel problem size.

Conditioning (:mod:`.conditioning`): scaled (``tau' = tau / (||A|| ||y||)``) and, for a
numerically rank-deficient A, row-compressed to ``U_r^* A``. For LASSO the compression
is not needed for solvability (``[A, -I]`` has full row rank) but it is for speed: the
interior-point cost grows like ``n m^2`` and the imaging matrix keeps 63 of 100 rows.
It changes the objective by a constant and terms of size ``sigma_{r+1} <= 1e-8 ||A||``;
the refinement and the certificate then work on the original A and y, so the truth is
the original problem's.

Per tau: second solver (OSQP for real data, direct Clarabel for complex), then the
KKT certificate on a refined x (:mod:`.kkt`, :mod:`.refine`), then the verdict.
"""

from __future__ import annotations

import os
import time
from collections.abc import Sequence
from typing import Any

import cvxpy as cp
import numpy as np

from ..errors import InvalidParameter
from ..problem import Problem
from . import clarabel_, cvxpy_, osqp_
from .backends import resolve_primary, resolve_second
from .cache import TruthCache, resolve_cache
from .conditioning import Conditioned, condition, dense_matrix
from .kkt import lasso_objective, lasso_optimality_check
from .outcome import SolveOutcome
from .result import Truth
from .settings import DEFAULT_TIME_LIMIT, DEFAULT_TOL, DENSE_LIMIT, TruthSettings
from .verdict import decide, failure

__all__ = ["lasso", "LassoProgram", "FORMULATIONS"]

FORMULATIONS = ("residual", "gram")


class LassoProgram:
    """``min tau ||x||_1 + 1/2 ||A x - y||^2`` as one CVXPY problem with tau a Parameter.

    Parameters
    ----------
    A, y : ndarray
        The (conditioned) data, real or complex.
    formulation : {"residual", "gram"}
        ``residual``: ``cp.sum_squares(A @ x - y)`` (CVXPY adds r = A x - y), complex
        data through the real embedding; ``gram``: ``1/2 x^T (A^T A) x - (A^T y)^T x``
        (real data only; for measurement).
    """

    def __init__(self, A: np.ndarray, y: np.ndarray, *, formulation: str = "residual") -> None:
        if formulation not in FORMULATIONS:
            raise InvalidParameter(
                f"formulation must be one of {FORMULATIONS}, got {formulation!r}")
        self.n = n = A.shape[1]
        self.is_complex = cplx = bool(np.iscomplexobj(A) or np.iscomplexobj(y))
        self.tau = cp.Parameter(nonneg=True, value=1.0)
        if cplx:
            if formulation != "residual":
                raise InvalidParameter("the gram formulation is for real data")
            E = np.block([[A.real, -A.imag], [A.imag, A.real]])
            ye = np.r_[y.real, y.imag]
            self.z = cp.Variable(2 * n)
            moduli = cp.norm(cp.vstack([self.z[:n], self.z[n:]]), 2, axis=0)
            objective = self.tau * cp.sum(moduli) + 0.5 * cp.sum_squares(E @ self.z - ye)
        else:
            self.z = cp.Variable(n)
            if formulation == "residual":
                fit = 0.5 * cp.sum_squares(A @ self.z - y)
            else:
                G = A.T @ A
                fit = 0.5 * cp.quad_form(self.z, cp.psd_wrap((G + G.T) / 2)) - (A.T @ y) @ self.z
            objective = self.tau * cp.norm1(self.z) + fit
        self.problem = cp.Problem(cp.Minimize(objective))

    def _x(self) -> np.ndarray | None:
        z = self.z.value
        if z is None:
            return None
        z = np.asarray(z).ravel()
        return z[: self.n] + 1j * z[self.n :] if self.is_complex else z

    def solve(self, tau: float, settings: TruthSettings) -> SolveOutcome:
        """Solve at ``tau`` (conditioned units); the first call canonicalizes."""
        t0 = time.perf_counter()
        self.tau.value = float(tau)
        run = cvxpy_.run(self.problem, settings)
        x = self._x() if run.status in ("optimal", "inaccurate") else None
        return SolveOutcome(
            solver=cvxpy_.NAME, version=cvxpy_.version(), status=run.status, x=x,
            seconds=time.perf_counter() - t0, setup_seconds=run.compile_seconds,
            iterations=run.iterations, message=run.message,
        )


def _check_taus(taus: Sequence[float] | np.ndarray) -> np.ndarray:
    t = np.atleast_1d(np.asarray(taus, dtype=float))
    if t.ndim != 1 or t.size == 0:
        raise InvalidParameter("taus must be a non-empty sequence of numbers")
    bad = t[~np.isfinite(t) | (t <= 0)]
    if bad.size:
        raise InvalidParameter(
            f"every tau must be finite and > 0 (tau = 0 is least squares, not unique); "
            f"got {bad[0]!r}"
        )
    return t


def _second(name: str, cond: Conditioned, taus_c: np.ndarray,
            settings: TruthSettings) -> list[SolveOutcome]:
    if name == "osqp":
        return osqp_.solve_lasso(cond.A, cond.y, taus_c, settings)
    return clarabel_.solve_lasso(cond.A, cond.y, taus_c, settings)


def _solve(problem: Problem, taus: np.ndarray, settings: TruthSettings) -> list[Truth]:
    t_all = time.perf_counter()
    m, n = problem.shape
    A = dense_matrix(problem, DENSE_LIMIT)
    if A is None:
        msg = (f"A is a {m} x {n} LinearOperator (m*n = {m * n:.2e} > {DENSE_LIMIT:.0e}): "
               "the exact LASSO truth needs a dense A; use a smaller instance")
        return [failure("lasso", "solver_failed", msg, tau=float(t)) for t in taus]
    y = problem.y
    svd = None
    if not problem.is_operator:
        s = problem.singular_values
        assert s is not None
        U = problem.range_basis(0.0)
        svd = (U, s[: U.shape[1]])
    cond = condition(A, y, compress=True, svd=svd)
    base_info: dict[str, Any] = {**cond.info(),
                                 "conditioning_seconds": time.perf_counter() - t_all}
    taus_c = np.array([cond.tau_in(t) for t in taus])
    program = LassoProgram(cond.A, cond.y)
    primaries = [program.solve(t, settings) for t in taus_c]
    found = [i for i, o in enumerate(primaries) if o.found]
    seconds: list[SolveOutcome | None] = [None] * taus.size
    if found:
        for i, o in zip(found, _second(settings.second_solver, cond, taus_c[found], settings),
                        strict=True):
            seconds[i] = o
    out = []
    for i, tau in enumerate(taus):
        primary = primaries[i]
        info = {**base_info, "tau_scaled": float(taus_c[i]),
                "canonicalize_seconds": primary.setup_seconds,
                "solve_seconds": primary.seconds - primary.setup_seconds,
                "primary_iterations": primary.iterations}
        second = seconds[i] or SolveOutcome(
            solver=settings.second_solver, version="", status="failed",
            message="not run: the primary solver gave no solution")

        def objective(x: np.ndarray, tau: float = float(tau)) -> float:
            return lasso_objective(A, y, x, tau)

        if not primary.found:
            out.append(decide("lasso", primary=primary, second=second, x_primary=None,
                              x_second=None, x_refined=np.zeros(n), certificate=None,
                              objective=objective, settings=settings, scale=cond.x_scale,
                              tau=float(tau), info=info))
            continue
        x1 = cond.x_out(primary.x)  # type: ignore[arg-type]
        x2 = cond.x_out(second.x) if second.found else None  # type: ignore[arg-type]
        t_cert = time.perf_counter()
        x_hat, cert = lasso_optimality_check(A, y, x1, float(tau),
                                             scale=cond.x_scale, tol=settings.cert_tol)
        info["certificate_seconds"] = time.perf_counter() - t_cert
        info["unique"] = cert.unique
        out.append(decide("lasso", primary=primary, second=second, x_primary=x1, x_second=x2,
                          x_refined=x_hat, certificate=cert, objective=objective,
                          settings=settings, scale=cond.x_scale, tau=float(tau), info=info))
    return out


def lasso(
    problem: Problem,
    taus: Sequence[float] | np.ndarray,
    *,
    solver: str = "clarabel",
    second_solver: str = "auto",
    tol: float = DEFAULT_TOL,
    time_limit: float = DEFAULT_TIME_LIMIT,
    cache: TruthCache | str | os.PathLike[str] | bool | None = None,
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
        OSQP for real data, direct Clarabel for complex).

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
    t = _check_taus(taus)
    cplx = problem.is_complex or bool(np.iscomplexobj(problem.y))
    settings = TruthSettings.for_data(
        is_complex=cplx,
        solver=resolve_primary(solver),
        second_solver=resolve_second(second_solver, "lasso", cplx),
        tol=float(tol), time_limit=float(time_limit),
    )
    store = resolve_cache(cache)
    results: list[Truth | None] = [None] * t.size
    keys = [""] * t.size
    if store is not None:
        for i, tau in enumerate(t):
            keys[i] = store.key(problem, "lasso", float(tau), settings)
            results[i] = store.get(keys[i])
    todo = [i for i, r in enumerate(results) if r is None]
    if todo:
        fresh = _solve(problem, t[todo], settings)
        for i, truth in zip(todo, fresh, strict=True):
            results[i] = truth
            if store is not None:
                store.put(keys[i], truth)
    return [r for r in results if r is not None]
