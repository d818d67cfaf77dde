"""The example plugin as it was written before the batch owned the live-column state (its own
loop, ``observe`` and subsetting by hand): the old plugin contract, kept running."""

from __future__ import annotations

from typing import Any

import numpy as np

from benchharness.algorithms import (
    DEFAULT_MAX_ITER,
    DEFAULT_TOL,
    TauBatch,
    Trace,
    lipschitz,
    soft_threshold,
)
from benchharness.errors import InvalidParameter

__all__ = ["fista_restart"]

RESTARTS = ("gradient", "function")


def fista_restart(
    problem: Any,
    taus: Any,
    *,
    max_iter: int = DEFAULT_MAX_ITER,
    tol: float = DEFAULT_TOL,
    references: Any = None,
    restart: str = "gradient",
) -> list[Trace]:
    """FISTA with adaptive restart of the momentum (O'Donoghue and Candes), for the LASSO.

    Parameters
    ----------
    problem : Problem
    taus : array_like of shape (k,)
        Absolute tau values, one batch; each column restarts on its own.
    max_iter, tol, references
        As for every method (see ``benchharness.algorithms``).
    restart : {"gradient", "function"}
        ``gradient``: restart when ``Re <xi_k - x_k, x_k - x_{k-1}> > 0`` (the step
        went against the generalized gradient); ``function``: restart when
        ``F(x_k) > F(x_{k-1})``.

    Returns
    -------
    list of Trace
        ``info["restarts"]`` counts each column's restarts.

    Notes
    -----
    FISTA [2]_ with step ``h = 1/L``; a restart sets ``t_k = 1``, so that the next
    extrapolation ``xi_{k+1} = x_k + (t_k - 1)/t_{k+1} (x_k - x_{k-1})`` is ``x_k``.
    On LASSO problems that are strongly convex on the solution's support, restarting
    recovers linear convergence [1]_.

    References
    ----------
    .. [1] B. O'Donoghue, E. Candes, "Adaptive restart for accelerated gradient
       schemes", Found. Comput. Math. 15 (2015).
    .. [2] A. Beck, M. Teboulle, "A fast iterative shrinkage-thresholding algorithm for
       linear inverse problems", SIAM J. Imaging Sci. 2 (2009).
    """
    if restart not in RESTARTS:
        raise InvalidParameter(f"restart must be one of {', '.join(RESTARTS)}, got {restart!r}")
    h = 1.0 / lipschitz(problem)
    batch = TauBatch(problem, taus, algorithm="old_style_fista_restart", objective="lasso",
                     max_iter=max_iter, tol=tol, references=references,
                     info={"step": h, "restart": restart})
    y = problem.y[:, None]
    threshold = h * batch.tau
    X = batch.zeros(problem.n)
    X_prev, Xi = X, X
    AX = batch.zeros(problem.m)
    AX_prev = AX
    t = np.ones(batch.k)
    F_prev = np.full(batch.k, np.inf)
    restarts = np.zeros(batch.k, dtype=np.int64)  # per original column
    while True:
        R = y - AX
        keep = batch.observe(X, R, X_prev)
        if batch.done:
            break
        if keep is not None:
            X, X_prev, Xi, R = X[:, keep], X_prev[:, keep], Xi[:, keep], R[:, keep]
            AX, AX_prev = AX[:, keep], AX_prev[:, keep]
            threshold, t, F_prev = threshold[keep], t[keep], F_prev[keep]
        if batch.iteration > 1:
            if restart == "gradient":
                again = np.real(np.sum(np.conj(Xi - X) * (X - X_prev), axis=0)) > 0
            else:
                F = batch.tau * np.abs(X).sum(axis=0) + 0.5 * np.linalg.norm(R, axis=0) ** 2
                again = F > F_prev
                F_prev = F
            t[again] = 1.0
            restarts[batch.active[again]] += 1
            t_next = (1.0 + np.sqrt(1.0 + 4.0 * t * t)) / 2.0
            beta = (t - 1.0) / t_next
            t = t_next
        else:  # xi_1 = x_0
            beta = np.zeros(X.shape[1])
        Xi = X + beta * (X - X_prev)
        G = problem.rmatvec(R - beta * (AX - AX_prev))  # A^*(y - A xi)
        X_prev, AX_prev = X, AX
        X = soft_threshold(Xi + h * G, threshold)
        AX = problem.matvec(X)
    traces = batch.traces()
    for j, trace in enumerate(traces):
        trace.info["restarts"] = int(restarts[j])
    return traces


fista_restart.solves = "lasso"  # type: ignore[attr-defined]

