"""A peer's operator applies A only through the counted view: nothing inside it to bypass."""

from __future__ import annotations

import numpy as np

from benchharness.algorithms.peers.operator import explicit_matrix, peer_operator
from benchharness.algorithms.products import counting


def test_peer_operator_counts_every_product_and_holds_no_matrix(bp_complex):
    view, counter = counting(bp_complex)
    op = peer_operator(view)
    x = np.ones(bp_complex.n, complex)
    r = np.ones(bp_complex.m, complex)
    np.testing.assert_allclose(op.matvec(x), bp_complex.A @ x)
    np.testing.assert_allclose(op.rmatvec(r), bp_complex.A.conj().T @ r)
    np.testing.assert_allclose(op.matmat(np.ones((bp_complex.n, 3))), bp_complex.A @ np.ones(
        (bp_complex.n, 3)))
    assert (counter.forward, counter.adjoint) == (4, 1)
    held = [v for v in vars(op).values() if isinstance(v, np.ndarray) and v.ndim == 2]
    assert held == []


def test_explicit_matrix_of_an_operator_counts_its_columns():
    import benchharness as bh

    p = bh.instances.make("partial_dct", m=16, n=64, k=2, seed=0)
    view, counter = counting(p)
    A = explicit_matrix(view)
    assert A.shape == (16, 64) and counter.products == 64
    np.testing.assert_allclose(A @ p.x_true, p.matvec(p.x_true), atol=1e-12)
