"""Partial DCT: m random rows of the orthonormal n-point DCT-II, as a matrix-free operator.

``A = R D`` with ``D`` the orthonormal DCT-II matrix (``D x = scipy.fft.dct(x, norm="ortho")``)
and ``R`` the selection of m distinct rows drawn uniformly (matrix stream). Then

    A x   = (D x)[rows],                    O(n log n), O(n) memory,
    A^T r = D^T (R^T r) = idct(scatter(r)),  since D is orthogonal (D^T = D^-1).

A is never formed, so n = 10^5..10^6 fits comfortably. Its rows are orthonormal
(``A A^T = I_m``), hence every singular value is 1: ``||A||_2 = 1`` and the rank is m,
which ``meta["norm"]`` and ``meta["rank"]`` state for :attr:`Problem.norm` and
:attr:`Problem.rank` (an operator has no SVD, and Krylov methods have nothing to
separate when all singular values are equal).
"""

from __future__ import annotations

import numpy as np
import scipy.fft
from scipy.sparse.linalg import LinearOperator

from ..problem import Problem
from ._common import assemble, streams
from ._signal import check_sizes, sparse_signal

__all__ = ["NAME", "PartialDCT", "make"]

NAME = "partial_dct"


class PartialDCT(LinearOperator):
    """The operator ``x -> dct(x, norm="ortho")[rows]`` and its adjoint.

    Parameters
    ----------
    n : int
        Length of the transform (columns).
    rows : ndarray of int
        The selected DCT-II rows (frequencies), distinct, in ``0..n-1``.

    Notes
    -----
    Products over several vectors (``matmat``, ``rmatmat``) transform all columns in one
    call along ``axis=0``. Complex input is transformed linearly (real and imaginary
    parts alike), so the operator stays the real matrix it represents.
    """

    def __init__(self, n: int, rows: np.ndarray) -> None:
        self.rows = np.asarray(rows, dtype=np.int64)
        self.rows.setflags(write=False)
        super().__init__(dtype=np.dtype(np.float64), shape=(self.rows.size, int(n)))

    def columns(self, cols: np.ndarray) -> np.ndarray:
        """The columns ``A[:, cols]`` (m x len(cols)) from the closed form, without a transform.

        ``D[r, j] = sqrt(2/n) c_r cos(pi r (2j + 1) / (2n))``, ``c_0 = 1/sqrt(2)``, else 1.
        The integer ``r (2j + 1)`` is reduced modulo 4n (the period in it) before the
        cosine, so the argument stays below ``2 pi`` and each entry is correct to a few
        ulps; the raw argument would reach ``pi n`` and lose ``log10(n)`` digits.
        """
        cols = np.asarray(cols, dtype=np.int64)
        n = self.shape[1]
        q = np.multiply.outer(self.rows, 2 * cols + 1) % (4 * n)
        out = np.cos(q * (np.pi / (2 * n)))
        out *= np.sqrt(2.0 / n)
        out[self.rows == 0] *= np.sqrt(0.5)
        return out

    def gram(self, left: np.ndarray, right: np.ndarray) -> np.ndarray:
        """The block ``(A^T A)[left][:, right]`` from a closed form, without the columns.

        ``D[r, i] D[r, j] = (c_r^2 / n) (cos(pi r (i + j + 1) / n) + cos(pi r (i - j) / n))``,
        so ``(A^T A)_ij = F(i + j + 1) + F(|i - j|)`` with ``F(d) = (1/n) sum_{r in rows}
        c_r^2 cos(pi r d / n)``: all values of F from one real FFT of length 2n, kept.
        A block costs two lookups per entry (the support rule's ``||A_E||``), where
        products of columns cost m per entry.
        """
        F = self._gram_kernel()
        n = self.shape[1]
        i = np.asarray(left, dtype=np.int64)[:, None]
        j = np.asarray(right, dtype=np.int64)[None, :]
        s = i + j + 1  # in 1..2n-1; F(d) = F(2n - d)
        return F[np.where(s > n, 2 * n - s, s)] + F[np.abs(i - j)]

    def column_norms(self) -> np.ndarray:
        """``||A[:, j]||_2`` of every column (n,), from the diagonal of :meth:`gram`:
        ``F(2j + 1) + F(0)``, O(n) from the kept values of F, without a transform; kept
        (read-only)."""
        norms = self.__dict__.get("_column_norms")
        if norms is None:
            F = self._gram_kernel()
            n = self.shape[1]
            s = 2 * np.arange(n, dtype=np.int64) + 1
            norms = np.sqrt(np.maximum(F[np.where(s > n, 2 * n - s, s)] + F[0], 0.0))
            norms.setflags(write=False)
            self.__dict__["_column_norms"] = norms
        return norms  # type: ignore[no-any-return]

    def _gram_kernel(self) -> np.ndarray:
        F = self.__dict__.get("_F")
        if F is None:
            n = self.shape[1]
            w = np.zeros(2 * n)
            w[self.rows] = 1.0
            w[0] *= 0.5  # c_0^2
            F = np.fft.rfft(w).real / n  # sum_r w_r cos(2 pi r d / 2n), d = 0..n
            self.__dict__["_F"] = F
        return F  # type: ignore[no-any-return]

    def _matmat(self, X: np.ndarray) -> np.ndarray:
        return scipy.fft.dct(X, type=2, norm="ortho", axis=0)[self.rows]

    def _rmatmat(self, Y: np.ndarray) -> np.ndarray:
        full = np.zeros((self.shape[1],) + Y.shape[1:], dtype=np.result_type(Y, np.float64))
        full[self.rows] = Y
        # full is ours: transforming it in place saves a length-n copy (the same values)
        return scipy.fft.idct(full, type=2, norm="ortho", axis=0, overwrite_x=True)

    def _matvec(self, x: np.ndarray) -> np.ndarray:
        return self._matmat(np.reshape(x, -1))

    def _rmatvec(self, y: np.ndarray) -> np.ndarray:
        return self._rmatmat(np.reshape(y, -1))


def make(
    *,
    seed: int = 0,
    beta: float = 0.0,
    m: int = 1024,
    n: int = 8192,
    k: int = 50,
    signal: str = "gaussian",
) -> Problem:
    """m distinct random rows of the orthonormal n-point DCT-II (a LinearOperator), k-sparse x.

    ``meta["rows"]`` holds the selected rows (sorted, int64); ``meta["rank"] = m`` and
    ``meta["norm"] = 1.0``.
    """
    check_sizes(m, n, k)
    rng_a, rng_x, rng_e = streams(seed)
    rows = np.sort(rng_a.choice(n, size=m, replace=False))
    A = PartialDCT(n, rows)
    x = sparse_signal(rng_x, n, k, signal)
    params = dict(m=m, n=n, k=k, signal=signal)
    meta = dict(family=NAME, params=params, seed=int(seed), rank=int(m), norm=1.0, rows=A.rows)
    return assemble(A, x, beta=beta, noise_rng=rng_e, meta=meta)
