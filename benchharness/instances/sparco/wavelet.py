"""Spot's ``opHaar`` and ``opWavelet``: the Rice Wavelet Toolbox's periodic orthogonal DWT.

Spot's wavelet operators call the toolbox's ``mdwt`` (analysis) and ``midwt`` (its
inverse) with a filter from ``daubcqf``. Rebuilt here from their definitions:

``daubcqf(N, 'min')``
    The minimum-phase Daubechies scaling filter of length N (N = 2: Haar), normalized to
    ``sum(h) = sqrt(2)``: the binomial factor ``(1 + z^-1)^(N/2)`` times the polynomial
    whose roots are the N/2 - 1 roots of smallest modulus of Daubechies' polynomial
    (:func:`daubechies_filter`).
``mdwt(x, h, L)`` on a 1-D signal of length n (a multiple of ``2^L``)
    Level by level on the first ``n / 2^(l-1)`` entries x' (length N'):
    ``lo[k] = sum_j h[j] x'[(2k + j) mod N']``, ``hi[k] = sum_j g[j] x'[(2k + j) mod N']``,
    ``g[j] = (-1)^(N-j) h[N-1-j]``; lo in the first half, hi in the second. The output is
    ``[a_L, d_L, d_(L-1), ..., d_1]``.

With an orthonormal filter the map is orthogonal, so ``midwt`` is its transpose and the
adjoint here is computed as that transpose (``W^T W = I`` to round-off, tested).

PyWavelets has the same filters (``daubcqf(N)`` is ``pywt.Wavelet(f"db{N//2}").rec_lo``
to 1e-15) but not the same transform: its ``periodization`` mode starts each filter
elsewhere, so that one level of ``pywt.dwt(x, "db4", mode="periodization")`` is this
transform of x circularly shifted by 3 samples, and over several levels the shifts
compound into a different orthogonal basis (the coefficients, and their l1 norm,
differ). It is therefore not used; both facts are tested.
"""

from __future__ import annotations

import numpy as np

from ._ops import Operator

__all__ = ["daubechies_filter", "Wavelet"]


def daubechies_filter(length: int) -> np.ndarray:
    """The toolbox's ``daubcqf(length, 'min')``: minimum-phase Daubechies, ``sum = sqrt(2)``.

    ``length = 2`` gives Haar, ``[1, 1] / sqrt(2)`` (Spot's ``opHaar`` asks ``daubcqf(0)``,
    which is the same filter: the loop below is empty for both).
    """
    if length < 0 or length % 2:
        raise ValueError(f"a Daubechies filter has an even length, got {length}")
    K = max(length // 2, 1)
    a = 1.0
    p = np.array([1.0])
    q = np.array([1.0])
    h0 = np.array([1.0, 1.0])
    for j in range(1, K):
        a = -a * 0.25 * (j + K - 1) / j
        h0 = np.concatenate([[0.0], h0]) + np.concatenate([h0, [0.0]])
        p = np.concatenate([[0.0], -p]) + np.concatenate([p, [0.0]])
        p = np.concatenate([[0.0], -p]) + np.concatenate([p, [0.0]])
        q = np.concatenate([[0.0], q, [0.0]]) + a * p
    if K > 1:
        roots = np.roots(q)
        # MATLAB's sort of complex numbers: by modulus, then by angle
        roots = roots[np.lexsort((np.angle(roots), np.abs(roots)))]
        h0 = np.convolve(h0, np.real(np.poly(roots[: K - 1])))
    return np.sqrt(2.0) * h0 / np.sum(h0)


class Wavelet(Operator):
    """Spot's ``opWavelet``/``opHaar`` on signals of length n: ``W x = mdwt(x, h, levels)``.

    Parameters
    ----------
    n : int
        Signal length, a multiple of ``2^levels`` (Spot's ``opHaar`` requires it; its
        ``opWavelet`` would pad to one, which no problem here needs).
    filter_length : int
        2 for Haar, 8 for Spot's default Daubechies wavelet.
    levels : int
        Spot's default is 5.
    """

    def __init__(self, n: int, filter_length: int, levels: int = 5) -> None:
        n, levels = int(n), int(levels)
        if levels < 1 or n % (2 ** levels):
            raise ValueError(f"the wavelet transform needs n a multiple of 2^{levels}, got {n}")
        self.levels = levels
        self.h = daubechies_filter(filter_length)
        L = self.h.size
        j = np.arange(L)
        self.g = self.h[::-1] * np.where((L - 1 - j) % 2 == 0, -1.0, 1.0)
        self._taps = np.stack([self.h, self.g])  # (2, L)
        self._index = {}
        size = n
        for _ in range(levels):
            half = size // 2
            self._index[size] = (2 * np.arange(half)[:, None] + j[None, :]) % size
            size = half
        super().__init__(dtype=np.dtype(np.float64), shape=(n, n))

    def _matmat(self, X: np.ndarray) -> np.ndarray:
        out = np.array(X, dtype=np.result_type(X, np.float64), copy=True)
        size = self.shape[0]
        for _ in range(self.levels):
            idx = self._index[size]
            windows = out[:size][idx]  # (size/2, L, k)
            bands = np.einsum("fj,hjk->fhk", self._taps, windows)  # (2, size/2, k)
            half = size // 2
            out[:half] = bands[0]
            out[half:size] = bands[1]
            size = half
        return out

    def _rmatmat(self, Y: np.ndarray) -> np.ndarray:
        out = np.array(Y, dtype=np.result_type(Y, np.float64), copy=True)
        size = self.shape[0] >> self.levels
        for _ in range(self.levels):
            size *= 2
            half = size // 2
            idx = self._index[size]
            lo, hi = out[:half].copy(), out[half:size].copy()
            level = np.zeros((size,) + out.shape[1:], dtype=out.dtype)
            for tap in range(idx.shape[1]):  # each tap hits distinct entries: no add.at
                level[idx[:, tap]] += self.h[tap] * lo + self.g[tap] * hi
            out[:size] = level
        return out
