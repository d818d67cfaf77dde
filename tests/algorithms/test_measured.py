"""The A a user's solver receives: every product form against the dense matrix built here,
each counted by the columns it applies and on the right side, and taking the entries
marked."""

from __future__ import annotations

import numpy as np
import pytest

import benchharness as bh
from benchharness.algorithms import MeasuredMatrix, ProductCounter


def _problems():
    rng = np.random.default_rng(3)
    A = rng.standard_normal((6, 9))
    C = A + 1j * rng.standard_normal((6, 9))
    dct = bh.instances.make("partial_dct", seed=0, m=8, n=32, k=2)
    return {"real": (bh.Problem(A, A[:, 0]), A), "complex": (bh.Problem(C, C[:, 0]), C),
            "operator": (dct, dct.dense())}


@pytest.mark.parametrize("kind", ["real", "complex", "operator"])
def test_every_product_form_is_the_dense_one_and_counted(kind):
    p, M = _problems()[kind]
    counter = ProductCounter()
    A = MeasuredMatrix.of(p, counter)
    rng = np.random.default_rng(0)
    dt = M.dtype
    x = rng.standard_normal(p.n).astype(dt)
    X = rng.standard_normal((p.n, 3)).astype(dt)
    r = rng.standard_normal(p.m).astype(dt)
    R = rng.standard_normal((p.m, 2)).astype(dt)
    cases = [  # (computed, expected, forward columns, adjoint columns)
        (lambda: A @ x, M @ x, 1, 0),
        (lambda: A @ X, M @ X, 3, 0),
        (lambda: A.dot(x), M @ x, 1, 0),
        (lambda: A.matvec(x), M @ x, 1, 0),
        (lambda: A.matmat(X), M @ X, 3, 0),
        (lambda: A.H @ r, M.conj().T @ r, 0, 1),
        (lambda: A.conj().T @ R, M.conj().T @ R, 0, 2),
        (lambda: A.adjoint() @ r, M.conj().T @ r, 0, 1),
        (lambda: A.rmatvec(r), M.conj().T @ r, 0, 1),
        (lambda: A.rmatmat(R), M.conj().T @ R, 0, 2),
        (lambda: A.T @ r, M.T @ r, 0, 1),
        (lambda: A.conj() @ x, M.conj() @ x, 1, 0),
        (lambda: r @ A, r @ M, 0, 1),
        (lambda: R.T @ A, R.T @ M, 0, 2),
        (lambda: x @ A.T, x @ M.T, 1, 0),
        (lambda: A.aslinearoperator().rmatvec(r), M.conj().T @ r, 0, 1),
    ]
    for i, (computed, expected, fwd, adj) in enumerate(cases):
        before = (counter.forward, counter.adjoint)
        np.testing.assert_allclose(computed(), expected, rtol=1e-12, atol=1e-12,
                                   err_msg=str(i))
        assert (counter.forward - before[0], counter.adjoint - before[1]) == (fwd, adj), i
    assert A.shape == (p.m, p.n) and A.T.shape == (p.n, p.m) and A.dtype == M.dtype
    assert A.raw_access == ""


@pytest.mark.parametrize("kind", ["real", "operator"])
def test_taking_the_entries_is_marked_and_read_only(kind):
    p, M = _problems()[kind]
    counter = ProductCounter()
    A = MeasuredMatrix.of(p, counter)
    np.testing.assert_allclose(A[:, 2], M[:, 2], atol=1e-12)
    assert A.raw_access == "A[...]"
    dense = np.asarray(A)
    np.testing.assert_allclose(dense, M, atol=1e-12)
    assert A.raw_access == "A[...]"  # the first way they were taken out
    with pytest.raises(ValueError):
        dense[0, 0] = 1.0
    # an operator made explicit costs its n products, once
    assert counter.products == (p.n if p.is_operator else 0)


def test_a_wrong_shape_is_one_line():
    p, _ = _problems()["real"]
    A = MeasuredMatrix.of(p, ProductCounter())
    with pytest.raises(ValueError, match=r"a \(6, 9\) matrix cannot multiply an array of "
                                         r"shape \(6,\)"):
        A @ np.ones(6)
