"""scikit-learn's coordinate-descent LASSO, ``sklearn.linear_model.Lasso``."""

from __future__ import annotations

import warnings

import numpy as np

from ..batch import DEFAULT_MAX_ITER, DEFAULT_TOL
from ..measured import MeasuredMatrix
from ..method import Result, method, own_stopping_rule
from .availability import require, require_real_data

__all__ = ["sklearn_lasso", "sklearn_alpha"]


def sklearn_alpha(tau: float, m: int) -> float:
    """scikit-learn's ``alpha`` for our tau: its loss is ours divided by m.

    scikit-learn minimizes ``||y - X w||^2 / (2 m) + alpha ||w||_1`` (m samples); times m
    that is ``||y - X w||^2 / 2 + m alpha ||w||_1``, our LASSO at ``tau = m alpha``.
    """
    return float(tau) / m


@method(solves="lasso", name="sklearn_lasso")
def sklearn_lasso(
    A: MeasuredMatrix,
    y: np.ndarray,
    tau: float,
    *,
    max_iter: int = DEFAULT_MAX_ITER,
    tol: float = DEFAULT_TOL,
    cd_tol: float = 1e-4,
    selection: str = "cyclic",
) -> Result:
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
    does not apply (a ``ToleranceWarning`` says to set ``cd_tol``). Complex data: status
    ``unsupported``.

    **Products**: it needs the matrix itself, so no wrapper can count them; charged by
    convention as 2 per epoch (a coordinate update reads ``a_j^T r`` and writes
    ``r -= delta a_j``: an epoch is one A and one A* product); its gap checks (one A*
    each) and the columns screening skips are not counted.
    """
    require_real_data(A.dtype, "sklearn_lasso")
    linear_model = require("sklearn.linear_model", "sklearn_lasso")
    exceptions = require("sklearn.exceptions", "sklearn_lasso")
    own_stopping_rule("sklearn_lasso", tol, "cd_tol", cd_tol)
    m = A.shape[0]
    model = linear_model.Lasso(alpha=sklearn_alpha(tau, m), fit_intercept=False,
                               max_iter=max_iter, tol=cd_tol, selection=selection,
                               random_state=0, precompute=False)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", exceptions.ConvergenceWarning)
        model.fit(np.asfortranarray(A), y)
    stalled = any(issubclass(w.category, exceptions.ConvergenceWarning) for w in caught)
    epochs = int(model.n_iter_)
    gap = float(np.ravel(model.dual_gap_)[0])
    return Result(np.asarray(model.coef_, dtype=float), iterations=epochs,
                  converged=not stalled,
                  message=f"duality gap {gap:.3g} (its scale: ||y||^2 / (2m))",
                  products=2 * epochs,
                  info={"dual_gap": gap, "cd_tol": cd_tol, "selection": selection})
