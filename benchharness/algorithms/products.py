"""Products of A and A* counted where no method can avoid them: the harness's common currency.

Iterations are not comparable between methods (a line search does several products per
iteration, FISTA's restart one more), products are: :func:`counting` gives a view of a
problem whose every route to A counts the columns it applies, and the traces of a call
carry ``Trace.products``.

What counts, on the view ``P`` (an ``(n, k)`` or ``(m, k)`` argument counts k, a vector 1):

* ``P.matvec``, ``P.rmatvec``;
* ``P.A``: for an operator problem a :class:`CountingOperator` (``matvec``, ``rmatvec``,
  ``matmat``, ``rmatmat``, ``@``, ``.H @``, ``dot``); for a dense problem a
  :class:`CountedMatrix`, an ndarray whose products with the whole matrix (``A @ x``,
  ``r @ A``, ``np.matmul``, ``np.dot``, ``A.dot``, and the same on ``A.T``, ``A.conj()``,
  ``A.H``, ``P.AH``) count, and which also has ``matvec``/``rmatvec``/``matmat``/``rmatmat``;
* :func:`adjoint_y`, the cached ``A^* y`` every method starts from, counted once per
  column that uses it.

What does not count, by design: the problem's facts that the harness computes once and
every method shares (``norm``, ``tau_max``, the rank and SVD; the view delegates them to
the original problem), and column access that is not a product (``A[:, S]`` on a dense
matrix, an operator's closed-form ``columns(idx)``, ``gram`` or ``column_norms``);
products of such a slice with a vector are products of ``A_S``, not of A, and are not
counted either.

What cannot be counted: a dense matrix taken out of the wrapper (``np.asarray(P.A)``,
``P.A.view(np.ndarray)``, ``P.dense()``) is a plain array; a method that needs the raw
matrix (a peer library's own solver) must count its own products. ``P.dense()`` of an
operator applies it to the n columns of the identity and counts them.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cached_property
from typing import Any

import numpy as np
from scipy.sparse.linalg import LinearOperator

from ..problem import Problem

__all__ = ["ProductCounter", "CountingOperator", "CountedMatrix", "counting", "counter_of",
           "adjoint_y", "columns_of", "matrix_products"]


class ProductCounter:
    """How many columns A and A* have been applied to (``products``), and by which side."""

    def __init__(self) -> None:
        self.forward = 0  # columns applied by A
        self.adjoint = 0  # columns applied by A*

    @property
    def products(self) -> int:
        """Columns applied by A or A* so far."""
        return self.forward + self.adjoint

    def add(self, columns: int, *, adjoint: bool) -> None:
        if adjoint:
            self.adjoint += int(columns)
        else:
            self.forward += int(columns)

    def __repr__(self) -> str:
        return f"ProductCounter(products={self.products}, A={self.forward}, A*={self.adjoint})"


def columns_of(v: Any) -> int:
    """The number of vectors in a product's argument: 1 for a vector, k for (d, k)."""
    shape = v.shape if isinstance(v, np.ndarray) else np.shape(v)  # np.shape: a Python call
    return 1 if len(shape) < 2 else int(shape[1])


class CountingOperator(LinearOperator):
    """A LinearOperator that applies ``base`` and counts every column it applies.

    ``columns(idx)``, ``gram(left, right)`` and ``column_norms()`` (closed forms some
    operators have) are forwarded uncounted: they read entries of A or of its Gram
    matrix, they apply A to nothing.
    """

    def __init__(self, base: LinearOperator, counter: ProductCounter) -> None:
        super().__init__(dtype=base.dtype, shape=base.shape)
        self.base = base
        self.counter = counter
        for name in ("columns", "gram", "column_norms"):
            if hasattr(base, name):
                setattr(self, name, getattr(base, name))

    def _matvec(self, x: np.ndarray) -> np.ndarray:
        self.counter.add(1, adjoint=False)
        return self.base.matvec(x)

    def _rmatvec(self, r: np.ndarray) -> np.ndarray:
        self.counter.add(1, adjoint=True)
        return self.base.rmatvec(r)

    def _matmat(self, X: np.ndarray) -> np.ndarray:
        self.counter.add(columns_of(X), adjoint=False)
        return self.base.matmat(X)

    def _rmatmat(self, R: np.ndarray) -> np.ndarray:
        self.counter.add(columns_of(R), adjoint=True)
        return self.base.rmatmat(R)

    def _adjoint(self) -> LinearOperator:
        return _CountingAdjoint(self)


class _CountingAdjoint(LinearOperator):
    """``A^H`` of a :class:`CountingOperator`: its products are the adjoint's, counted."""

    def __init__(self, op: CountingOperator) -> None:
        super().__init__(dtype=op.dtype, shape=(op.shape[1], op.shape[0]))
        self.op = op

    def _matvec(self, r: np.ndarray) -> np.ndarray:
        return self.op.rmatvec(r)

    def _rmatvec(self, x: np.ndarray) -> np.ndarray:
        return self.op.matvec(x)

    def _matmat(self, R: np.ndarray) -> np.ndarray:
        return self.op.rmatmat(R)

    def _rmatmat(self, X: np.ndarray) -> np.ndarray:
        return self.op.matmat(X)

    def _adjoint(self) -> LinearOperator:
        return self.op


class CountedMatrix(np.ndarray):
    """A dense A (or its transpose, conjugate, adjoint) whose products with a vector or
    matrix count the columns applied.

    Only the whole matrix counts: a view of another shape (a column slice ``A[:, S]``)
    or a copy through ``np.asarray`` is a plain product. Whether a product is by A or by
    A* follows from the orientation of the view (``(n, m)`` is the adjoint's shape).
    """

    counter: ProductCounter | None
    _full: tuple[int, int]

    @classmethod
    def wrap(cls, A: np.ndarray, counter: ProductCounter, full: tuple[int, int]) -> CountedMatrix:
        out = np.asarray(A).view(cls)
        out.counter = counter
        out._full = full
        return out

    def __array_finalize__(self, obj: Any) -> None:
        counter = getattr(obj, "counter", None)
        full = getattr(obj, "_full", None)
        if counter is None or full is None or self.ndim != 2 or self.shape not in (
            full, full[::-1]
        ):
            counter = None
        self.counter = counter
        self._full = full if full is not None else (-1, -1)

    def _charge(self, left: bool, other: Any) -> None:
        """Count a product of this matrix with ``other`` (this matrix on the left or not)."""
        if self.counter is None:
            return
        shape = np.shape(other)
        if left:  # self @ other: other's columns (a vector: one)
            cols = 1 if len(shape) < 2 else int(shape[-1])
        else:     # other @ self: other's rows are the vectors, (other @ A)^T = A^T other^T
            cols = 1 if len(shape) < 2 else int(np.prod(shape[:-1]))
        forward = (self.shape == self._full) == left
        self.counter.add(cols, adjoint=not forward)

    def __array_ufunc__(self, ufunc: Any, method: str, *inputs: Any, **kwargs: Any) -> Any:
        if ufunc is np.matmul and method == "__call__" and len(inputs) == 2:
            a, b = inputs
            if isinstance(a, CountedMatrix):
                a._charge(True, b)
            elif isinstance(b, CountedMatrix):
                b._charge(False, a)
            return np.matmul(_plain(a), _plain(b), **kwargs)
        plain = tuple(_plain(x) for x in inputs)
        if "out" in kwargs:
            kwargs["out"] = tuple(_plain(x) for x in kwargs["out"])
        result = getattr(ufunc, method)(*plain, **kwargs)
        if ufunc is np.conjugate and method == "__call__" and isinstance(inputs[0], CountedMatrix):
            # A.conj() is half of A^H: it stays counted; other elementwise results are data
            src = inputs[0]
            if src.counter is not None:
                return CountedMatrix.wrap(result, src.counter, src._full)
        return result

    def __array_function__(self, func: Any, types: Any, args: Any, kwargs: Any) -> Any:
        if func is np.dot and len(args) >= 2:
            a, b = args[0], args[1]
            if isinstance(a, CountedMatrix):
                a._charge(True, b)
            elif isinstance(b, CountedMatrix):
                b._charge(False, a)
            return np.dot(_plain(a), _plain(b), *args[2:], **kwargs)
        return super().__array_function__(func, types, args, kwargs)

    def dot(self, b: Any, out: Any = None) -> Any:  # type: ignore[override]
        self._charge(True, b)
        return np.dot(_plain(self), _plain(b), out=out)

    @property
    def H(self) -> CountedMatrix:
        return self.conj().T  # type: ignore[no-any-return]

    # the LinearOperator vocabulary, so a peer can use either kind of A the same way
    def matvec(self, x: Any) -> np.ndarray:
        return np.asarray(self @ np.asarray(x))

    def matmat(self, X: Any) -> np.ndarray:
        return np.asarray(self @ np.asarray(X))

    def rmatvec(self, r: Any) -> np.ndarray:
        return np.asarray(self.H @ np.asarray(r))

    def rmatmat(self, R: Any) -> np.ndarray:
        return np.asarray(self.H @ np.asarray(R))


def _plain(x: Any) -> Any:
    return x.view(np.ndarray) if isinstance(x, CountedMatrix) else x


#: Facts of a problem the harness computes once and every method shares: the view reads
#: them from the original problem, uncounted.
_SHARED_FACTS = ("norm", "norm_estimate", "tau_max", "singular_values", "rank", "hash",
                 "outside_range", "bp_infeasible", "_svd")


class _CountedProblem(Problem):
    """A :class:`Problem` whose products count (built by :func:`counting` only)."""

    counter: ProductCounter
    original: Problem

    def matvec(self, x: np.ndarray) -> np.ndarray:
        self.counter.add(columns_of(x), adjoint=False)
        return self.original.matvec(x)

    def rmatvec(self, r: np.ndarray) -> np.ndarray:
        self.counter.add(columns_of(r), adjoint=True)
        return self.original.rmatvec(r)

    @cached_property
    def AH(self) -> np.ndarray:
        A = self.original.A
        return CountedMatrix.wrap(self.original.AH, self.counter, A.shape)

    def dense(self) -> np.ndarray:
        if self.original.is_operator:
            self.counter.add(self.n, adjoint=False)
        return self.original.dense()

    def __repr__(self) -> str:
        return f"counting({self.original!r})"


def _shared(name: str) -> property:
    return property(lambda self: getattr(self.original, name),
                    doc=f"The original problem's ``{name}`` (a shared fact, uncounted).")


for _name in _SHARED_FACTS:
    setattr(_CountedProblem, _name, _shared(_name))


def counting(problem: Problem) -> tuple[Problem, ProductCounter]:
    """A view of ``problem`` whose A, ``matvec``, ``rmatvec`` and cached ``A^* y`` count.

    The view is a :class:`Problem` (same data, same meta, the original's norm and
    ``tau_max``); its A is a :class:`CountingOperator` for an operator problem and a
    :class:`CountedMatrix` for a dense one. An ``(n, k)`` product counts k. A view of a
    view is the view itself, with its counter (products are never counted twice).
    """
    if isinstance(problem, _CountedProblem):
        return problem, problem.counter
    counter = ProductCounter()
    view = object.__new__(_CountedProblem)
    A = problem.A
    wrapped: Any = (CountingOperator(A, counter) if isinstance(A, LinearOperator)
                    else CountedMatrix.wrap(A, counter, A.shape))
    for name, value in (("A", wrapped), ("y", problem.y), ("x_true", problem.x_true),
                        ("b", problem.b), ("noise", problem.noise), ("meta", problem.meta),
                        ("counter", counter), ("original", problem)):
        object.__setattr__(view, name, value)
    return view, counter


def counter_of(problem: Problem) -> ProductCounter | None:
    """The counter of a view made by :func:`counting`, None for any other problem."""
    return problem.counter if isinstance(problem, _CountedProblem) else None


def adjoint_y(problem: Problem, columns: int = 1) -> np.ndarray:
    """``A^* y``, computed once per problem and kept; each use counts ``columns`` products.

    One vector product, the same as ``Problem.tau_max`` uses, so that a tau
    ``>= ||A^* y||_inf`` thresholds it to exactly 0. A method that starts k columns from
    it uses it k times: on a counted view it charges k (each column needed the product;
    sharing it is the batch's saving, not the method's).
    """
    base = problem.original if isinstance(problem, _CountedProblem) else problem
    g = base.__dict__.get("_adjoint_y")
    if g is None:
        g = base.rmatvec(base.y)
        base.__dict__["_adjoint_y"] = g
    counter = counter_of(problem)
    if counter is not None:
        counter.add(columns, adjoint=True)
    return g  # type: ignore[no-any-return]


def matrix_products(problem: Problem) -> tuple[Callable[[np.ndarray], np.ndarray],
                                         Callable[[np.ndarray], np.ndarray]]:
    """``A X`` and ``A^* R`` for matrix arguments, as ``problem.matvec``/``rmatvec``
    compute them, with the kind of A decided once: every product of the loop is then one
    call into numpy or the operator."""
    A = problem.A
    if isinstance(A, LinearOperator):
        return (lambda X: np.asarray(A.matmat(X))), (lambda R: np.asarray(A.rmatmat(R)))
    return A.__matmul__, problem.AH.__matmul__
