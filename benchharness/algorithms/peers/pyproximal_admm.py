"""pyproximal's linearized ADMM for basis pursuit (``LinearizedADMM``)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ...problem import Problem
from ...vocabulary import Objective
from ..batch import DEFAULT_MAX_ITER, DEFAULT_TOL
from ..method import own_stopping_rule
from ..per_tau import PeerColumn, PeerResult, run_each_tau
from ..references import References
from ..trace import Trace
from .availability import require
from .operator import peer_operator

__all__ = ["pyproximal_admm"]


def _point_indicator(pyproximal: Any, y: np.ndarray) -> Any:
    """The indicator of ``{y}``: its proximal map is y, whatever the step."""

    class Point(pyproximal.ProxOperator):  # type: ignore[misc, name-defined]
        def __init__(self) -> None:
            super().__init__(None, False)

        def __call__(self, z: np.ndarray) -> float:
            return 0.0 if np.array_equal(z, y) else float("inf")

        def prox(self, z: np.ndarray, tau: float) -> np.ndarray:
            return y.copy()

    return Point()


def pyproximal_admm(
    problem: Problem,
    taus: Any,
    *,
    max_iter: int = DEFAULT_MAX_ITER,
    tol: float = DEFAULT_TOL,
    references: References | Mapping[str, Any] | None = None,
    step_fraction: float = 0.99,
) -> list[Trace]:
    """pyproximal's linearized ADMM on ``min ||x||_1 + indicator(A x = y)``: basis pursuit.

    **Objective**: ``f(x) + g(A x)``, ``f = L1()``, g the indicator of ``{y}``: basis
    pursuit, judged against ``x_bp``. Real or complex.

    **The iteration** (pyproximal's, after Parikh and Boyd 2013), with z = y fixed by g:
    ``x <- eta_mu(x - (mu / lam) A^*(A x - y + u))``, ``u <- u + A x - y``. Two products.

    **Tau**: sets the step: ``mu = step_fraction * tau / ||A||^2`` (the shrinkage
    threshold) and ``lam = tau``, so ``mu / lam = step_fraction / ||A||^2`` satisfies
    pyproximal's condition ``mu <= lam / ||A||^2``. The limit is x_bp for every tau (the
    method's fixed points do not depend on it); tau = alpha ||A^* y||_inf makes the
    iteration invariant under ``A, y -> cA, cy``, as GeLMA's alpha.

    **Stopping rule**: ``max_iter`` iterations (status ``max_iter``): its objective test
    would compare an indicator, infinite until A x = y holds exactly.

    **Settings**: ``step_fraction`` (0.99). Our ``tol`` does not apply: it runs its
    ``max_iter`` iterations (a ``ToleranceWarning`` says so).

    **Products**: pylops applies the problem's counted operator; 2 per iteration.
    """
    pyproximal = require("pyproximal", "pyproximal_admm")
    pylops = require("pylops", "pyproximal_admm")
    primal = require("pyproximal.optimization.primal", "pyproximal_admm")
    own_stopping_rule("pyproximal_admm", tol, "max_iter", max_iter)

    def solve(view: Problem, tau: float, column: PeerColumn) -> PeerResult:
        op = pylops.aslinearoperator(peer_operator(view))
        mu = step_fraction * tau / view.norm**2
        x, _ = primal.LinearizedADMM(pyproximal.L1(), _point_indicator(pyproximal, view.y),
                                     op, np.zeros(view.n, view.dtype), tau=tau, mu=mu,
                                     niter=max_iter, callback=column.iterate)
        return PeerResult(np.asarray(x), column.last_iteration, "max_iter",
                          info={"mu": mu, "lam": tau})

    return run_each_tau(problem, taus, algorithm="pyproximal_admm", objective="l1",
                        max_iter=max_iter, tol=tol, references=references, solve=solve,
                        info={"step_fraction": step_fraction})


pyproximal_admm.solves = Objective.BP  # type: ignore[attr-defined]
