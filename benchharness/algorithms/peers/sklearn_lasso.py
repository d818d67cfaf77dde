"""scikit-learn's coordinate-descent LASSO, ``sklearn.linear_model.Lasso``."""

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
from .tracing import PeerColumn, PeerResult, run_each_tau

__all__ = ["sklearn_lasso", "sklearn_alpha"]


def sklearn_alpha(tau: float, m: int) -> float:
    """scikit-learn's ``alpha`` for our tau: its loss is ours divided by m.

    scikit-learn minimizes ``||y - X w||^2 / (2 m) + alpha ||w||_1`` (m samples); times m
    that is ``||y - X w||^2 / 2 + m alpha ||w||_1``, our LASSO at ``tau = m alpha``.
    """
    return float(tau) / m


def sklearn_lasso(
    problem: Problem,
    taus: Any,
    *,
    max_iter: int = DEFAULT_MAX_ITER,
    tol: float = DEFAULT_TOL,
    references: References | Mapping[str, Any] | None = None,
    cd_tol: float = 1e-4,
    selection: str = "cyclic",
) -> list[Trace]:
    """scikit-learn's ``Lasso``: cyclic coordinate descent with gap-safe screening (real only).

    **Objective**: ``||y - A w||^2 / (2 m) + alpha ||w||_1`` with ``alpha = tau / m``
    (:func:`sklearn_alpha`): exactly our ``tau ||x||_1 + ||A x - y||^2 / 2`` divided by m.
    ``fit_intercept=False``, so nothing else is fitted.

    **One iteration**: one epoch, a pass of coordinate updates over the n columns
    (``n_iter_``).

    **Stopping rule** (scikit-learn's): when the largest coordinate update of an epoch is
    at most ``cd_tol`` times the largest ``|w_j|``, the duality gap is computed, and the
    run stops once it is at most ``cd_tol * ||y||^2 / m``; else after ``max_iter`` epochs
    (``ConvergenceWarning``: status ``max_iter``).

    **Settings**: ``cd_tol`` (its ``tol``, default 1e-4), ``selection`` (``"cyclic"`` or
    ``"random"``; random is seeded with 0). ``max_iter`` is its ``max_iter``; our ``tol``
    is not used. Complex data: status ``unsupported``.

    **Products**: it needs the matrix itself, so no wrapper can count them; charged by
    convention as 2 per epoch (a coordinate update reads ``a_j^T r`` and writes
    ``r -= delta a_j``: an epoch is one A and one A* product); its gap checks (one A*
    each) and the columns screening skips are not counted.
    """
    require_real(problem, "sklearn_lasso")
    linear_model = require("sklearn.linear_model", "sklearn_lasso")
    exceptions = require("sklearn.exceptions", "sklearn_lasso")

    def solve(view: Problem, tau: float, column: PeerColumn) -> PeerResult:
        A = explicit_matrix(view)
        model = linear_model.Lasso(alpha=sklearn_alpha(tau, view.m), fit_intercept=False,
                                   max_iter=max_iter, tol=cd_tol, selection=selection,
                                   random_state=0, precompute=False)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", exceptions.ConvergenceWarning)
            model.fit(np.asfortranarray(A), view.y)
        stalled = any(issubclass(w.category, exceptions.ConvergenceWarning) for w in caught)
        epochs = int(model.n_iter_)
        gap = float(np.ravel(model.dual_gap_)[0])
        return PeerResult(
            np.asarray(model.coef_, dtype=float), epochs, "max_iter" if stalled else "converged",
            f"duality gap {gap:.3g} (its scale: ||y||^2 / (2m))", {"dual_gap": gap},
            own_products=2 * epochs)

    return run_each_tau(problem, taus, algorithm="sklearn_lasso", objective="lasso",
                        max_iter=max_iter, tol=tol, references=references, solve=solve,
                        info={"cd_tol": cd_tol, "selection": selection})


sklearn_lasso.solves = Objective.LASSO  # type: ignore[attr-defined]
