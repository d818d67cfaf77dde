"""column_norms on every route (one BLAS dot, the (n, k) einsum, column by column from
COLUMNWISE_MIN_ROWS rows), real and complex, C and F order: the norms of numpy's own
linalg.norm, to round-off."""

from __future__ import annotations

import numpy as np
import pytest

from benchharness.algorithms.norms import BLAS_DOT_MAX, COLUMNWISE_MIN_ROWS, column_norms


@pytest.mark.parametrize("rows", [90, COLUMNWISE_MIN_ROWS - 1, COLUMNWISE_MIN_ROWS,
                                  BLAS_DOT_MAX + 1])
@pytest.mark.parametrize("k", [1, 3])
@pytest.mark.parametrize("kind", ["real", "complex"])
@pytest.mark.parametrize("order", ["C", "F"])
def test_column_norms_are_those_of_linalg_norm(rows, k, kind, order):
    rng = np.random.default_rng(rows + k)
    X = rng.standard_normal((rows, k))
    if kind == "complex":
        X = X + 1j * rng.standard_normal((rows, k))
    X = np.asarray(X, order=order)
    X[rows // 2:, -1] = 0.0  # a column half zero, and one column entirely zero below
    if k > 1:
        X[:, 0] = 0.0
    got = column_norms(X)
    assert got.shape == (k,)
    np.testing.assert_allclose(got, np.linalg.norm(X, axis=0), rtol=1e-14, atol=0)


def test_non_finite_entries_reach_the_norm():
    """The stop test and the divergence check rely on a NaN or inf showing in the norm."""
    X = np.zeros((COLUMNWISE_MIN_ROWS, 2))
    X[3, 0], X[5, 1] = np.nan, np.inf
    got = column_norms(X)
    assert np.isnan(got[0]) and got[1] == np.inf
