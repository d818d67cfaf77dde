"""The deferred rows of a history: copies of a batch's iterates kept to be measured together.

On a small iterate the ten or so numpy calls that measure one history row cost about a
third of the iteration's two products; on a block of rows they are made a few times for
all of them (:mod:`.history`, Deferred rows, says when rows are deferred and when the
block is measured). This module only keeps the copies.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["DeferredRows", "DeferredBlock"]


class DeferredBlock(NamedTuple):
    """The rows taken from :class:`DeferredRows`, oldest first: the iterates (b, n, k),
    their iterations (b,), their residual norms (b, k) and whether each is a scheduled
    history row (b,) (else it is kept for its errors only)."""

    iterates: np.ndarray
    iterations: np.ndarray
    residual_norms: np.ndarray
    scheduled: np.ndarray


class DeferredRows:
    """Copies of (n, k) iterates of one shape and dtype, as many as :meth:`reset` made
    room for."""

    def __init__(self) -> None:
        self._iterates = np.empty((0, 0))
        # the rest in Python lists: an item set in a numpy array costs more than the
        # append, at every iteration
        self._iterations: list[int] = []
        self._residual_norms: list[np.ndarray] = []
        self._scheduled: list[bool] = []

    def fits(self, X: np.ndarray) -> bool:
        """Whether X has the shape and dtype of the rows kept (any X when none is kept yet
        and the buffers are made for it by :meth:`reset`)."""
        return self._iterates.shape[1:] == X.shape and self._iterates.dtype == X.dtype

    def reset(self, X: np.ndarray, rows: int, max_bytes: int) -> None:
        """Empty buffers for iterates like X: ``rows`` of them, fewer if they would hold
        more than ``max_bytes``. Rows still kept are dropped: take them first."""
        rows = max(1, min(rows, max_bytes // max(X.nbytes, 1)))
        self._iterates = np.empty((rows, *X.shape), dtype=X.dtype)
        self._drop()

    def add(self, iteration: int, X: np.ndarray, residual_norm: np.ndarray,
            scheduled: bool) -> bool:
        """Keep a copy of X (which :meth:`fits`) and of its residual norms (k,); True
        when the buffers are full."""
        u = len(self._iterations)
        self._iterates[u] = X
        self._iterations.append(iteration)
        self._residual_norms.append(residual_norm.copy())
        self._scheduled.append(scheduled)
        return u + 1 == self._iterates.shape[0]

    def take(self) -> DeferredBlock | None:
        """The rows kept (views of the buffers, valid until the next :meth:`add`), and
        none kept afterwards; None when there are none."""
        b = len(self._iterations)
        if not b:
            return None
        block = DeferredBlock(self._iterates[:b], np.array(self._iterations, dtype=np.int64),
                      np.array(self._residual_norms, dtype=float),
                      np.array(self._scheduled, dtype=bool))
        self._drop()
        return block

    def _drop(self) -> None:
        self._iterations, self._residual_norms, self._scheduled = [], [], []
