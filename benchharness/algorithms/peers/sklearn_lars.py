"""scikit-learn's homotopy (LARS) LASSO, ``sklearn.linear_model.LassoLars``."""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from typing import Any

import numpy as np

from ...problem import Problem
from ...vocabulary import Objective
from ..batch import DEFAULT_MAX_ITER, DEFAULT_TOL
from ..references import References
from ..trace import Trace
from .availability import require, require_real
from .operator import explicit_matrix
from .sklearn_lasso import sklearn_alpha
from .tracing import PeerColumn, PeerResult, run_each_tau

__all__ = ["sklearn_lars"]


def sklearn_lars(
    problem: Problem,
    taus: Any,
    *,
    max_iter: int = DEFAULT_MAX_ITER,
    tol: float = DEFAULT_TOL,
    references: References | Mapping[str, Any] | None = None,
    eps: float | None = None,
) -> list[Trace]:
    """scikit-learn's ``LassoLars``: the LASSO homotopy path down to tau (real only).

    **Objective**: ``||y - A w||^2 / (2 m) + alpha ||w||_1``, ``alpha = tau / m``: our
    LASSO divided by m (:func:`~.sklearn_lasso.sklearn_alpha`).

    **One iteration**: one breakpoint of the path (a column enters or leaves the active
    set), ``n_iter_``.

    **Stopping rule**: the path reaches ``alpha`` (status ``converged``; the answer is then
    exact up to the round-off of its Cholesky updates), or ``max_iter`` breakpoints
    (status ``max_iter``).

    **Settings**: ``eps`` (its Cholesky regularization, default machine epsilon).
    ``max_iter`` is its ``max_iter``; our ``tol`` is not used. Complex data: ``unsupported``.

    **Products**: it needs the matrix itself; charged by convention as 2 per breakpoint
    (the correlations ``A^T r`` and the equiangular direction's ``A^T u``: one A and one
    A* product each step).
    """
    require_real(problem, "sklearn_lars")
    linear_model = require("sklearn.linear_model", "sklearn_lars")
    exceptions = require("sklearn.exceptions", "sklearn_lars")
    options = {} if eps is None else {"eps": eps}

    def solve(view: Problem, tau: float, column: PeerColumn) -> PeerResult:
        A = explicit_matrix(view)
        model = linear_model.LassoLars(alpha=sklearn_alpha(tau, view.m), fit_intercept=False,
                                       max_iter=max_iter, fit_path=False, precompute=False,
                                       **options)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", exceptions.ConvergenceWarning)
            model.fit(A, view.y)
        steps = int(np.ravel(model.n_iter_)[0])
        stopped = steps >= max_iter
        notes = "; ".join(str(w.message).splitlines()[0] for w in caught
                          if issubclass(w.category, exceptions.ConvergenceWarning))
        return PeerResult(np.asarray(model.coef_, dtype=float).reshape(-1), steps,
                          "max_iter" if stopped else "converged", notes,
                          own_products=2 * steps)

    return run_each_tau(problem, taus, algorithm="sklearn_lars", objective="lasso",
                        max_iter=max_iter, tol=tol, references=references, solve=solve,
                        info=options)


sklearn_lars.solves = Objective.LASSO  # type: ignore[attr-defined]
