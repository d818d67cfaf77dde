import tracemalloc

import numpy as np
import pytest
import scipy.fft
from scipy.sparse.linalg import LinearOperator

import benchharness as bh
from benchharness import instances
from benchharness.errors import InvalidParameter

from ..tolerances import TOL

SMALL = [dict(m=12, n=40, k=3), dict(m=31, n=64, k=5, signal="sign"), dict(m=7, n=9, k=2)]


def _dct_matrix(n):
    return scipy.fft.dct(np.eye(n), axis=0, norm="ortho")  # column j = D e_j


@pytest.mark.parametrize("params", SMALL)
def test_rows_of_the_orthonormal_dct(params):
    p = instances.make("partial_dct", seed=2, **params)
    m, n = params["m"], params["n"]
    assert p.is_operator and isinstance(p.A, LinearOperator)
    assert p.shape == (m, n) and p.dtype == np.float64
    rows = p.meta["rows"]
    assert rows.shape == (m,) and np.all(np.diff(rows) > 0) and 0 <= rows[0] and rows[-1] < n
    np.testing.assert_allclose(p.dense(), _dct_matrix(n)[rows], rtol=0, atol=TOL["ulp"])
    assert p.rank == m
    np.testing.assert_allclose(p.norm, 1.0, rtol=TOL["norm"])


@pytest.mark.parametrize("params", SMALL)
def test_products_and_adjoint(params):
    p = instances.make("partial_dct", seed=0, **params)
    m, n = params["m"], params["n"]
    D = _dct_matrix(n)[p.meta["rows"]]
    rng = np.random.default_rng(1)
    x, y = rng.standard_normal(n), rng.standard_normal(m)
    X, Y = rng.standard_normal((n, 3)), rng.standard_normal((m, 4))
    np.testing.assert_allclose(p.A.matvec(x), D @ x, rtol=0, atol=TOL["roundoff"])
    np.testing.assert_allclose(p.A.rmatvec(y), D.T @ y, rtol=0, atol=TOL["roundoff"])
    np.testing.assert_allclose(p.A.matmat(X), D @ X, rtol=0, atol=TOL["roundoff"])
    np.testing.assert_allclose(p.A.rmatmat(Y), D.T @ Y, rtol=0, atol=TOL["roundoff"])
    np.testing.assert_allclose(p.matvec(X), D @ X, rtol=0, atol=TOL["roundoff"])
    np.testing.assert_allclose(p.A.H @ y, D.T @ y, rtol=0, atol=TOL["roundoff"])
    # <A x, y> = <x, A^T y>
    assert np.dot(p.A.matvec(x), y) == pytest.approx(np.dot(x, p.A.rmatvec(y)), rel=TOL["roundoff"])
    # complex vectors go through linearly (the operator is the real matrix D)
    z = x + 1j * rng.standard_normal(n)
    np.testing.assert_allclose(p.A.matvec(z), D @ z, rtol=0, atol=TOL["roundoff"])
    # orthonormal rows: A A^T = I
    np.testing.assert_allclose(p.A.matmat(p.A.rmatmat(np.eye(m))), np.eye(m), rtol=0,
                               atol=TOL["roundoff"])


@pytest.mark.parametrize("params", SMALL)
def test_data_and_determinism(params):
    p, q, r = (instances.make("partial_dct", seed=s, **params) for s in (4, 4, 5))
    np.testing.assert_allclose(p.b, p.A.matvec(p.x_true), rtol=0,
                               atol=TOL["data"] * np.linalg.norm(p.b))
    np.testing.assert_array_equal(p.y, p.b)
    assert np.count_nonzero(p.x_true) == params["k"]
    assert np.array_equal(p.meta["rows"], q.meta["rows"]) and p.y.tobytes() == q.y.tobytes()
    assert p.hash == q.hash
    assert p.y.tobytes() != r.y.tobytes() and p.hash != r.hash
    noisy = instances.make("partial_dct", seed=4, beta=0.2, **params)
    assert np.array_equal(noisy.meta["rows"], p.meta["rows"])
    assert noisy.x_true.tobytes() == p.x_true.tobytes()
    assert noisy.y.tobytes() != p.y.tobytes() and noisy.hash != p.hash


def test_large_n_without_forming_the_matrix():
    m, n = 4096, 2**17  # dense A would take 4 GiB
    tracemalloc.start()
    try:
        p = instances.make("partial_dct", seed=0, m=m, n=n, k=100)
        r = p.A.rmatvec(p.y)
        X = p.A.matmat(np.ones((n, 2)))
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 64 * 2**20  # a few length-n vectors, nowhere near m * n * 8 bytes
    assert r.shape == (n,) and X.shape == (m, 2)
    # adjointness at large n: <A^T y, x> = <y, A x> = ||y||^2 since y = A x at beta = 0
    assert np.dot(r, p.x_true) == pytest.approx(np.dot(p.y, p.y), rel=TOL["roundoff_operator"])


# ARPACK stopped with "error 3" on every seed at the first two sizes and on some at the
# last: all singular values of a row selection of an orthonormal transform are 1.
NORM_SIZES = [(2000, 10000), (20000, 100000), (100000, 1000000)]


@pytest.mark.parametrize(("m", "n"), NORM_SIZES)
@pytest.mark.parametrize("seed", [0, 1, 7])
def test_norm_is_one_stated_and_found(m, n, seed):
    p = instances.make("partial_dct", seed=seed, m=m, n=n, k=10)
    est = p.norm_estimate
    assert (est.value, est.method, est.rtol, est.products) == (1.0, "stated", 0.0, 1)
    # the same operator without the statement: Lanczos on A A^T = I stops after one step
    bare = bh.Problem(p.A, p.y)
    found = bare.norm_estimate
    assert found.method == "lanczos" and found.products == 2
    assert abs(found.value - 1.0) <= TOL["norm_lanczos"] and found.rtol <= TOL["norm_lanczos"]
    assert abs(found.value - 1.0) <= found.rtol


@pytest.mark.parametrize(
    ("params", "message"),
    [(dict(m=64, n=64), "m < n"), (dict(m=8, n=64, k=9), "k <= m"), (dict(n=1.5), "n must")],
)
def test_bad_parameters(params, message):
    with pytest.raises(InvalidParameter, match=message):
        instances.make("partial_dct", **params)


@pytest.mark.parametrize(("m", "n"), [(12, 40), (31, 64), (100000, 1000000)])
def test_columns_from_the_closed_form_equal_the_transform(m, n):
    p = instances.make("partial_dct", seed=3, m=m, n=n, k=2)
    cols = np.unique(np.r_[0, 1, n // 2, n - 2, n - 1])
    E = np.zeros((n, cols.size))
    E[cols, np.arange(cols.size)] = 1.0
    expected = scipy.fft.dct(E, type=2, norm="ortho", axis=0)[p.meta["rows"]]
    np.testing.assert_allclose(p.A.columns(cols), expected, rtol=0, atol=TOL["ulp"])


@pytest.mark.parametrize(("m", "n"), [(12, 40), (63, 64), (100000, 1000000)])
def test_column_norms_from_the_closed_form_are_the_columns_norms(m, n):
    """``column_norms()`` (the Gram diagonal's closed form) against the norms of the
    columns the transform gives, on every column of small operators and on both ends and
    the middle of 10^6; 63 of 64 rows draw row 0, whose ``c_0 = 1/sqrt(2)`` the closed
    form weighs apart."""
    p = instances.make("partial_dct", seed=3, m=m, n=n, k=2)
    assert (0 in p.meta["rows"]) == (m == 63)
    norms = p.A.column_norms()
    assert norms.shape == (n,)
    cols = np.arange(n) if n <= 64 else np.unique(np.r_[0, 1, n // 2, n - 2, n - 1])
    E = np.zeros((n, cols.size))
    E[cols, np.arange(cols.size)] = 1.0
    expected = np.linalg.norm(scipy.fft.dct(E, type=2, norm="ortho", axis=0)[p.meta["rows"]],
                              axis=0)
    # F comes from an FFT of length 2n: a few log2(n) ulps, as the transform's own columns
    np.testing.assert_allclose(norms[cols], expected, rtol=TOL["roundoff_operator"], atol=0)
