"""scikit-learn's homotopy (LARS) LASSO, ``sklearn.linear_model.LassoLars``."""

from __future__ import annotations

import warnings

import numpy as np

from ..batch import DEFAULT_MAX_ITER, DEFAULT_TOL
from ..measured import MeasuredMatrix
from ..method import Result, method, own_stopping_rule
from .availability import require, require_real_data
from .sklearn_lasso import sklearn_alpha

__all__ = ["sklearn_lars"]


@method(solves="lasso", name="sklearn_lars")
def sklearn_lars(
    A: MeasuredMatrix,
    y: np.ndarray,
    tau: float,
    *,
    max_iter: int = DEFAULT_MAX_ITER,
    tol: float = DEFAULT_TOL,
    eps: float | None = None,
) -> Result:
    """scikit-learn's ``LassoLars``: the LASSO homotopy path down to tau (real only).

    **Objective**: ``||y - A w||^2 / (2 m) + alpha ||w||_1``, ``alpha = tau / m``: our
    LASSO divided by m (:func:`~.sklearn_lasso.sklearn_alpha`).

    **One iteration**: one breakpoint of the path (a column enters or leaves the active
    set), ``n_iter_``.

    **Stopping rule**: the path reaches ``alpha`` (status ``converged``; the answer is then
    exact up to the round-off of its Cholesky updates), or ``max_iter`` breakpoints
    (status ``max_iter``).

    **Settings**: ``eps`` (its Cholesky regularization, default machine epsilon).
    ``max_iter`` is its ``max_iter``; our ``tol`` does not apply (the path is exact: a
    ``ToleranceWarning`` says so). Complex data: ``unsupported``.

    **Products**: it needs the matrix itself; charged by convention as 2 per breakpoint
    (the correlations ``A^T r`` and the equiangular direction's ``A^T u``: one A and one
    A* product each step).
    """
    require_real_data(A.dtype, "sklearn_lars")
    linear_model = require("sklearn.linear_model", "sklearn_lars")
    exceptions = require("sklearn.exceptions", "sklearn_lars")
    own_stopping_rule("sklearn_lars", tol, "eps", eps)
    options = {} if eps is None else {"eps": eps}
    model = linear_model.LassoLars(alpha=sklearn_alpha(tau, A.shape[0]), fit_intercept=False,
                                   max_iter=max_iter, fit_path=False, precompute=False,
                                   **options)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", exceptions.ConvergenceWarning)
        model.fit(np.asarray(A), y)
    steps = int(np.ravel(model.n_iter_)[0])
    notes = "; ".join(str(w.message).splitlines()[0] for w in caught
                      if issubclass(w.category, exceptions.ConvergenceWarning))
    return Result(np.asarray(model.coef_, dtype=float).reshape(-1), iterations=steps,
                  converged=steps < max_iter, message=notes, products=2 * steps,
                  info=options)
