"""Products with A that work for a dense array and a scipy LinearOperator alike."""

from __future__ import annotations

from typing import TypeAlias

import numpy as np
import scipy.linalg as sla
from scipy.sparse.linalg import LinearOperator

__all__ = ["Matrix", "matvec", "rmatvec", "columns", "rcond_triangular"]

Matrix: TypeAlias = np.ndarray | LinearOperator


def matvec(A: Matrix, x: np.ndarray) -> np.ndarray:
    """``A x``."""
    if isinstance(A, LinearOperator):
        return np.asarray(A.matvec(x)).ravel()
    return A @ x


def rmatvec(A: Matrix, w: np.ndarray) -> np.ndarray:
    """``A^* w``; for a dense A as ``(w^* A)^*``, which does not copy A.

    (``A.conj().T @ w`` copies A on every call: 3.5-10x slower, measured in issue 4.)
    """
    if isinstance(A, LinearOperator):
        return np.asarray(A.rmatvec(w)).ravel()
    if np.iscomplexobj(A) or np.iscomplexobj(w):
        return (np.conj(w) @ A).conj()
    return w @ A


def columns(A: Matrix, support: np.ndarray) -> np.ndarray:
    """The dense m x |S| block ``A_S``."""
    stated = getattr(A, "columns", None)
    if callable(stated):  # an operator that knows its columns (partial DCT: closed form)
        return np.asarray(stated(np.asarray(support)))
    if isinstance(A, LinearOperator):
        # A applied to unit vectors, in blocks of at most _BLOCK entries of identity
        # (a 2^16-column operator and 5000 columns would otherwise be 2.6 GB at once).
        n = A.shape[1]
        step = max(1, _BLOCK // max(n, 1))
        out = np.empty((A.shape[0], support.size), dtype=A.dtype)
        for start in range(0, support.size, step):
            idx = support[start:start + step]
            E = np.zeros((n, idx.size), dtype=A.dtype)
            E[idx, np.arange(idx.size)] = 1
            out[:, start:start + idx.size] = np.asarray(A.matmat(E)).reshape(A.shape[0], -1)
        return out
    return A[:, support]


#: Entries of the identity block per operator product in :func:`columns`.
_BLOCK = 1 << 22


def rcond_triangular(R: np.ndarray) -> float:
    """Reciprocal 1-norm condition estimate of an upper-triangular R (LAPACK ``?trcon``).

    O(k^2) after a QR, where an SVD would cost O(m k^2) more: the 1-norm estimate is
    within a factor k of the 2-norm condition number, ample against thresholds of 1e10.
    0 for a singular or non-finite R, 1 for an empty one.
    """
    if R.shape[0] == 0:
        return 1.0
    if not np.all(np.isfinite(R)) or np.any(np.diag(R) == 0):
        return 0.0
    fn = sla.lapack.ztrcon if np.iscomplexobj(R) else sla.lapack.dtrcon
    rcond, info = fn(R, norm="1", uplo="U", diag="N")
    return float(rcond) if info == 0 else 0.0
