"""column_norms on every route (one BLAS dot, the (n, k) einsum, column by column from
COLUMNWISE_MIN_ROWS rows), real and complex, C and F order: the norms of numpy's own
linalg.norm, to round-off; relative_norms: the quotient of those norms, bit for bit on
both of its routes, at its edges too (0 / 0, overflow, NaN)."""

from __future__ import annotations

import numpy as np
import pytest

from benchharness.algorithms.norms import (
    BLAS_DOT_MAX,
    COLUMNWISE_MIN_ROWS,
    TINY,
    column_norms,
    relative_norms,
)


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


def _quotient(D, X):
    """The relative change as numpy's arrays give it: the reference of both routes."""
    with np.errstate(over="ignore"):
        return column_norms(D) / np.maximum(column_norms(X), TINY)


@pytest.mark.parametrize("kind", ["real", "complex"])
@pytest.mark.parametrize("case", ["random", "both zero", "x zero", "overflow", "nan in d",
                                  "nan in x"])
def test_relative_norms_are_the_quotient_of_the_column_norms(kind, case):
    """numpy's quotient of the column norms bit for bit, without a warning: one column
    (its one dot product) and two (the einsum's norms, the same to round-off); and the
    edges' values."""
    rng = np.random.default_rng(7)
    D, X = rng.standard_normal((2, 90, 1))
    if kind == "complex":
        D, X = D + 1j * rng.standard_normal((90, 1)), X + 1j * rng.standard_normal((90, 1))
    if case in ("both zero", "x zero"):
        X[:] = 0.0
    if case == "both zero":
        D[:] = 0.0
    if case == "overflow":  # the quotient overflows, not the squares of D's norm
        D *= 1e150
        X *= 1e-160
    if case == "nan in d":
        D[4] = np.nan
    if case == "nan in x":
        X[4] = np.nan
    D2, X2 = np.hstack([D, D]), np.hstack([X, X])  # not the one-dot route
    with np.errstate(all="raise"):
        one = relative_norms(D, X)
        wide = relative_norms(D2, X2)
    assert one.shape == (1,) and wide.shape == (2,)
    assert one.tobytes() == _quotient(D, X).tobytes()
    assert wide.tobytes() == _quotient(D2, X2).tobytes()
    np.testing.assert_allclose(wide, [one[0]] * 2, rtol=1e-14, atol=0)
    want = {"both zero": 0.0, "x zero": np.inf, "overflow": np.inf}
    if case in want:
        assert one[0] == want[case]
    assert np.isnan(one[0]) == case.startswith("nan")


@pytest.mark.parametrize("kind", ["real", "complex"])
def test_a_norm_past_overflow_is_inf_on_every_route(kind):
    """A complex dot product past the largest float is NaN (inf - inf in its imaginary
    part's sum); the one-dot route then takes the einsum's way, so one column and two
    give inf alike, and a NaN entry stays NaN."""
    x = np.full((90, 1), 1e200)
    if kind == "complex":
        x = x * (1 + 1j)
    assert column_norms(x)[0] == np.inf == column_norms(np.hstack([x, x]))[1]
    assert relative_norms(x, np.ones((90, 1)))[0] == np.inf
    x[3] = np.nan
    assert np.isnan(column_norms(x)[0]) and np.isnan(relative_norms(x, x)[0])
