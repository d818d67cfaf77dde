"""truth.working_set: restricted LASSO solves on few columns, proven on all of them."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.fft

import benchharness as bh
from benchharness.truth.working_set import compress_rows

from .conftest import TOL, rel


@pytest.mark.parametrize("complex_", [False, True])
def test_compressed_rows_keep_the_least_squares_objective_up_to_a_constant(complex_):
    rng = np.random.default_rng(0)
    shape = (300, 12)
    A = rng.standard_normal(shape) + (1j * rng.standard_normal(shape) if complex_ else 0)
    y = rng.standard_normal(300) + (1j * rng.standard_normal(300) if complex_ else 0)
    R, c = compress_rows(A, y)
    assert R.shape == (12, 12) and c.shape == (12,)
    # ||A x - y||^2 - ||R x - c||^2 is the same constant for every x: ||y||^2 - ||c||^2
    const = np.linalg.norm(y) ** 2 - np.linalg.norm(c) ** 2
    for _ in range(3):
        x = rng.standard_normal(12) + (1j * rng.standard_normal(12) if complex_ else 0)
        gap = np.linalg.norm(A @ x - y) ** 2 - np.linalg.norm(R @ x - c) ** 2
        assert gap == pytest.approx(const, rel=1e-12)
    # wide blocks are left as they are (nothing to compress)
    wide = A[:10]
    W, yw = compress_rows(wide, y[:10])
    assert W is wide and np.array_equal(yw, y[:10])


def test_planted_lasso_on_a_large_partial_dct_is_certified_without_a_dense_solve():
    """A certified_lasso instance on the DCT operator, m = 4000 x n = 2^17 (5e8 entries,
    far past the dense limit): the restricted solves on compressed rows and the
    closed-form columns give the planted x, checked here with the transform itself."""
    p = bh.instances.make("certified_lasso", seed=3, matrix="partial_dct", m=4000, n=2**17,
                          k=20, lam=0.05)
    assert p.is_operator and p.m * p.n > bh.truth.DENSE_LIMIT
    [t] = bh.truth.lasso(p, [p.meta["lam"]], cache=False)
    assert t.status == "certified", t.message
    assert t.info["operator"] is True
    assert rel(t.x, p.x_true) <= TOL["planted"]
    # KKT with an independent transform: A = rows of the orthonormal DCT-II
    rows = np.asarray(p.meta["rows"])
    full = np.zeros(p.n)
    full[rows] = p.y - scipy.fft.dct(t.x, type=2, norm="ortho")[rows]
    g = scipy.fft.idct(full, type=2, norm="ortho")
    S = np.flatnonzero(t.x)
    assert np.max(np.abs(g[S] - t.tau * np.sign(t.x[S]))) <= 1e-9 * t.tau
    assert np.max(np.abs(np.delete(g, S))) < t.tau
