"""celer's LASSO (working sets, coordinate descent with dual extrapolation), ``celer.Lasso``.

Written on the public :func:`benchharness.method` API, as a user's solver would be: a
function of ``(A, y, tau)`` that returns a :class:`benchharness.Result`.
"""

from __future__ import annotations

import warnings

import numpy as np

from ..batch import DEFAULT_MAX_ITER, DEFAULT_TOL
from ..measured import MeasuredMatrix
from ..method import Result, method, own_stopping_rule
from .availability import require, require_real_data
from .sklearn_lasso import sklearn_alpha

__all__ = ["celer_lasso"]


@method(solves="lasso", name="celer_lasso")
def celer_lasso(
    A: MeasuredMatrix,
    y: np.ndarray,
    tau: float,
    *,
    max_iter: int = DEFAULT_MAX_ITER,
    tol: float = DEFAULT_TOL,
    gap_tol: float = 1e-4,
    max_epochs: int = 50000,
    p0: int = 10,
    prune: bool = True,
) -> Result:
    """celer's ``Lasso``: working sets, coordinate descent with dual extrapolation (real only).

    **Objective**: ``||y - A w||^2 / (2 m) + alpha ||w||_1``, ``alpha = tau / m``: our LASSO
    divided by m (:func:`~.sklearn_lasso.sklearn_alpha`). ``fit_intercept=False``.

    **One iteration**: one outer iteration (``n_iter_``): a working set built from the
    extrapolated dual point, then up to ``max_epochs`` coordinate-descent epochs on it
    (Massias, Gramfort and Salmon, ICML 2018).

    **Stopping rule** (celer's): the duality gap at most ``gap_tol * ||y||^2 / m``, else
    ``max_iter`` outer iterations (its ``ConvergenceWarning``: status ``max_iter``).

    **Settings**: ``gap_tol`` (its ``tol``, 1e-4), ``max_epochs`` (50000), ``p0`` (10),
    ``prune`` (True). Our ``tol`` does not apply (a ``ToleranceWarning`` says to set
    ``gap_tol``). Complex data: ``unsupported``.

    **Products**: not counted. celer needs the entries of A and does its products in
    compiled code that reports no count of them (epochs included): the column is NA,
    never a guess.
    """
    require_real_data(A.dtype, "celer_lasso")
    celer = require("celer", "celer_lasso")
    exceptions = require("sklearn.exceptions", "celer_lasso")
    own_stopping_rule("celer_lasso", tol, "gap_tol", gap_tol)
    model = celer.Lasso(alpha=sklearn_alpha(tau, A.shape[0]), max_iter=max_iter,
                        max_epochs=max_epochs, p0=p0, tol=gap_tol, prune=prune,
                        fit_intercept=False)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", exceptions.ConvergenceWarning)
        model.fit(np.asfortranarray(A), y)
    stalled = any(issubclass(w.category, exceptions.ConvergenceWarning) for w in caught)
    gap = float(np.ravel(model.dual_gap_)[0])
    outer = int(np.ravel(model.n_iter_)[0])
    return Result(np.asarray(model.coef_, dtype=float).reshape(-1), iterations=outer,
                  converged=not stalled,
                  message=f"duality gap {gap:.3g} (its scale: ||y||^2 / (2m))",
                  info={"dual_gap": gap, "gap_tol": gap_tol, "max_epochs": max_epochs,
                        "p0": p0, "prune": prune})
