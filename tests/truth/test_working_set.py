"""truth.working_set: restricted LASSO solves on few columns, proven on all of them."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.fft

import benchharness as bh
from benchharness.truth.restricted import compress_rows

from .conftest import TOL, rel


@pytest.mark.parametrize("complex_", [False, True])
def test_compressed_rows_keep_the_least_squares_objective_up_to_a_constant(complex_):
    rng = np.random.default_rng(0)
    shape = (300, 12)
    A = rng.standard_normal(shape) + (1j * rng.standard_normal(shape) if complex_ else 0)
    y = rng.standard_normal(300) + (1j * rng.standard_normal(300) if complex_ else 0)
    rows = compress_rows(A, y)
    R, c = rows.B, rows.c
    assert R.shape == (12, 12) and c.shape == (12,)
    # ||A x - y||^2 - ||R x - c||^2 is the same constant for every x: ||y||^2 - ||c||^2
    const = np.linalg.norm(y) ** 2 - np.linalg.norm(c) ** 2
    for _ in range(3):
        x = rng.standard_normal(12) + (1j * rng.standard_normal(12) if complex_ else 0)
        gap = np.linalg.norm(A @ x - y) ** 2 - np.linalg.norm(R @ x - c) ** 2
        assert gap == pytest.approx(const, rel=1e-12)
    # ... and the constant is the squared norm of the residual it keeps
    assert np.linalg.norm(rows.residual) ** 2 == pytest.approx(const, rel=1e-10)
    # wide blocks are left as they are (nothing to compress)
    wide = A[:10]
    w = compress_rows(wide, y[:10])
    assert w.B is wide and np.array_equal(w.c, y[:10]) and w.basis is None


@pytest.mark.parametrize("complex_", [False, True])
def test_the_compression_residual_catches_a_y_outside_the_range_of_the_block(complex_):
    rng = np.random.default_rng(3)
    m, k = 40, 6
    AW = rng.standard_normal((m, k)) + (1j * rng.standard_normal((m, k)) if complex_ else 0)
    x = rng.standard_normal(k)
    inside = AW @ x
    # a direction orthogonal to the range of A_W, built here by least squares
    z = rng.standard_normal(m) + (1j * rng.standard_normal(m) if complex_ else 0)
    outside = z - AW @ np.linalg.lstsq(AW, z, rcond=None)[0]
    assert compress_rows(AW, inside).residual_norm(inside) <= 1e-14
    y = inside + 1e-3 * outside / np.linalg.norm(outside) * np.linalg.norm(inside)
    rows = compress_rows(AW, y)
    assert rows.residual_norm(y) == pytest.approx(1e-3 / np.sqrt(1 + 1e-6), rel=1e-8)
    # the residual is that direction: orthogonal to every column of A_W
    assert np.max(np.abs(AW.conj().T @ rows.residual)) <= 1e-12 * np.linalg.norm(y)
    # a rank-deficient block (a repeated column) is compressed to its range by the SVD
    dup = np.hstack([AW, AW[:, :1]])
    rows_dup = compress_rows(dup, y)
    assert rows_dup.rank == k
    assert rows_dup.residual_norm(y) == pytest.approx(rows.residual_norm(y), rel=1e-8)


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
