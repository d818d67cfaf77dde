"""skglm's adapter: the exact LASSO minimizer, and its column work counted."""

from __future__ import annotations

import math

import pytest

import benchharness as bh

# the first skglm fit in a process compiles its numba kernels (about 12 s)
pytestmark = pytest.mark.slow


def test_skglm_reaches_the_certified_lasso_minimizer(lasso_real, rel):
    t = bh.solve(lasso_real, "skglm_lasso", tau=lasso_real.meta["lam"], ws_tol=1e-14)
    assert t.status == "converged" and rel(t.x, lasso_real.x_true) < 1e-8


def test_skglm_products_count_its_epochs(lasso_real):
    """Each epoch on a working set of at least p0 = 10 columns reads and writes them: the
    count is at least 2 * 10 * epochs / n, plus one gradient over all columns per outer
    iteration and A^T y."""
    t = bh.solve(lasso_real, "skglm_lasso", tau=lasso_real.meta["lam"], ws_tol=1e-14)
    epochs, n = t.info["epochs"], lasso_real.n
    assert epochs > 0
    assert t.products >= math.ceil((2 * 10 * epochs + t.iterations * n) / n) + 1


def test_skglm_stops_at_max_iter(lasso_real):
    t = bh.solve(lasso_real, "skglm_lasso", tau=lasso_real.meta["lam"], ws_tol=1e-30,
                 max_iter=1, max_epochs=1)
    assert t.status == "max_iter"
