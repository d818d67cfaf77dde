"""skglm's working-set LASSO (Anderson-accelerated coordinate descent), ``skglm.Lasso``."""

from __future__ import annotations

import contextlib
import math
import warnings
from collections.abc import Iterator
from typing import Any

import numpy as np

from ..batch import DEFAULT_MAX_ITER, DEFAULT_TOL
from ..measured import MeasuredMatrix
from ..method import Result, method, own_stopping_rule
from .availability import require, require_real_data
from .sklearn_lasso import sklearn_alpha

__all__ = ["skglm_lasso"]


class _Columns:
    """Column operations the solver did, in units of whole products (n columns = 1)."""

    def __init__(self, n: int) -> None:
        self.n = n
        self.columns = 0  # a_j^T r reads and r += d a_j writes, each one column
        self.epochs = 0

    @property
    def products(self) -> int:
        return math.ceil(self.columns / self.n)


@contextlib.contextmanager
def _counted(module: Any, tally: _Columns) -> Iterator[None]:
    """Count the solver's column work by wrapping its two kernels for the call's duration.

    ``_cd_epoch(X, y, w, Xw, lipschitz, datafit, penalty, ws)`` updates the |ws| coordinates
    (a read and a write per coordinate); ``construct_grad(X, y, w, Xw, datafit, ws)`` reads
    |ws| columns. Both are module globals the solver looks up at each call.
    """
    epoch, grad = module._cd_epoch, module.construct_grad

    def cd_epoch(X: Any, y: Any, w: Any, Xw: Any, lipschitz: Any, datafit: Any, penalty: Any,
                 ws: Any) -> Any:
        tally.columns += 2 * len(ws)
        tally.epochs += 1
        return epoch(X, y, w, Xw, lipschitz, datafit, penalty, ws)

    def construct(X: Any, y: Any, w: Any, Xw: Any, datafit: Any, ws: Any) -> Any:
        tally.columns += len(ws)
        return grad(X, y, w, Xw, datafit, ws)

    module._cd_epoch, module.construct_grad = cd_epoch, construct
    try:
        yield
    finally:
        module._cd_epoch, module.construct_grad = epoch, grad


def _violation(A: np.ndarray, y: np.ndarray, w: np.ndarray, alpha: float) -> float:
    """skglm's stopping criterion at w (``ws_strategy="subdiff"``), recomputed: the largest
    distance of ``-grad_j`` to ``alpha d|w_j|``, ``grad = A^T (A w - y) / m`` (its estimator
    does not return it, and does not warn when it stops at ``max_iter``)."""
    grad = A.T @ (A @ w - y) / A.shape[0]
    dist = np.where(w != 0, np.abs(grad + alpha * np.sign(w)),
                    np.maximum(np.abs(grad) - alpha, 0.0))
    return float(np.max(dist))


_warm: list[bool] = []


def _warm_up(skglm: Any) -> None:
    """Compile skglm's numba kernels once per process, outside any timed call (the first
    fit otherwise spends seconds compiling)."""
    if _warm:
        return
    _warm.append(True)
    X = np.asfortranarray([[1.0, 0.5, 0.0], [0.0, 1.0, 0.5]])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        skglm.Lasso(alpha=0.1, fit_intercept=False).fit(X, np.array([1.0, -1.0]))


@method(solves="lasso", name="skglm_lasso")
def skglm_lasso(
    A: MeasuredMatrix,
    y: np.ndarray,
    tau: float,
    *,
    max_iter: int = DEFAULT_MAX_ITER,
    tol: float = DEFAULT_TOL,
    ws_tol: float = 1e-4,
    max_epochs: int = 50000,
    p0: int = 10,
    ws_strategy: str = "subdiff",
) -> Result:
    """skglm's ``Lasso``: working sets, coordinate descent with Anderson extrapolation (real only).

    **Objective**: ``||y - A w||^2 / (2 m) + alpha ||w||_1``, ``alpha = tau / m``: our LASSO
    divided by m (:func:`~.sklearn_lasso.sklearn_alpha`).

    **One iteration**: one outer iteration (``n_iter_``): the optimality violation of every
    column, a working set of the worst ones (at least ``p0``, twice the support), and up to
    ``max_epochs`` coordinate-descent epochs on it. ``info["epochs"]`` counts the epochs.

    **Stopping rule** (skglm's): the largest distance of ``-grad_j`` to the subdifferential
    of ``alpha |w_j|`` over all columns at most ``ws_tol`` (an absolute number, in the
    units of the 1/(2m)-scaled gradient: data of small norm meet it early); else
    ``max_iter`` outer iterations (status ``max_iter``: the criterion is recomputed at the
    returned point, skglm does not report it).

    **Settings**: ``ws_tol`` (its ``tol``, 1e-4), ``max_epochs`` (50000), ``p0`` (10),
    ``ws_strategy`` (``"subdiff"`` or ``"fixpoint"``). ``max_iter`` is its ``max_iter``; our
    ``tol`` does not apply (a ``ToleranceWarning`` says to set ``ws_tol``). Complex data:
    ``unsupported``.

    **Products**: it needs the matrix itself; counted exactly in column operations, by
    wrapping the solver's two kernels (an epoch on a working set W: 2|W| columns, a
    gradient on W: |W|), plus one A* for ``A^T y`` at set-up; n columns are one product
    (rounded up).
    """
    require_real_data(A.dtype, "skglm_lasso")
    skglm = require("skglm", "skglm_lasso")
    anderson = require("skglm.solvers.anderson_cd", "skglm_lasso")
    exceptions = require("sklearn.exceptions", "skglm_lasso")
    own_stopping_rule("skglm_lasso", tol, "ws_tol", ws_tol)
    _warm_up(skglm)
    m, n = A.shape
    M = np.asfortranarray(A)
    model = skglm.Lasso(alpha=sklearn_alpha(tau, m), max_iter=max_iter, max_epochs=max_epochs,
                        p0=p0, tol=ws_tol, fit_intercept=False, ws_strategy=ws_strategy)
    tally = _Columns(n)
    with warnings.catch_warnings(), _counted(anderson, tally):
        warnings.simplefilter("ignore", exceptions.ConvergenceWarning)
        model.fit(M, y)
    w = np.asarray(model.coef_, dtype=float).reshape(-1)
    outer = int(np.ravel(model.n_iter_)[0]) if np.ndim(model.n_iter_) else int(model.n_iter_)
    violation = _violation(M, y, w, model.alpha)
    return Result(w, iterations=outer, converged=violation <= ws_tol,
                  message=f"{tally.epochs} epochs in {outer} working sets; optimality "
                          f"violation {violation:.3g}",
                  products=tally.products + 1,
                  info={"epochs": tally.epochs, "violation": violation, "ws_tol": ws_tol,
                        "max_epochs": max_epochs, "p0": p0, "ws_strategy": ws_strategy})
