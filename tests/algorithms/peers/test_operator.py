"""A peer's operator applies A only through the counted view: nothing inside it to bypass."""

from __future__ import annotations

import numpy as np

from benchharness.algorithms.peers.operator import peer_operator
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
