"""Cyclic coordinate descent for the LASSO on the entries of A, with its products declared.

A solver that needs the matrix itself (``np.asarray(A)``) does products the harness
cannot see; rather than leave them uncounted (NA in the results) it states them:
``products=2`` per epoch, the usual convention for coordinate descent (each of the n
updates reads ``a_j^T r`` and writes ``r -= delta a_j``: one A and one A* product an
epoch). It hands the harness its residual with each iterate, so the history costs no
product either.

    import benchharness as bh
    from coordinate_descent import coordinate_descent   # with examples/ on PYTHONPATH
    p = bh.instances.make("gaussian", seed=0)
    t = bh.solve(p, coordinate_descent, alpha=0.1, max_iter=500)
"""

from __future__ import annotations

import numpy as np

import benchharness as bh


@bh.method(solves="lasso", products=2)
def coordinate_descent(A, y, tau, *, max_iter, callback):
    """Cyclic coordinate descent for the LASSO (real data), one epoch an iteration."""
    M = np.asarray(A)                        # the entries: products declared above
    if np.iscomplexobj(M):
        raise bh.errors.UnsupportedProblem("coordinate_descent solves real problems only")
    n = M.shape[1]
    squares = np.einsum("ij,ij->j", M, M)
    x = np.zeros(n)
    r = np.array(y, dtype=float)             # y - A x
    for _ in range(max_iter):
        for j in range(n):
            if squares[j] == 0.0:
                continue
            old = x[j]
            v = old + (M[:, j] @ r) / squares[j]
            x[j] = np.sign(v) * max(abs(v) - tau / squares[j], 0.0)
            if x[j] != old:
                r -= (x[j] - old) * M[:, j]
        if callback(x, residual=r):          # the harness's tol and max_iter decide
            break
    return x
