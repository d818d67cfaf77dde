"""ISTA written as a plugin before the batch owned the live-column state: its own loop,
``observe``, the subsetting by hand and the problem's own products (the old contract of
docs/algorithms.md, which must keep running)."""

from __future__ import annotations

from typing import Any

from benchharness.algorithms import DEFAULT_MAX_ITER, DEFAULT_TOL, TauBatch, Trace, lipschitz
from benchharness.algorithms.prox import expand_thresholds, soft_threshold_positive


def old_style_ista(problem: Any, taus: Any, *, max_iter: int = DEFAULT_MAX_ITER,
                   tol: float = DEFAULT_TOL, references: Any = None) -> list[Trace]:
    """ISTA at h = 1/L, the way a plugin was written before ``batch.steps``."""
    h = 1.0 / lipschitz(problem)
    batch = TauBatch(problem, taus, algorithm="old_style_ista", objective="lasso",
                     max_iter=max_iter, tol=tol, references=references)
    y = problem.y[:, None]
    threshold = expand_thresholds(h * batch.tau, problem.n)
    X = batch.zeros(problem.n)
    X_prev = X
    AX = batch.zeros(problem.m)
    while True:
        R = y - AX
        keep = batch.observe(X, R, X_prev)
        if batch.done:
            break
        if keep is not None:
            X, R, threshold = X[:, keep], R[:, keep], threshold[..., keep]
        G = batch.adjoint_y() if batch.iteration == 1 else problem.rmatvec(R)
        G *= h
        G += X
        X_prev = X
        X = soft_threshold_positive(G, threshold, out=G)
        AX = problem.matvec(X)
    traces = batch.traces()
    for t in traces:
        t.info["written"] = "old style"  # old plugins mutated info; still allowed
    return traces
