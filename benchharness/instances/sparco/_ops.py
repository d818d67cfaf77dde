"""The base of the Sparco operators: products of one vector are block products of one column."""

from __future__ import annotations

import numpy as np
from scipy.sparse.linalg import LinearOperator

__all__ = ["Operator"]


class Operator(LinearOperator):
    """A LinearOperator defined by ``_matmat`` and ``_rmatmat`` on (n, k) blocks."""

    def _matvec(self, x: np.ndarray) -> np.ndarray:
        return self._matmat(np.reshape(x, (-1, 1)))[:, 0]

    def _rmatvec(self, y: np.ndarray) -> np.ndarray:
        return self._rmatmat(np.reshape(y, (-1, 1)))[:, 0]
