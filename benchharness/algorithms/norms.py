"""Column norms of (n, k) iterates: the one reduction every stop test and history row needs."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["column_norms", "relative_norms", "TINY", "BLAS_DOT_MAX", "COLUMNWISE_MIN_ROWS"]

#: The smallest positive normal float: a denominator that turns ``0 / 0`` into 0.
TINY = float(np.finfo(float).tiny)

#: Longest single column whose norm is a BLAS dot product. Longer ones go through
#: ``einsum``: a threaded BLAS splits a long dot product over its threads, and on a
#: machine whose cores are busy the wait for a descheduled thread costs more than the
#: fast transforms of an iteration, while einsum stays on the calling thread (a few
#: times slower than one BLAS thread, always far cheaper than the transforms).
BLAS_DOT_MAX = 2**16

#: From this many rows on, the norms of several columns are taken one column at a time
#: (a sum over a strided column each, still on the calling thread): the (n, k) einsum
#: runs a k-long inner loop per row, 2.7x slower at n = 10^6, k = 2 and 5x at 10^5,
#: k = 2. Below, the k calls cost more than they save.
COLUMNWISE_MIN_ROWS = 2**14


def column_norms(X: np.ndarray) -> np.ndarray:
    """``||X[:, j]||_2`` for every column of a 2-D X, real or complex, as floats (k,).

    A BLAS dot product for a single column of at most :data:`BLAS_DOT_MAX` rows;
    otherwise ``einsum`` over the float view (complex: interleaved real and imaginary
    parts, summed in pairs), column by column from :data:`COLUMNWISE_MIN_ROWS` rows on. Both avoid
    the temporaries of ``np.linalg.norm(X, axis=0)`` (``X.conj() * X`` for complex X),
    cost more than the reduction itself. The single column takes its square root on a
    Python float: every numpy call costs microseconds inside an iteration whose products
    leave the caches cold, and both square roots are exact IEEE.
    """
    # _one_dot(X), spelled out: a call costs as much here, at every iteration
    if X.shape[1] == 1 and X.flags.c_contiguous and X.shape[0] <= BLAS_DOT_MAX:
        x = X[:, 0]
        square = np.vdot(x, x).real
        if square <= _FINITE_MAX:  # past it a complex dot gives NaN (inf - inf) for inf
            return np.array([math.sqrt(square)])
    if X.dtype.kind == "c":
        if not X.flags.c_contiguous:
            return np.linalg.norm(X, axis=0)
        v = X.view(np.float64)
        s = _squares(v)
        return np.sqrt(s[0::2] + s[1::2])
    return np.sqrt(_squares(X))


#: The largest finite float: a complex dot product past it is NaN, not inf.
_FINITE_MAX = float(np.finfo(float).max)


def relative_norms(D: np.ndarray, X: np.ndarray) -> np.ndarray:
    """``||D[:, j]|| / ||X[:, j]||`` per column (k,): the relative change of an iterate
    (``D = x_k - x_{k-1}``), 0 where both norms are 0 (the denominator is at least
    :data:`TINY`), inf where the quotient overflows, NaN where a norm is NaN.

    The norms of :func:`column_norms`, divided on Python floats: IEEE division, as
    numpy's, without the overflow warning and the ``errstate`` that silences it, which
    cost the stop test more than the division at every iteration.
    """
    if _one_dot(D) and _one_dot(X):  # one column: not even the norms' arrays
        d, x = D[:, 0], X[:, 0]
        dd, xx = np.vdot(d, d).real, np.vdot(x, x).real
        if dd <= _FINITE_MAX and xx <= _FINITE_MAX:  # else column_norms' own way
            return np.array([math.sqrt(dd) / max(math.sqrt(xx), TINY)])
    return np.array([d / max(x, TINY) for d, x in zip(column_norms(D).tolist(),
                                                      column_norms(X).tolist(), strict=True)])


def _one_dot(X: np.ndarray) -> bool:
    """Whether :func:`column_norms` takes X's norm as one BLAS dot product."""
    return X.shape[1] == 1 and X.flags.c_contiguous and X.shape[0] <= BLAS_DOT_MAX


def _squares(X: np.ndarray) -> np.ndarray:
    """``sum_i X[i, j]^2`` of every column of a real 2-D X."""
    if X.shape[1] > 1 and X.shape[0] >= COLUMNWISE_MIN_ROWS:
        return np.array([np.einsum("i,i->", x, x) for x in X.T])
    return np.einsum("ij,ij->j", X, X)  # type: ignore[no-any-return]
