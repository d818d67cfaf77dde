"""Products with A that work for a dense array and a scipy LinearOperator alike."""

from __future__ import annotations

from typing import TypeAlias

import numpy as np
from scipy.sparse.linalg import LinearOperator

__all__ = ["Matrix", "matvec", "rmatvec", "columns"]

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
    if isinstance(A, LinearOperator):
        n = A.shape[1]
        E = np.zeros((n, support.size), dtype=A.dtype)
        E[support, np.arange(support.size)] = 1
        return np.asarray(A.matmat(E))
    return A[:, support]
