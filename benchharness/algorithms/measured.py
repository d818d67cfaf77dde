"""``MeasuredMatrix``: the A a user's solver receives, every product counted, every other use seen.

A solver written as a plain function of ``(A, y, tau)`` (:func:`benchharness.method`) gets
this object instead of the problem's matrix or operator. It speaks the two vocabularies a
numerical code uses for a matrix -- numpy's (``A @ v``, ``v @ A``, ``A.T``, ``A.H``,
``A.conj().T``, ``A.shape``, ``A.dtype``) and scipy's ``LinearOperator`` (``matvec``,
``rmatvec``, ``matmat``, ``rmatmat``, ``dot``, ``adjoint()``) -- and counts the columns each
product applies, forward or adjoint, on a :class:`.products.ProductCounter`.

What it cannot count it does not guess: taking the entries out (``np.asarray(A)``,
``A[:, j]``, ``A.toarray()``) hands over the dense matrix and marks the count as
*incomplete* (``raw_access``), so that the harness reports the products as not counted
(or as the method's declared products per iteration) instead of an undercount. For an
operator problem the dense matrix is made once, by n counted products.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.sparse.linalg import LinearOperator

from ..errors import SolverError
from ..problem import Problem
from .products import ProductCounter, columns_of

__all__ = ["MeasuredMatrix", "close"]


class _Access:
    """What the views of one A share: the problem, the counter and the raw-access record."""

    def __init__(self, problem: Problem, counter: ProductCounter) -> None:
        self.problem = problem
        self.counter = counter
        self.raw_access = ""  # how the entries were first taken out, "" while they were not
        self._dense: np.ndarray | None = None
        #: set by :meth:`close` when the call it was made for has returned: any later use
        #: would be counted on a trace already built
        self.closed: str = ""

    def close(self, why: str) -> None:
        self.closed = why
        self._dense = None

    def _open(self) -> None:
        if self.closed:
            raise SolverError(self.closed)

    def forward(self, X: np.ndarray) -> np.ndarray:
        self._open()
        self.counter.add(columns_of(X), adjoint=False)
        return self.problem.matvec(X)

    def adjoint(self, R: np.ndarray) -> np.ndarray:
        self._open()
        self.counter.add(columns_of(R), adjoint=True)
        return self.problem.rmatvec(R)

    def dense(self, how: str) -> np.ndarray:
        self._open()
        if not self.raw_access:
            self.raw_access = how
        if self._dense is None:
            if self.problem.is_operator:  # n products, counted: the matrix made explicit
                self.counter.add(self.problem.n, adjoint=False)
            # a copy in immutable memory: a read-only view of the problem's own array
            # could be made writeable again, and a solver's writes would change A for
            # every cell after it
            A = np.ascontiguousarray(self.problem.dense())
            self._dense = np.frombuffer(A.tobytes(), dtype=A.dtype).reshape(A.shape)
        return self._dense


class MeasuredMatrix:
    """A (or ``A^T``, ``conj(A)``, ``A^H``) of a problem, as a user's solver receives it.

    ``transposed`` and ``conjugated`` say which of the four this view is; products with
    any of them are products with A (forward) or A* (adjoint), counted per column.
    """

    __array_priority__ = 1000  # ``v @ A`` and ``v * A`` ask this object first

    def __init__(self, access: _Access, *, transposed: bool = False,
                 conjugated: bool = False) -> None:
        self._access = access
        self._transposed = transposed
        self._conjugated = conjugated
        m, n = access.problem.m, access.problem.n
        self.shape: tuple[int, int] = (n, m) if transposed else (m, n)
        self.dtype = access.problem.dtype
        self.ndim = 2

    @classmethod
    def of(cls, problem: Problem, counter: ProductCounter) -> MeasuredMatrix:
        """The view of ``problem``'s A whose products ``counter`` counts."""
        return cls(_Access(problem, counter))

    @property
    def raw_access(self) -> str:
        """How the entries were first taken out of any view of this A ("" if they were not):
        products made with them afterwards are invisible to the counter."""
        return self._access.raw_access

    @property
    def norm(self) -> float:
        """``||A||_2``, a fact of the problem the harness computes once and every method
        shares (uncounted, as for the built-ins' step 1/L)."""
        return float(self._access.problem.norm)

    @property
    def counter(self) -> ProductCounter:
        return self._access.counter

    def __repr__(self) -> str:
        kind = {(False, False): "A", (True, False): "A.T", (False, True): "A.conj()",
                (True, True): "A.H"}[(self._transposed, self._conjugated)]
        return f"<counted {kind} of shape {self.shape}, {self.counter}>"

    # -- the four views ----------------------------------------------------------------------
    def _view(self, *, transposed: bool, conjugated: bool) -> MeasuredMatrix:
        complex_ = np.iscomplexobj(np.empty(0, self.dtype))
        return MeasuredMatrix(self._access, transposed=transposed,
                              conjugated=conjugated and complex_)

    @property
    def T(self) -> MeasuredMatrix:
        return self._view(transposed=not self._transposed, conjugated=self._conjugated)

    @property
    def H(self) -> MeasuredMatrix:
        return self._view(transposed=not self._transposed, conjugated=not self._conjugated)

    def conj(self) -> MeasuredMatrix:
        return self._view(transposed=self._transposed, conjugated=not self._conjugated)

    conjugate = conj

    def transpose(self) -> MeasuredMatrix:
        return self.T

    def adjoint(self) -> MeasuredMatrix:
        return self.H

    # -- products ----------------------------------------------------------------------------
    def _apply(self, v: Any) -> np.ndarray:
        """This view times ``v`` ((d,) or (d, k)), counted."""
        v = np.asarray(v)
        if v.ndim not in (1, 2) or v.shape[0] != self.shape[1]:
            raise ValueError(f"matmul: a {self.shape} matrix cannot multiply an array of "
                             f"shape {v.shape}")
        # A v and A^H v are the problem's products; conj(A) v = conj(A conj(v)) and
        # A^T v = conj(A^H conj(v)) wrap them in conjugations (no-ops on real data)
        wrap = self._conjugated != self._transposed and np.iscomplexobj(
            np.empty(0, self.dtype))
        if wrap:
            v = np.conj(v)
        out = self._access.adjoint(v) if self._transposed else self._access.forward(v)
        if wrap:
            out = np.conj(out)
        return np.asarray(out)

    def __matmul__(self, v: Any) -> np.ndarray:
        return self._apply(v)

    def __rmatmul__(self, u: Any) -> np.ndarray:
        """``u @ A`` = ``(A^T u^T)^T``: rows of u are the vectors."""
        u = np.asarray(u)
        if u.ndim == 1:
            return self.T._apply(u)
        return self.T._apply(u.T).T

    def dot(self, v: Any) -> np.ndarray:
        return self._apply(v)

    def matvec(self, x: Any) -> np.ndarray:
        return self._apply(np.asarray(x).reshape(-1))

    def matmat(self, X: Any) -> np.ndarray:
        return self._apply(X)

    def rmatvec(self, r: Any) -> np.ndarray:
        return self.H._apply(np.asarray(r).reshape(-1))

    def rmatmat(self, R: Any) -> np.ndarray:
        return self.H._apply(R)

    def aslinearoperator(self) -> LinearOperator:
        """A scipy ``LinearOperator`` whose products go through this view (counted)."""
        return LinearOperator(self.shape, matvec=self.matvec, rmatvec=self.rmatvec,
                              matmat=self.matmat, rmatmat=self.rmatmat, dtype=self.dtype)

    # -- the entries: handed over, and the count marked incomplete ------------------------
    def _entries(self, how: str) -> np.ndarray:
        dense = self._access.dense(how)
        if self._transposed:
            dense = dense.T
        if self._conjugated:
            dense = np.conj(dense)
        return dense

    def __array__(self, dtype: Any = None, copy: Any = None) -> np.ndarray:
        dense = self._entries("np.asarray(A)")
        if dtype is not None and np.dtype(dtype) != dense.dtype:
            return dense.astype(dtype)
        return np.array(dense, copy=True) if copy else dense

    def __getitem__(self, index: Any) -> Any:
        return self._entries("A[...]")[index]

    def toarray(self) -> np.ndarray:
        return np.array(self._entries("A.toarray()"), copy=True)

    todense = toarray

    def __len__(self) -> int:
        return self.shape[0]


def close(A: MeasuredMatrix, why: str) -> None:
    """End the use of A (and of every view of it): the call it was made for has returned,
    and a product made later would count on a trace already built; it raises
    :class:`SolverError` saying ``why`` instead."""
    A._access.close(why)
