"""pyproximal's accelerated proximal gradient (``ProximalGradient``, FISTA)."""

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

__all__ = ["pyproximal_fista"]


def pyproximal_fista(
    problem: Problem,
    taus: Any,
    *,
    max_iter: int = DEFAULT_MAX_ITER,
    tol: float = DEFAULT_TOL,
    references: References | Mapping[str, Any] | None = None,
    acceleration: str | None = "fista",
    step: float | None = None,
    backtracking: bool = False,
    objective_tol: float | None = None,
) -> list[Trace]:
    """pyproximal's ``ProximalGradient`` with FISTA acceleration, on a pylops operator.

    **Objective**: ``f(x) + epsg g(x)`` with ``f = L2(Op=A, b=y)``, ``||A x - y||^2 / 2``,
    ``g = L1()``, ``||x||_1``, and ``epsg = tau``: our LASSO with no conversion. Real or
    complex (its L1 prox shrinks the modulus).

    **One iteration**: one proximal-gradient step at the extrapolated point (a gradient,
    A and A*, and a shrinkage); with ``backtracking`` its line search adds products.

    **Stopping rule** (pyproximal's): ``max_iter`` iterations (status ``max_iter``) unless
    ``objective_tol`` is set: then the run stops when the objective changes by less than it
    between iterations (its ``tol``, absolute; status ``converged``).

    **Settings**: ``acceleration`` (``"fista"``; ``"vandenberghe"``; None: ISTA), ``step``
    (its ``tau``; default ``1/||A||^2``), ``backtracking`` (False), ``objective_tol``
    (None). Our ``tol`` does not apply (a ``ToleranceWarning`` says which setting does).

    **Products**: pylops applies the problem's counted operator; every product counts
    (2 per iteration, 1 more per objective evaluation when ``objective_tol`` is set).
    """
    pyproximal = require("pyproximal", "pyproximal_fista")
    pylops = require("pylops", "pyproximal_fista")
    primal = require("pyproximal.optimization.primal", "pyproximal_fista")
    own_stopping_rule("pyproximal_fista", tol, "objective_tol", objective_tol)

    def solve(view: Problem, tau: float, column: PeerColumn) -> PeerResult:
        op = pylops.aslinearoperator(peer_operator(view))
        h = 1.0 / view.norm**2 if step is None else float(step)
        x = primal.ProximalGradient(
            pyproximal.L2(Op=op, b=view.y), pyproximal.L1(), np.zeros(view.n, view.dtype),
            epsg=tau, tau=h, backtracking=backtracking, niter=max_iter,
            acceleration=acceleration, tol=objective_tol, callback=column.iterate)
        done = column.last_iteration
        return PeerResult(np.asarray(x), done, "max_iter" if done >= max_iter else "converged",
                          info={"step": h})

    return run_each_tau(problem, taus, algorithm="pyproximal_fista", objective="lasso",
                        max_iter=max_iter, tol=tol, references=references, solve=solve,
                        info={"acceleration": acceleration, "backtracking": backtracking,
                              "objective_tol": objective_tol})


pyproximal_fista.solves = Objective.LASSO  # type: ignore[attr-defined]
