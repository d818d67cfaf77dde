"""OSQP on the LASSO QP: the second solver for real LASSO.

.. math::

    \\min_{u, v \\ge 0,\\, r} \\; \\tau 1^T (u + v) + \\tfrac12 \\|r\\|^2
    \\quad \\text{s.t.} \\quad A u - A v - r = y, \\qquad x = u - v .

ADMM is a different algorithm from the interior-point primary. Its own answer is
only ``eps``-accurate (measured: the defaults land 1e-2 to 1e-3 from the optimum), so
we run it with ``eps = 1e-6`` and *polishing*, which solves the KKT system of the
active set it found and lands on the exact solution (KKT residual 1e-15 measured on
250 x 1000). When polishing fails the run continues at ``eps = 1e-9``. The split
``x = u - v`` measured faster than ``-t <= x <= t`` (2-4 s vs 4-10 s per tau on
250 x 1000): polishing needs only bounds on ``u, v``, not extra rows.

**Warm start.** Cold, ADMM is slow where the LASSO is close to BP: at
``alpha = 0.001`` on 250 x 1000 (noisy) it took 10,200 iterations and 65 s, and its
polishing failed (1.5e-4 from the optimum), against 1.7 s for Clarabel; on 500 x 2000
the 16-tau truth spent 1290 s in OSQP; and warm-started from the primary's
interior-point x, polishing still failed there (the active set is ambiguous at
1e-6). So each tau is warm-started from the certified x (the primary's x when the
certificate failed) and the multipliers that point implies, ``y_eq = r = A x - y`` and
``y_u = g - tau``, ``y_v = -g - tau`` with ``g = A^T (y - A x)``: then 25 iterations and a
successful polish. A warm start moves only where ADMM begins: its stopping test and
its polishing are computed from its own data (P, q, C built here from A and y), so a
wrong start costs iterations, not the answer -- OSQP *confirms* the point with its own
optimality test and re-derives it from its own active-set solve.

The matrices are built once; each tau has its own OSQP setup (factorization), because
OSQP's cost scaling is fixed at setup from ``q`` (see ``_LassoQP.set_up``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import osqp
import scipy.sparse as sp

from ...errors import SolverError
from ..settings import TruthSettings
from . import SolveOutcome, count_solve, version_of

__all__ = ["solve_lasso", "NAME"]

NAME = "osqp"

#: ADMM accuracy before polishing; the fallback when polishing fails.
_EPS, _EPS_FALLBACK = 1e-6, 1e-9

#: Iterations per OSQP call (two calls when polishing fails): 25 from the certified x;
#: cold at small tau 10,000 were needed (module notes).
_MAX_ITER = 20_000

_STATUS = {
    "solved": "optimal",
    "solved inaccurate": "inaccurate",
    "primal infeasible": "infeasible",
    "primal infeasible inaccurate": "infeasible",
    "dual infeasible": "failed",
    "dual infeasible inaccurate": "failed",
    "maximum iterations reached": "failed",
    "run time limit reached": "timeout",
    "problem non convex": "failed",
    "interrupted": "failed",
    "unsolved": "failed",
}


def solve_lasso(
    A: np.ndarray,
    y: np.ndarray,
    taus: np.ndarray,
    settings: TruthSettings,
    starts: list[np.ndarray | None] | None = None,
) -> list[SolveOutcome]:
    """Real LASSO at each tau: the QP's matrices built once, one OSQP setup per tau.

    ``starts[i]``, when given, is the x to warm-start tau ``i`` from (see the module).
    """
    if np.iscomplexobj(A) or np.iscomplexobj(y):
        raise TypeError("OSQP solves real QPs only; complex LASSO uses the clarabel backend")
    t_build = time.perf_counter()
    qp = _LassoQP.of(A, y)
    build = time.perf_counter() - t_build  # the matrices, shared by every tau

    out = []
    for i, tau in enumerate(taus):
        t0 = time.perf_counter()
        try:
            solver = qp.set_up(float(tau), settings)
        except MemoryError as exc:
            return [SolveOutcome(solver=NAME, version=version_of("osqp"), status="failed",
                                 message=f"osqp setup: {exc!r}") for _ in taus]
        setup = time.perf_counter() - t0 + build
        start = None if starts is None else starts[i]
        if start is not None:
            _warm_start(solver, A, y, start, tau)
        count_solve(NAME)
        res, iters = _solve_polished(solver)
        status = _STATUS.get(res.info.status, "failed")
        polished = res.info.status_polish == 1
        x = None
        if status in ("optimal", "inaccurate"):
            x = np.asarray(res.x[: qp.n] - res.x[qp.n : 2 * qp.n])
        out.append(SolveOutcome(
            solver=NAME, version=version_of("osqp"), status=status, x=x,
            seconds=time.perf_counter() - t0 + build, setup_seconds=setup, iterations=iters,
            message=f"osqp: {res.info.status}, polishing {'succeeded' if polished else 'failed'}",
        ))
        build = 0.0
    return out


@dataclass(frozen=True)
class _LassoQP:
    """The QP of the module docstring in OSQP's form ``min x^T P x / 2 + q^T x``,
    ``lo <= C x <= hi``, over ``(u, v, r)``; only q depends on tau."""

    n: int
    m: int
    P: sp.csc_matrix
    C: sp.csc_matrix
    lo: np.ndarray
    hi: np.ndarray

    @classmethod
    def of(cls, A: np.ndarray, y: np.ndarray) -> _LassoQP:
        m, n = A.shape
        P = sp.block_diag([sp.csc_matrix((2 * n, 2 * n)), sp.identity(m)], format="csc")
        C = sp.vstack([
            sp.csc_matrix(np.hstack([A, -A, -np.eye(m)])),
            sp.hstack([sp.identity(2 * n), sp.csc_matrix((2 * n, m))]),
        ], format="csc")
        return cls(n, m, P, C, np.r_[y, np.zeros(2 * n)], np.r_[y, np.full(2 * n, np.inf)])

    def q(self, tau: float) -> np.ndarray:
        return np.r_[np.full(2 * self.n, tau), np.zeros(self.m)]

    def set_up(self, tau: float, settings: TruthSettings) -> osqp.OSQP:
        """An OSQP solver set up for tau (its MemoryError passes through)."""
        # One setup per tau: OSQP scales the cost by a factor computed from q at setup,
        # so a solver set up for the smallest tau is badly scaled for one 500x larger
        # (measured, 250 x 1000: 20,000 iterations and 'solved inaccurate' at
        # alpha = 0.5 after alpha = 0.001, against 25 iterations set up for it alone).
        solver = osqp.OSQP()
        try:
            solver.setup(self.P, self.q(tau), self.C, self.lo, self.hi, eps_abs=_EPS,
                         eps_rel=_EPS, polishing=True, polish_refine_iter=10,
                         max_iter=_MAX_ITER, time_limit=float(settings.time_limit),
                         verbose=False)
        except (AssertionError, TypeError, ValueError, osqp.OSQPException) as exc:
            # OSQP checks dimensions with assert: refused data is a bug here, not a status
            raise SolverError(f"OSQP refused the QP: {exc}") from exc
        return solver


def _warm_start(solver: osqp.OSQP, A: np.ndarray, y: np.ndarray, start: np.ndarray,
                tau: float) -> None:
    """Start ADMM at x and the multipliers it implies (the module docstring)."""
    r = A @ start - y
    g = -(r @ A)
    solver.warm_start(
        x=np.r_[np.maximum(start, 0), np.maximum(-start, 0), r],
        y=np.r_[r, g - tau, -g - tau],
    )


def _solve_polished(solver: osqp.OSQP) -> tuple[Any, int]:
    """OSQP's result and its iterations: at ``_EPS``, and on from there at
    ``_EPS_FALLBACK`` when the answer was not polished."""
    res = solver.solve(raise_error=False)
    iters = int(res.info.iter)
    if _STATUS.get(res.info.status, "failed") == "optimal" and res.info.status_polish != 1:
        # Unpolished ADMM at 1e-6 is not a truth: go on to 1e-9 from where it stopped.
        solver.update_settings(eps_abs=_EPS_FALLBACK, eps_rel=_EPS_FALLBACK)
        res = solver.solve(raise_error=False)
        iters += int(res.info.iter)
    return res, iters
