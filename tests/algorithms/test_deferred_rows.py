"""The deferred rows' buffers: room by rows and bytes, full when the last row is added,
taken oldest first, empty after a take."""

from __future__ import annotations

import numpy as np

from benchharness.algorithms.deferred_rows import DeferredRows


def test_rows_come_back_in_order_and_the_buffers_are_full_at_the_last():
    rows = DeferredRows()
    X = np.arange(6.0).reshape(3, 2)
    assert not rows.fits(X)
    rows.reset(X, rows=3, max_bytes=2**20)
    assert rows.fits(X) and not rows.fits(X.astype(complex)) and not rows.fits(X[:2])
    assert [rows.add(it, X + it, np.array([it, -it]), it % 2 == 0) for it in (1, 2, 3)] == [
        False, False, True]
    block = rows.take()
    assert block is not None
    np.testing.assert_array_equal(block.iterates, np.stack([X + 1, X + 2, X + 3]))
    assert block.iterations.tolist() == [1, 2, 3]
    assert block.residual_norms.tolist() == [[1, -1], [2, -2], [3, -3]]
    assert block.scheduled.tolist() == [False, True, False]
    assert rows.take() is None


def test_a_copy_is_kept_not_the_array_and_bytes_bound_the_rows():
    rows = DeferredRows()
    X = np.ones((4, 1))
    rows.reset(X, rows=64, max_bytes=2 * X.nbytes)  # room for two rows only
    assert not rows.add(1, X, np.zeros(1), True)
    X[:] = 7.0
    assert rows.add(2, X, np.zeros(1), True)
    block = rows.take()
    assert block is not None
    assert block.iterates[:, 0, 0].tolist() == [1.0, 7.0]
    rows.reset(X, rows=64, max_bytes=1)  # never fewer than one row
    assert rows.add(3, X, np.zeros(1), False)
