"""FISTA with adaptive restart, written as a benchharness plugin.

Use it from a case file with ``function = "fista_restart:fista_restart"`` (this folder
on ``PYTHONPATH``), or from Python::

    import benchharness as bh
    trace = bh.solve(problem, "fista_restart:fista_restart", alpha=0.1)

It has the common signature ``fn(problem, taus, *, max_iter, tol, references,
**settings) -> list[Trace]`` and reuses the package's batching, stopping and recording
(:class:`benchharness.algorithms.TauBatch`), so its traces are measured exactly like
the built-in methods'. The loop is written the built-ins' way: the batch forms ``A x_k``
and the residual, judges the iterate, narrows the per-column state to the columns that go
on (``batch.live``) and counts the products; the plugin writes only the iteration.
"""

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
    batch = TauBatch(problem, taus, algorithm="fista_restart", objective="lasso",
                     max_iter=max_iter, tol=tol, references=references,
                     info={"step": h, "restart": restart})
    # the per-column state: the batch narrows it as columns stop
    s = batch.live(X=batch.zeros(problem.n), Xi=batch.zeros(problem.n),
                   AX_prev=batch.zeros(problem.m), t=np.ones(batch.k),
                   F_prev=np.full(batch.k, np.inf))
    restarts = np.zeros(batch.k, dtype=np.int64)  # per original column
    for R in batch.steps(s):  # R = y - A x_k; s.AX = A x_k, s.X_prev = x_{k-1}
        beta = np.zeros(s.X.shape[1])  # xi_1 = x_0
        if batch.iteration > 1:
            if restart == "gradient":
                again = np.real(np.sum(np.conj(s.Xi - s.X) * (s.X - s.X_prev), axis=0)) > 0
            else:
                F = s.tau * np.abs(s.X).sum(axis=0) + 0.5 * np.linalg.norm(R, axis=0) ** 2
                again = F > s.F_prev
                s.F_prev = F
            s.t[again] = 1.0
            restarts[batch.active[again]] += 1
            t_next = (1.0 + np.sqrt(1.0 + 4.0 * s.t * s.t)) / 2.0
            beta = (s.t - 1.0) / t_next
            s.t = t_next
        s.Xi = s.X + beta * (s.X - s.X_prev)
        G = batch.adjoint(R - beta * (s.AX - s.AX_prev))  # A^*(y - A xi)
        s.AX_prev = s.AX
        s.X = soft_threshold(s.Xi + h * G, h * s.tau)
    return batch.traces(extra_info=lambda j: {"restarts": int(restarts[j])})


fista_restart.solves = "lasso"  # type: ignore[attr-defined]

if __name__ == "__main__":  # a quick demonstration: python examples/fista_restart.py
    import benchharness as bh

    p = bh.instances.make("gaussian", seed=0, m=60, n=200, k=6)
    for name in ("fista", "fista_restart:fista_restart"):
        tr = bh.solve(p, name, alpha=0.05, max_iter=3000, tol=1e-12)
        print(f"{name:30s} {tr.status:10s} {tr.iterations:5d} iterations")
