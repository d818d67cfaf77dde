"""Exact basis pursuit denoising, ``min ||x||_1 s.t. ||A x - y||_2 <= sigma``, certified.

Pipeline of :func:`bpdn`, per problem and then per sigma, largest first (recorded in
``Truth.info``):

1. ``sigma >= ||y||``: x = 0, certified without a solve (it is feasible, and no other x
   has l1 norm 0).
2. **Scaling** to ``||A'|| ~ 1``, ``||y'|| = 1`` (``||A||`` as
   :func:`~.conditioning.norm_scale` finds it; sigma scales with y). Dense A stays
   an array, an operator an operator: no SVD, no densifying.
3. **Primary** on the one restricted-solve loop (:mod:`.restricted`): CVXPY + Clarabel
   on the restricted SOCP of :mod:`.bpdn_program` (rows compressed, the bound a
   Parameter) -- or SPGL1 on those rows once they are large and dense
   (:func:`~.bpdn_program.first_order`) --, priced on all n columns by the LASSO KKT
   condition at ``tau = ||A_W^* r||_inf``; W starts from the 64 columns most correlated
   with y and each sigma continues from the W of the one before.
4. **Certificate** (:mod:`.bpdn_certificate`) on the original A and y with all n
   columns: the LASSO certificate at ``tau = ||A^* r||_inf`` and ``||r|| = sigma``, after
   refining the support and then tau (secant steps on a fixed support).
5. **Second solver**: Clarabel called directly on our own SOCP (:mod:`.solvers.clarabel_`,
   no CVXPY) on the working set's compressed rows; or SPGL1's root finding
   (:mod:`.solvers.spgl1_`) on all n columns, by name or where the primary's rows were
   first-order ones. SPGL1 is the more independent opinion but
   not the default: on the imaging matrix (100 x 1681, ``||A|| = 3e-5``, coherent
   columns) it stopped at its 20000-iteration limit on all columns and 16 % from the
   certified x on the working set, which the certified truth reaches in seconds.
6. **Verdict** (:mod:`.verdict`), as for BP and LASSO.
"""

from __future__ import annotations

import os
import time
from collections.abc import Sequence
from dataclasses import replace
from typing import Any, overload

import numpy as np

from ..errors import InvalidParameter
from ..linalg import Matrix, rmatvec
from ..problem import FEASIBILITY_RTOL, Problem
from . import restricted
from .bpdn_certificate import bpdn_optimality_check
from .bpdn_program import BPDNPricing
from .cache import TruthCache, cached_each, resolve_cache
from .compression import Block, Columns, block_of, compress_rows, compression_of
from .conditioning import Conditioned, scale_only
from .result import Truth, TruthStatus
from .settings import AGREE_RTOL_COMPLEX, DEFAULT_TIME_LIMIT, DEFAULT_TOL, TruthSettings
from .solvers import SolveOutcome, clarabel_, resolve_primary, resolve_second, spgl1_
from .verdict import decide, failure

__all__ = ["bpdn", "bpdn_settings", "check_sigmas"]


def check_sigmas(sigma: Any) -> np.ndarray:
    """``sigma`` as a 1-D float array of finite values > 0 (``InvalidParameter``)."""
    s = np.atleast_1d(np.asarray(sigma, dtype=float)) if not isinstance(sigma, str) else None
    if s is None or s.ndim != 1 or s.size == 0 or not np.all(np.isfinite(s)) or np.any(s <= 0):
        raise InvalidParameter(
            f"sigma must be a finite number > 0 or a sequence of them (sigma = 0 is basis "
            f"pursuit: bh.truth.basis_pursuit), got {sigma!r}")
    return s


def _zero(problem: Problem, sigma: float, settings: TruthSettings) -> Truth:
    y_norm = float(np.linalg.norm(problem.y))
    return Truth(kind="bpdn", x=np.zeros(problem.n, dtype=problem.dtype), objective=0.0,
                 status=TruthStatus.CERTIFIED, tau=None, solver="closed_form",
                 second_solver="closed_form", solver_distance=0.0,
                 certificate={"fit": y_norm / sigma, "support_size": 0.0},
                 message=f"sigma = {sigma:.6e} >= ||y|| = {y_norm:.6e}: x = 0 is feasible and "
                         "the only point of l1 norm 0",
                 info={"sigma": sigma, "y_norm": y_norm, "working_set": 0})


def _infeasible(sigma: float, floor: float) -> Truth:
    return failure("bpdn", TruthStatus.INFEASIBLE,
                   f"sigma = {sigma:.6e} is below min_x ||A x - y|| = {floor:.6e} (the part of "
                   "y outside the range of A): no x fits y within sigma, BPDN is infeasible",
                   info={"sigma": sigma, "least_residual": floor, "working_set": 0})


def _solve(problem: Problem, sigmas: np.ndarray, settings: TruthSettings) -> list[Truth]:
    t_all = time.perf_counter()
    m, n = problem.shape
    y = problem.y
    cond = scale_only(problem)
    A: Matrix = cond.A
    base: dict[str, Any] = {**cond.info(), "operator": problem.is_operator,
                            "conditioning_seconds": time.perf_counter() - t_all}
    rule = BPDNPricing(A, lambda v: rmatvec(A, v), cond.y, settings)
    corr = np.abs(rmatvec(A, cond.y))
    W = np.sort(np.argsort(-corr, kind="stable")[: min(n, restricted.INITIAL_SIZE)])
    source = Columns(A)
    dtype = np.result_type(A.dtype, y, float)
    block = block_of(source, W, m, dtype)
    out: dict[int, Truth] = {}
    floor = problem.least_residual
    for i in np.argsort(-sigmas, kind="stable"):
        sigma = float(sigmas[i])
        if sigma >= float(np.linalg.norm(y)):
            out[i] = _zero(problem, sigma, settings)
            continue
        # the solvers would only fail there (a restricted SOCP with no feasible point)
        if floor is not None and sigma < floor - FEASIBILITY_RTOL * float(np.linalg.norm(y)):
            out[i] = _infeasible(sigma, floor)
            continue
        t0 = time.perf_counter()
        rule.sigma = sigma / cond.y_norm
        end = restricted.solve_on_working_sets(
            rule, source, m, n, W, block=block, dtype=dtype, what="working set")
        W, block = end.columns, end.block
        primary = end.outcome
        info = {**base, "sigma": sigma, "sigma_scaled": rule.sigma,
                "working_set": int(W.size), "working_set_rounds": end.rounds,
                "working_set_end": end.reason, "compression": compression_of(block),
                "canonicalize_seconds": primary.setup_seconds,
                "primary_iterations": primary.iterations}
        if not primary.found:
            status = (TruthStatus.INFEASIBLE if primary.status == "infeasible" else
                      TruthStatus.TIMEOUT if primary.status == "timeout" else
                      TruthStatus.SOLVER_FAILED)
            out[i] = failure("bpdn", status, primary.message, primary=primary, info=info)
            continue
        x1 = cond.x_out(primary.x)  # type: ignore[arg-type]
        t_cert = time.perf_counter()
        x_hat, cert = bpdn_optimality_check(problem.A, y, x1, sigma, scale=cond.x_scale,
                                            tol=settings.cert_tol)
        info["certificate_seconds"] = time.perf_counter() - t_cert
        info["unique"] = cert.unique
        second = _second(settings.second_solver, A, cond, W, block, rule.sigma, settings,
                         rule.first_order)
        x2 = cond.x_out(second.x) if second.found else None  # type: ignore[arg-type]
        info["total_seconds"] = time.perf_counter() - t0
        out[i] = decide("bpdn", primary=primary, second=second, x_primary=x1, x_second=x2,
                        x_refined=x_hat, certificate=cert, objective=_l1, settings=settings,
                        scale=cond.x_scale, tau=cert.tau if cert.passed else None, info=info)
    return [out[i] for i in range(sigmas.size)]


def _second(name: str, A: Matrix, cond: Conditioned, W: np.ndarray, block: Block,
            sigma: float, settings: TruthSettings, first_order: bool) -> SolveOutcome:
    """The second solver in scaled units, x over all n columns.

    Direct Clarabel on rows the primary gave to SPGL1 (``first_order``, see
    :func:`~.bpdn_program.first_order`) would be the dense SOCP the primary could not
    afford: SPGL1 on all n columns stands in, an opinion independent of the working set,
    its compression and the refinement."""
    if name == spgl1_.NAME or first_order:
        return spgl1_.solve_bpdn(A, cond.y, sigma, settings)
    rows = compress_rows(block, cond.y)
    rho = float(np.linalg.norm(rows.residual))
    out = clarabel_.solve_bpdn(rows.B, rows.c, np.sqrt(max(sigma ** 2 - rho ** 2, 0.0)),
                               settings)
    if out.x is None:
        return out
    x = np.zeros(A.shape[1], dtype=np.result_type(out.x, cond.y))
    x[W] = out.x
    return replace(out, x=x)


def _l1(x: np.ndarray) -> float:
    return float(np.abs(x).sum())


def bpdn_settings(problem: Problem, *, solver: str = "clarabel", second_solver: str = "auto",
                  tol: float = DEFAULT_TOL, time_limit: float = DEFAULT_TIME_LIMIT
                  ) -> TruthSettings:
    """What :func:`bpdn` is asked to do, as its cache key sees it."""
    cplx = problem.is_complex or bool(np.iscomplexobj(problem.y))
    # Neither second solver lands on the exact point: an interior point on second-order
    # cones approaches zeros like the square root of its barrier parameter, and SPGL1 at
    # a relative gap of 1e-12 is ~1e-6 away (the square root; measured 1.5e-6 to 3e-6 on
    # noisy Gaussians). Their role is to rule out a gross error (AGREE_RTOL_COMPLEX, as
    # for complex data); the certificate proves x to round-off.
    return TruthSettings.for_data(
        is_complex=cplx, agree_rtol=AGREE_RTOL_COMPLEX, solver=resolve_primary(solver),
        second_solver=resolve_second(second_solver, "bpdn", cplx),
        tol=float(tol), time_limit=float(time_limit), working_set=True)


@overload
def bpdn(problem: Problem, sigma: float, *, solver: str = ..., second_solver: str = ...,
         tol: float = ..., time_limit: float = ...,
         cache: TruthCache | str | os.PathLike[str] | bool | None = ...) -> Truth: ...
@overload
def bpdn(problem: Problem, sigma: Sequence[float] | np.ndarray, *, solver: str = ...,
         second_solver: str = ..., tol: float = ..., time_limit: float = ...,
         cache: TruthCache | str | os.PathLike[str] | bool | None = ...) -> list[Truth]: ...


def bpdn(
    problem: Problem,
    sigma: float | Sequence[float] | np.ndarray,
    *,
    solver: str = "clarabel",
    second_solver: str = "auto",
    tol: float = DEFAULT_TOL,
    time_limit: float = DEFAULT_TIME_LIMIT,
    cache: TruthCache | str | os.PathLike[str] | bool | None = True,
) -> Truth | list[Truth]:
    """The exact BPDN solution ``argmin ||x||_1 s.t. ||A x - y||_2 <= sigma``, certified.

    Parameters
    ----------
    problem : Problem
        Real or complex; dense A or any LinearOperator (never densified).
    sigma : float or sequence of float
        The bound on the residual norm, in the units of y (> 0; ``sigma >= ||y||`` gives
        x = 0). For a family's noise ``e`` the natural choice is ``||e||``; in a case
        file ``sigma`` is in units of the noise's expected norm (docs/cases.md).
    solver, second_solver, tol, time_limit
        As for :func:`~benchharness.truth.lasso`; the second solver is direct Clarabel
        on the working set (``"auto"``, ``"clarabel"``) or SPGL1 on all columns
        (``"spgl1"``).
    cache : path, TruthCache, True, False or None
        True or None: ``$BENCHHARNESS_CACHE`` if set, else nowhere; a path or a
        TruthCache: there; False: no cache.

    Returns
    -------
    Truth or list of Truth
        ``kind='bpdn'`` (``truth.sigma`` the bound, ``truth.tau`` the LASSO tau at which
        x is the LASSO solution): one Truth for a number, a list in the order of a
        sequence. Failed solves are statuses, not exceptions.

    Raises
    ------
    InvalidParameter
        A sigma that is not finite and positive; an unknown or unfitting solver name.
    """
    from ..problem import check_problem

    check_problem(problem)
    scalar = np.ndim(sigma) == 0
    s = check_sigmas(sigma)
    settings = bpdn_settings(problem, solver=solver, second_solver=second_solver, tol=tol,
                             time_limit=time_limit)
    store = resolve_cache(None if cache is True else cache)
    found = cached_each(store, problem, "bpdn", s, settings,
                        lambda todo: _solve(problem, todo, settings))
    return found[0] if scalar else found
