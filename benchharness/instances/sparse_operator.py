"""A scipy.sparse matrix as an operator: products through scipy.sparse, never densified.

A file's sparse A (a MATLAB sparse matrix, say) is kept as it is: a dense copy of a
10^5 x 10^6 matrix with 10^7 nonzeros would take 800 GB where its CSR arrays take
120 MB. Products cost O(nnz); the adjoint is the conjugate transpose, stored once in
CSR as well so that ``A^* r`` is a row-wise product too.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse
from scipy.sparse.linalg import LinearOperator

__all__ = ["SparseMatrix"]


class SparseMatrix(LinearOperator):
    """The operator ``x -> S x`` of a sparse matrix S, adjoint ``r -> S^* r``.

    ``columns(cols)`` gives the dense block ``S[:, cols]`` from the matrix itself
    (the truth's restricted solves read columns of A), not from unit-vector products.
    """

    def __init__(self, matrix: Any) -> None:
        S = scipy.sparse.csr_matrix(matrix)
        dtype = np.complex128 if np.iscomplexobj(S.data) else np.float64
        S = S.astype(dtype)
        S.sum_duplicates()
        self.matrix = S
        self._H = S.conj().T.tocsr() if dtype == np.complex128 else S.T.tocsr()
        self._csc = S.tocsc()
        super().__init__(dtype=np.dtype(dtype), shape=S.shape)

    @property
    def nnz(self) -> int:
        return int(self.matrix.nnz)

    def columns(self, cols: np.ndarray) -> np.ndarray:
        """The dense block ``S[:, cols]`` (m x len(cols))."""
        return np.asarray(self._csc[:, np.asarray(cols, dtype=np.int64)].toarray())

    def column_norms(self) -> np.ndarray:
        """``||S[:, j]||_2`` for every column."""
        sq = self._csc.multiply(self._csc.conj()).real if self.dtype.kind == "c" \
            else self._csc.multiply(self._csc)
        return np.sqrt(np.asarray(sq.sum(axis=0)).ravel())

    def _matmat(self, X: np.ndarray) -> np.ndarray:
        return np.asarray(self.matrix @ X)

    def _rmatmat(self, Y: np.ndarray) -> np.ndarray:
        return np.asarray(self._H @ Y)

    def _matvec(self, x: np.ndarray) -> np.ndarray:
        return np.asarray(self.matrix @ np.reshape(x, -1))

    def _rmatvec(self, y: np.ndarray) -> np.ndarray:
        return np.asarray(self._H @ np.reshape(y, -1))
