"""The operators Sparco builds its problems from, as Spot defines them, matrix-free.

Each is a :class:`scipy.sparse.linalg.LinearOperator` with products over blocks of
columns (``axis=0``) and the exact adjoint; their sums and products are the ones
Sparco forms (``[B1, B2]`` is :class:`Dictionary`, ``M * B`` scipy's operator
product). Spot's definitions, in its names:

``opDFT(n)``
    ``fft(x) / sqrt(n)``: the unitary DFT (:class:`DFT`).
``opDCT(n)``
    The orthonormal DCT-II (Spot's ``spot.utils.dct``, Octave's algorithm; equal to
    ``scipy.fft.dct(x, norm="ortho")``) (:class:`DCT`).
``opHeaviside(n, normalized)``
    ``cumsum(x)``: column j is 1 on rows j..n-1; normalized, divided by ``sqrt(n - j)``
    so that every column has unit norm (:class:`Heaviside`).
``opDirac(n)``
    The identity (:class:`Dirac`).
``opRestriction(n, idx)``
    ``x[idx]``; the adjoint scatters, adding where an index repeats (:class:`Restriction`).
``opConvolve(n, 1, kernel, 1, "truncated")``
    The first n entries of the linear convolution ``kernel * x``: the n x n lower
    triangular Toeplitz matrix with first column ``kernel`` (:class:`Convolution`).
``opHaar``, ``opWavelet``
    :mod:`.wavelet`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import scipy.fft
from scipy.sparse.linalg import LinearOperator

from ._ops import Operator

__all__ = ["DFT", "DCT", "Dirac", "Heaviside", "Restriction", "Convolution", "Dictionary",
           "Matrix", "Adjoint", "Product", "as_operator"]


class DFT(Operator):
    """Spot's ``opDFT(n)``: ``F x = fft(x) / sqrt(n)``, unitary; ``F^* = ifft * sqrt(n)``."""

    def __init__(self, n: int) -> None:
        super().__init__(dtype=np.dtype(np.complex128), shape=(int(n), int(n)))

    def _matmat(self, X: np.ndarray) -> np.ndarray:
        return scipy.fft.fft(X, axis=0, norm="ortho")

    def _rmatmat(self, Y: np.ndarray) -> np.ndarray:
        return scipy.fft.ifft(Y, axis=0, norm="ortho")


class DCT(Operator):
    """Spot's ``opDCT(n)``: the orthonormal DCT-II; its adjoint is its inverse.

    Real and imaginary parts of complex input are transformed alike (the transform is
    the real matrix it represents)."""

    def __init__(self, n: int) -> None:
        super().__init__(dtype=np.dtype(np.float64), shape=(int(n), int(n)))

    def _matmat(self, X: np.ndarray) -> np.ndarray:
        return scipy.fft.dct(X, type=2, norm="ortho", axis=0)

    def _rmatmat(self, Y: np.ndarray) -> np.ndarray:
        return scipy.fft.idct(Y, type=2, norm="ortho", axis=0)


class Heaviside(Operator):
    """Spot's ``opHeaviside(n, normalized)``: ``H x = cumsum(w * x)``, ``w_j = 1`` or, when
    normalized, ``1 / sqrt(n - j)`` (unit-norm columns).

    ``H^* r = w * reverse-cumsum(r)``; ``solve(b)`` is Spot's ``H \\ b``: the first
    difference of b divided by w (H is unit lower triangular up to the column scale).
    """

    def __init__(self, n: int, normalized: bool) -> None:
        n = int(n)
        self.normalized = bool(normalized)
        self.weights = 1.0 / np.sqrt(np.arange(n, 0, -1.0)) if normalized else np.ones(n)
        super().__init__(dtype=np.dtype(np.float64), shape=(n, n))

    def _matmat(self, X: np.ndarray) -> np.ndarray:
        return np.cumsum(self.weights[:, None] * X, axis=0)

    def _rmatmat(self, Y: np.ndarray) -> np.ndarray:
        tail = np.cumsum(Y[::-1], axis=0)[::-1]
        return self.weights[:, None] * tail

    def solve(self, b: np.ndarray) -> np.ndarray:
        """``H^{-1} b``, as Spot's ``divide``: ``x_0 = b_0 / w_0``,
        ``x_i = (b_i - b_{i-1}) / w_i``."""
        b = np.asarray(b)
        d = np.concatenate([b[:1], b[1:] - b[:-1]])
        return d / self.weights


class Dirac(Operator):
    """Spot's ``opDirac(n)``: the identity, the spike basis."""

    def __init__(self, n: int) -> None:
        super().__init__(dtype=np.dtype(np.float64), shape=(int(n), int(n)))

    def _matmat(self, X: np.ndarray) -> np.ndarray:
        return np.array(X, copy=True)

    def _rmatmat(self, Y: np.ndarray) -> np.ndarray:
        return np.array(Y, copy=True)


class Restriction(Operator):
    """Spot's ``opDirac(n)``
    The identity (:class:`Dirac`).
``opRestriction(n, idx)``: ``R x = x[idx]`` (idx 0-based here); the adjoint
    adds ``r_i`` into entry ``idx_i``, so a repeated index sums as Spot's sparse P does."""

    def __init__(self, n: int, idx: np.ndarray) -> None:
        self.idx = np.asarray(idx, dtype=np.int64)
        self.idx.setflags(write=False)
        self.unique = bool(np.unique(self.idx).size == self.idx.size)
        super().__init__(dtype=np.dtype(np.float64), shape=(self.idx.size, int(n)))

    def _matmat(self, X: np.ndarray) -> np.ndarray:
        return X[self.idx]

    def _rmatmat(self, Y: np.ndarray) -> np.ndarray:
        out = np.zeros((self.shape[1],) + Y.shape[1:], dtype=np.result_type(Y, np.float64))
        if self.unique:
            out[self.idx] = Y
        else:
            np.add.at(out, self.idx, Y)
        return out


class Convolution(Operator):
    """Spot's ``opConvolve(n, 1, kernel, 1, 'truncated')``: ``(kernel * x)[:n]``.

    ``C[i, j] = kernel[i - j]`` for ``0 <= i - j < len(kernel)``: n x n lower triangular
    Toeplitz. Products by FFT of length ``n + len(kernel) - 1``, as Spot computes them;
    the adjoint is the correlation ``C^T r [j] = sum_i kernel[i - j] r[i]``.
    """

    def __init__(self, n: int, kernel: np.ndarray) -> None:
        self.kernel = np.asarray(kernel, dtype=np.float64).ravel()
        self.kernel.setflags(write=False)
        n = int(n)
        self._length = n + self.kernel.size - 1
        self._fk = np.fft.rfft(self.kernel, self._length)
        super().__init__(dtype=np.dtype(np.float64), shape=(n, n))

    def _apply(self, X: np.ndarray, fk: np.ndarray) -> np.ndarray:
        n = self.shape[0]
        if np.iscomplexobj(X):
            return self._apply(X.real, fk) + 1j * self._apply(X.imag, fk)
        out = np.fft.irfft(fk[:, None] * np.fft.rfft(X, self._length, axis=0),
                           self._length, axis=0)
        return out[:n]

    def _matmat(self, X: np.ndarray) -> np.ndarray:
        return self._apply(X, self._fk)

    def _rmatmat(self, Y: np.ndarray) -> np.ndarray:
        return self._apply(Y, np.conj(self._fk))


class Matrix(Operator):
    """A dense matrix as one factor of an operator product (Spot's explicit ``opGaussian``)."""

    def __init__(self, A: np.ndarray) -> None:
        self.matrix = np.asarray(A)
        self._AH = self.matrix.conj().T if np.iscomplexobj(self.matrix) else self.matrix.T
        super().__init__(dtype=self.matrix.dtype, shape=self.matrix.shape)

    def _matmat(self, X: np.ndarray) -> np.ndarray:
        return self.matrix @ X

    def _rmatmat(self, Y: np.ndarray) -> np.ndarray:
        return self._AH @ Y


class Dictionary(Operator):
    """Spot's ``[B1, B2, ...]``: the blocks side by side, ``A x = sum_i B_i x_i``,
    ``A^* r = [B_1^* r; B_2^* r; ...]``."""

    def __init__(self, blocks: Sequence[LinearOperator]) -> None:
        self.blocks = tuple(blocks)
        rows = {b.shape[0] for b in self.blocks}
        if len(rows) != 1:
            raise ValueError(f"blocks of a dictionary need one row count, got {sorted(rows)}")
        self._edges = np.cumsum([0] + [b.shape[1] for b in self.blocks])
        dtype = np.result_type(*[b.dtype for b in self.blocks])
        super().__init__(dtype=np.dtype(dtype), shape=(rows.pop(), int(self._edges[-1])))

    def _matmat(self, X: np.ndarray) -> np.ndarray:
        parts = [b.matmat(X[lo:hi]) for b, lo, hi in
                 zip(self.blocks, self._edges[:-1], self._edges[1:], strict=True)]
        out = parts[0].astype(np.result_type(*parts), copy=True)
        for p in parts[1:]:
            out += p
        return out

    def _rmatmat(self, Y: np.ndarray) -> np.ndarray:
        parts = [b.rmatmat(Y) for b in self.blocks]
        return np.concatenate([p.astype(np.result_type(*parts), copy=False) for p in parts])


class Adjoint(Operator):
    """Spot's ``B'``: the adjoint of an operator (the synthesis of an analysis transform)."""

    def __init__(self, op: LinearOperator) -> None:
        self.op = op
        super().__init__(dtype=op.dtype, shape=(op.shape[1], op.shape[0]))

    def _matmat(self, X: np.ndarray) -> np.ndarray:
        return np.asarray(self.op.rmatmat(X))

    def _rmatmat(self, Y: np.ndarray) -> np.ndarray:
        return np.asarray(self.op.matmat(Y))


class Product(Operator):
    """Spot's ``M * B`` (Sparco's ``A = M * B``: measurement times sparsity basis)."""

    def __init__(self, M: LinearOperator, B: LinearOperator) -> None:
        if M.shape[1] != B.shape[0]:
            raise ValueError(f"cannot multiply {M.shape} by {B.shape}")
        self.factors = (M, B)
        dtype = np.result_type(M.dtype, B.dtype)
        super().__init__(dtype=np.dtype(dtype), shape=(M.shape[0], B.shape[1]))

    def _matmat(self, X: np.ndarray) -> np.ndarray:
        M, B = self.factors
        return np.asarray(M.matmat(np.asarray(B.matmat(X))))

    def _rmatmat(self, Y: np.ndarray) -> np.ndarray:
        M, B = self.factors
        return np.asarray(B.rmatmat(np.asarray(M.rmatmat(Y))))


def as_operator(A: Any) -> LinearOperator:
    """A dense array as a :class:`Matrix`; an operator as it is."""
    return A if isinstance(A, LinearOperator) else Matrix(np.asarray(A))
