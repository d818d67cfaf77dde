"""The deferred rows of a history: copies of a batch's iterates kept to be measured together.

On a small iterate the ten or so numpy calls that measure one history row cost about a
third of the iteration's two products; on a block of rows they are made a few times for
all of them (:mod:`.history`, Deferred rows, says when rows are deferred and when the
block is measured). This module only keeps the copies.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["DeferredRows", "Block"]


class Block(NamedTuple):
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
        self._iterations = np.empty(0, dtype=np.int64)
        self._residual_norms = np.empty(0)
        self._scheduled = np.empty(0, dtype=bool)
        self._used = 0

    def fits(self, X: np.ndarray) -> bool:
        """Whether X has the shape and dtype of the rows kept (any X when none is kept yet
        and the buffers are made for it by :meth:`reset`)."""
        return self._iterates.shape[1:] == X.shape and self._iterates.dtype == X.dtype

    def reset(self, X: np.ndarray, rows: int, max_bytes: int) -> None:
        """Empty buffers for iterates like X: ``rows`` of them, fewer if they would hold
        more than ``max_bytes``. Rows still kept are dropped: take them first."""
        rows = max(1, min(rows, max_bytes // max(X.nbytes, 1)))
        self._iterates = np.empty((rows, *X.shape), dtype=X.dtype)
        self._iterations = np.zeros(rows, dtype=np.int64)
        self._residual_norms = np.zeros((rows, X.shape[1]))
        self._scheduled = np.zeros(rows, dtype=bool)
        self._used = 0

    def add(self, iteration: int, X: np.ndarray, residual_norm: np.ndarray,
            scheduled: bool) -> bool:
        """Keep a copy of X (which :meth:`fits`); True when the buffers are full."""
        u = self._used
        self._iterates[u] = X
        self._iterations[u] = iteration
        self._residual_norms[u] = residual_norm
        self._scheduled[u] = scheduled
        self._used = u + 1
        return self._used == self._iterates.shape[0]

    def take(self) -> Block | None:
        """The rows kept (views of the buffers, valid until the next :meth:`add`), and
        none kept afterwards; None when there are none."""
        b, self._used = self._used, 0
        if not b:
            return None
        return Block(self._iterates[:b], self._iterations[:b], self._residual_norms[:b],
                     self._scheduled[:b])
