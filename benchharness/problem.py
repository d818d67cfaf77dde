"""``Problem``: one basis-pursuit instance ``min ||x||_1 s.t. A x = y`` and what is known about it.

A problem holds the data (``A``, ``y``), what the family planted (``x_true``, the
noise-free data ``b`` and the ``noise``), and ``meta`` (family, parameters, seed).
It validates its data on construction and raises :class:`InvalidProblem` with a
message that says what is wrong. Derived quantities that cost a factorization
(``norm``: an exact SVD or Gram eigenvalue, else Lanczos with a stated error bound;
``rank``, ``range_basis``) are computed once, on first use, and cached on the
instance. The numerics are :mod:`benchharness.linalg`'s; the norm machinery
(``gram_norm``, ``NormEstimate``, ``NormWarning``, ``NORM_RTOL``) and the rank and
feasibility tolerances are re-exported here under their old names.
"""

from __future__ import annotations

import hashlib
import json
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, overload

import numpy as np
from scipy.sparse.linalg import LinearOperator

from . import linalg
from .errors import BasisPursuitWarning, InvalidParameter, InvalidProblem
from .linalg import (
    FEASIBILITY_RTOL,
    NORM_RTOL,
    RANK_RTOL,
    NormEstimate,
    NormWarning,
    _checked,
    _start_vector,
    gram_norm,
)

__all__ = [
    "Problem",
    "NormEstimate",
    "NormWarning",
    "RankDeficiencyWarning",
    "RANK_RTOL",
    "FEASIBILITY_RTOL",
    "NORM_RTOL",
    "gram_norm",
    "check_taus",
    "check_problem",
]

#: Dense matrices with ``m*m*n`` up to this get an exact SVD at construction
#: (rank, range, feasibility); larger ones get it lazily, on first use.
_EAGER_SVD_WORK = 2e9


#: A family's stated ``meta["norm"]`` is refused when a product shows ``||A||_2`` above
#: it by more than this (relative; round-off of one transform is ~1e-15).
_STATED_NORM_SLACK = 1e-8

#: The error bound stated for the exact routes (SVD, dense Gram eigenvalue): a few ulps
#: of ``sqrt(lambda_max)`` in double precision, with room.
_SVD_RTOL = 1e-12

class RankDeficiencyWarning(UserWarning):
    """A is numerically rank-deficient: consistent, but some rows carry no information."""


def _as_vector(name: str, v: Any, length: int | None) -> np.ndarray:
    arr = np.asarray(v)
    if arr.ndim != 1:
        raise InvalidProblem(f"{name} must be a 1-D vector, got shape {arr.shape}")
    if arr.size == 0:
        raise InvalidProblem(f"{name} is empty")
    if length is not None and arr.shape[0] != length:
        raise InvalidProblem(f"{name} has length {arr.shape[0]}, expected {length}")
    if not np.issubdtype(arr.dtype, np.number) or np.issubdtype(arr.dtype, np.bool_):
        raise InvalidProblem(f"{name} must be numeric, got dtype {arr.dtype}")
    if not np.all(np.isfinite(arr)):
        bad = int(np.count_nonzero(~np.isfinite(arr)))
        raise InvalidProblem(f"{name} has {bad} non-finite entries (NaN or Inf)")
    return arr


@dataclass(frozen=True, eq=False)
class Problem:
    """A basis-pursuit instance.

    Parameters
    ----------
    A : ndarray of shape (m, n) or scipy LinearOperator
        Real or complex; m < n for basis pursuit (m >= n, or y outside the range of
        A, is a :class:`~benchharness.errors.BasisPursuitWarning`: the BP truth is then
        ``infeasible`` or the unique solution, LASSO is unaffected). A LinearOperator must
        implement ``matmat`` and
        ``rmatmat`` (the adjoint, conjugate transpose) and is never densified here.
    y : ndarray of shape (m,)
        The data, possibly noisy.
    x_true : ndarray of shape (n,), optional
        The planted signal.
    b : ndarray of shape (m,), optional
        The noise-free data ``A @ x_true``.
    noise : ndarray of shape (m,), optional
        The random perturbation the family added (``y = b + noise``; ``certified_lasso``
        also adds its deliberate ``lam * w``, recorded in ``meta``).
    meta : mapping
        Family, parameters, seed and anything a family records (certificates, ...).
    """

    A: np.ndarray | LinearOperator
    y: np.ndarray
    x_true: np.ndarray | None = None
    b: np.ndarray | None = None
    noise: np.ndarray | None = None
    meta: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        A = self.A
        if isinstance(A, LinearOperator):
            if len(A.shape) != 2:
                raise InvalidProblem(f"A must be 2-D, got shape {A.shape}")
        else:
            A = np.asarray(A)
            if A.ndim != 2:
                raise InvalidProblem(f"A must be a 2-D matrix, got shape {A.shape}")
            if A.size == 0:
                raise InvalidProblem("A is empty")
            if not np.issubdtype(A.dtype, np.number) or np.issubdtype(A.dtype, np.bool_):
                raise InvalidProblem(f"A must be numeric, got dtype {A.dtype}")
            if not np.all(np.isfinite(A)):
                bad = int(np.count_nonzero(~np.isfinite(A)))
                raise InvalidProblem(f"A has {bad} non-finite entries (NaN or Inf)")
            if not np.iscomplexobj(A):
                A = A.astype(np.float64, copy=False)
            else:
                A = A.astype(np.complex128, copy=False)
            object.__setattr__(self, "A", A)
        m, n = A.shape
        if m >= n:  # LASSO on tall data is ordinary; BP reduces to solving A x = y
            warnings.warn(
                f"A has shape {m} x {n} (m >= n): not an underdetermined system. Basis "
                "pursuit reduces to A x = y (its unique solution where A has full column "
                "rank, none where y is outside the range of A); the LASSO truth and the "
                "methods are well defined",
                BasisPursuitWarning,
                stacklevel=3,
            )
        y = _as_vector("y", self.y, None)
        if y.shape[0] != m:
            raise InvalidProblem(f"shape mismatch: A is {m} x {n} but y has length {y.shape[0]}")
        if np.iscomplexobj(y) and not self.is_complex:
            # complex data on a real matrix: a complex problem (Sparco's 008 holds its
            # matrix complex for this), else the truths would embed A as real and y as not
            if isinstance(A, LinearOperator):
                raise InvalidProblem(
                    f"y is complex but the operator A is real (dtype {A.dtype}): give A as a "
                    "complex operator (dtype complex128) for complex data")
            object.__setattr__(self, "A", A.astype(np.complex128))
        object.__setattr__(self, "y", self._coerce(y))
        for name in ("x_true",):
            v = getattr(self, name)
            if v is not None:
                object.__setattr__(self, name, self._coerce(_as_vector(name, v, n)))
        for name in ("b", "noise"):
            v = getattr(self, name)
            if v is not None:
                object.__setattr__(self, name, self._coerce(_as_vector(name, v, m)))
        object.__setattr__(self, "meta", dict(self.meta))
        if isinstance(A, np.ndarray):
            norms = np.linalg.norm(A, axis=0)
            zero = np.flatnonzero(norms == 0)
            if zero.size:
                raise InvalidProblem(
                    f"A has {zero.size} zero column(s) (first: {int(zero[0])}): "
                    "their entries of x are not determined by the data"
                )
            if m * m * n <= _EAGER_SVD_WORK:
                self._check_range()
        if not np.any(self.y):
            warnings.warn("y is identically zero: the BP solution is x = 0", stacklevel=2)

    # -- basic facts ---------------------------------------------------------------------
    def _coerce(self, v: np.ndarray) -> np.ndarray:
        if self.is_complex or np.iscomplexobj(v):
            return np.asarray(v, dtype=np.complex128)
        return np.asarray(v, dtype=np.float64)

    @property
    def shape(self) -> tuple[int, int]:
        return (int(self.A.shape[0]), int(self.A.shape[1]))

    @property
    def m(self) -> int:
        return self.shape[0]

    @property
    def n(self) -> int:
        return self.shape[1]

    @property
    def is_complex(self) -> bool:
        return bool(np.issubdtype(self.A.dtype, np.complexfloating))

    @property
    def dtype(self) -> np.dtype:
        return np.dtype(np.complex128 if self.is_complex else np.float64)

    @property
    def is_operator(self) -> bool:
        return isinstance(self.A, LinearOperator)

    @property
    def family(self) -> str:
        return str(self.meta.get("family", "custom"))

    # -- products ------------------------------------------------------------------------
    @cached_property
    def AH(self) -> np.ndarray:
        """The conjugate transpose of a dense A, stored once.

        ``A.conj().T @ r`` copies A on every call (3.5-10x slower); real A needs no copy.
        """
        if self.is_operator:
            raise TypeError("AH is only stored for dense A; use rmatvec")
        A = self.A
        assert isinstance(A, np.ndarray)
        return np.ascontiguousarray(A.conj().T) if self.is_complex else A.T

    def matvec(self, x: np.ndarray) -> np.ndarray:
        """``A @ x`` for x of shape (n,) or (n, k)."""
        return linalg.matvec(self.A, x)

    def rmatvec(self, r: np.ndarray) -> np.ndarray:
        """``A^* @ r`` (conjugate transpose), r of shape (m,) or (m, k); dense A by :attr:`AH`."""
        return linalg.rmatvec(self.A, r, AH=None if self.is_operator else self.AH)

    def dense(self) -> np.ndarray:
        """A as a dense matrix (materializes an operator: only for small n)."""
        A = self.A
        if isinstance(A, LinearOperator):
            return np.asarray(A.matmat(np.eye(self.n, dtype=self.dtype)))
        return A

    # -- tau -----------------------------------------------------------------------------
    @cached_property
    def tau_max(self) -> float:
        """``||A^* y||_inf``: the smallest tau for which the LASSO solution is 0."""
        return float(np.max(np.abs(self.rmatvec(self.y))))

    @overload
    def tau(self, alpha: float) -> float: ...
    @overload
    def tau(self, alpha: Any) -> np.ndarray: ...

    def tau(self, alpha: Any) -> float | np.ndarray:
        """``tau = alpha * ||A^* y||_inf``, the paper's convention: a float for a number,
        a float array for a sequence. The one formula wherever alphas become taus (the
        runner's batches and LASSO truths must meet the same numbers to the bit: a
        cell's truth is found by its alpha)."""
        if np.isscalar(alpha):
            return float(alpha) * self.tau_max  # type: ignore[arg-type]
        return np.asarray(alpha, dtype=float) * self.tau_max

    # -- spectrum ------------------------------------------------------------------------
    @cached_property
    def norm(self) -> float:
        """``||A||_2``, the largest singular value (:attr:`norm_estimate` says how it was found)."""
        return self.norm_estimate.value

    @cached_property
    def norm_estimate(self) -> NormEstimate:
        """``||A||_2`` with its method and a stated relative error bound.

        In order: the exact SVD when the problem already has it (small dense A); the
        norm a family states in ``meta["norm"]`` (partial DCT: its rows are orthonormal,
        so exactly 1), checked against the lower bound ``||A^* u|| / ||u||`` of one
        adjoint product; for a dense A with m <= 5000 the top eigenvalue of the m x m
        Gram matrix ``A A^*`` (exact, one O(m^2 n) product); otherwise Lanczos on the
        smaller Gram operator, with a power iteration as the fallback
        (:func:`gram_norm`). ARPACK is not used: on a row selection of an orthonormal
        transform all singular values are 1, its Krylov space has dimension one and
        ARPACK stops with "error 3" instead of returning the exact answer.
        """
        if "_svd" in self.__dict__ and self._svd is not None:
            s = float(self._svd[1][0])
            return NormEstimate(s, "svd", _SVD_RTOL, 0)
        stated = self.meta.get("norm")
        if stated is not None:
            return self._stated_norm(stated)
        if not self.is_operator and self.m <= 5000:
            from scipy.linalg import eigh

            A = self.A
            gram = A @ self.AH
            top = eigh(gram, eigvals_only=True, subset_by_index=[self.m - 1, self.m - 1])
            return NormEstimate(float(np.sqrt(max(float(top[0]), 0.0))), "gram_eigh",
                                _SVD_RTOL, 0)
        return gram_norm(self.matvec, self.rmatvec, self.shape, self.dtype)

    @property
    def norm_at_hand(self) -> float | None:
        """``||A||_2`` when it costs no more than one product (already computed, from the
        SVD held, or stated by the family); else None, and :attr:`norm` would compute it."""
        if "norm" in self.__dict__ or self.has_spectrum or self.meta.get("norm") is not None:
            return float(self.norm)
        return None

    @property
    def has_spectrum(self) -> bool:
        """Is the SVD of a dense A already held (spectral questions then cost nothing)?"""
        return self.__dict__.get("_svd") is not None

    def _stated_norm(self, stated: Any) -> NormEstimate:
        """The family's ``meta["norm"]``, refused when it is not a positive number or is
        below ``||A^* u|| / ||u||`` for a fixed random u (a norm cannot be)."""
        if isinstance(stated, bool) or not isinstance(stated, (int, float, np.floating)) or not (
            np.isfinite(stated) and stated > 0
        ):
            raise InvalidProblem(f"meta['norm'] must be a positive number, got {stated!r}")
        u = _start_vector(self.m, self.dtype)
        g = _checked(self.rmatvec(u), (self.n,), "A^*")
        lower = float(np.linalg.norm(g))  # ||u|| = 1
        if lower > float(stated) * (1.0 + _STATED_NORM_SLACK):
            raise InvalidProblem(
                f"meta['norm'] = {float(stated):.17g} is wrong: ||A^* u|| / ||u|| = "
                f"{lower:.17g} for a test vector u, and ||A||_2 is at least that"
            )
        return NormEstimate(float(stated), "stated", 0.0, 1)

    @cached_property
    def _svd(self) -> tuple[np.ndarray, np.ndarray] | None:
        """Left singular vectors and singular values of a dense A (None for operators)."""
        if self.is_operator:
            return None
        return linalg.thin_svd(self.dense())

    @cached_property
    def singular_values(self) -> np.ndarray | None:
        """All m singular values of a dense A, descending; None for an operator."""
        svd = self._svd
        return None if svd is None else svd[1]

    @cached_property
    def rank(self) -> int | None:
        """Numerical rank: singular values above ``RANK_RTOL * s_max``.

        Exact SVD for dense A; for an operator, the rank its family states in
        ``meta['rank']`` (None when unknown).
        """
        s = self.singular_values
        if s is None:
            r = self.meta.get("rank")
            return None if r is None else int(r)
        return int(np.count_nonzero(s > RANK_RTOL * s[0]))

    def range_basis(self, rtol: float = RANK_RTOL) -> np.ndarray:
        """Orthonormal basis ``U_r`` (m x r) of the significant range of a dense A."""
        svd = self._svd
        if svd is None:
            raise TypeError("range_basis needs a dense A")
        U, s = svd
        return U[:, s > rtol * s[0]]

    @cached_property
    def least_residual(self) -> float | None:
        """``min_x ||A x - y||``: the norm of y's part outside the exact range of A (0 when
        y is in it), below which no BPDN bound sigma can be met.

        Known for a dense A whose SVD is at hand (:attr:`has_spectrum`); None for an
        operator or a dense A whose SVD was not computed.
        """
        if self.is_operator or not self.has_spectrum:
            return None
        U, s = self._svd  # type: ignore[misc]
        exact = linalg.range_residuals(U, s, self.y, self.n)[0]
        return exact * float(np.linalg.norm(self.y))

    @cached_property
    def outside_range(self) -> float | None:
        """``||y - U_r U_r^* y|| / ||y||``: the share of y outside the significant range.

        Zero for noiseless data; for noisy data on a numerically rank-deficient A (the
        paper's imaging matrix) the part of the noise that no significant singular
        direction can explain. The truth module solves BP on the projected data. None
        for an operator.
        """
        if self.is_operator:
            return None
        U, s = self._svd  # type: ignore[misc]
        return linalg.range_residuals(U, s, self.y, self.n)[1]

    @cached_property
    def bp_infeasible(self) -> str | None:
        """Why basis pursuit has no solution on this data, or None (feasible, or unknown
        for an operator).

        The check is on ``b`` when the problem carries it (a family's noise-free data; the
        noise is a stated perturbation), else on ``y``. It uses the exact range (singular
        values above ``max(m, n) * eps * s_max``): on the paper's imaging matrix a third
        of the singular values are below that, so any noise leaves y outside it -- a
        fact recorded in ``outside_range``, not an error. Measured data (``y`` with no
        ``b``) outside the range is a fact too: the BP truth is then ``infeasible`` and
        the LASSO cells run.
        """
        svd = self._svd
        if svd is None:
            return None
        data, name = (self.b, "b (the noise-free data)") if self.b is not None else (self.y, "y")
        return linalg.bp_infeasibility(svd[0], svd[1], data, self.n, name)[1]

    def _check_range(self) -> None:
        """BP feasibility (:attr:`bp_infeasible`, a warning) and the numerical rank."""
        m, n = self.shape
        reason = self.bp_infeasible
        if reason is not None:
            warnings.warn(f"{reason}; the BP truth is recorded as infeasible and the LASSO "
                          "cells run", BasisPursuitWarning, stacklevel=4)
        r = self.rank
        if r is not None and r < min(m, n):
            warnings.warn(
                f"A ({m} x {n}) is numerically rank-deficient: {r} of {m} singular values "
                f"exceed {RANK_RTOL:g} * s_max; the truth module compresses the rows",
                RankDeficiencyWarning,
                stacklevel=4,  # _check_range < __post_init__ < __init__ < the caller
            )

    # -- identity ------------------------------------------------------------------------
    @cached_property
    def hash(self) -> str:
        """A stable content hash: dtype, shape, the bytes of A and y.

        An operator has no bytes of its own: its family's identity in ``meta``
        (family, params, seed) stands for it.
        """
        h = hashlib.sha256()
        h.update(str(self.dtype).encode())
        h.update(repr(self.shape).encode())
        if self.is_operator:
            ident = {k: self.meta.get(k) for k in ("family", "params", "seed")}
            h.update(json.dumps(ident, sort_keys=True, default=str).encode())
        else:
            h.update(np.ascontiguousarray(self.A).tobytes())
        h.update(np.ascontiguousarray(self.y).tobytes())
        return h.hexdigest()[:32]

    def __repr__(self) -> str:
        kind = "operator" if self.is_operator else "dense"
        cplx = "complex" if self.is_complex else "real"
        return f"Problem({self.family}, {self.m} x {self.n} {cplx} {kind}, hash={self.hash[:12]})"


def check_taus(taus: Any) -> np.ndarray:
    """``taus`` as a 1-D float array of positive finite values (``InvalidParameter``).

    The one rule for absolute tau values, shared by the methods' batch and the LASSO
    truth.
    """
    arr = np.asarray(taus)
    if arr.ndim != 1 or arr.size == 0:
        raise InvalidParameter(
            f"taus must be a non-empty 1-D array of absolute tau values, got shape "
            f"{np.shape(taus)}"
        )
    if not np.issubdtype(arr.dtype, np.number) or np.iscomplexobj(arr) \
            or arr.dtype == np.bool_:
        raise InvalidParameter(f"taus must be real numbers, got dtype {arr.dtype}")
    arr = arr.astype(float)
    bad = arr[~np.isfinite(arr) | (arr <= 0)]
    if bad.size:
        raise InvalidParameter(
            "every tau must be positive and finite (tau = 0 is least squares, not unique), "
            f"got {float(bad[0])!r}"
        )
    return arr


def check_problem(problem: Any) -> Problem:
    """``problem`` if it is a :class:`Problem`; else an error saying how to make one.

    Beside :class:`Problem`, not in :mod:`.solve`: the truths check their input too, and
    ground truth must not depend on the layer it judges."""
    if not isinstance(problem, Problem):
        raise InvalidParameter(f"expected a benchharness.Problem, got "
                               f"{type(problem).__module__}.{type(problem).__qualname__}; "
                               "wrap the data: bh.Problem(A, y)")
    return problem
