"""``Problem``: one basis-pursuit instance ``min ||x||_1 s.t. A x = y`` and what is known about it.

A problem holds the data (``A``, ``y``), what the family planted (``x_true``, the
noise-free data ``b`` and the ``noise``), and ``meta`` (family, parameters, seed).
It validates its data on construction and raises :class:`InvalidProblem` with a
message that says what is wrong. Derived quantities that cost a factorization or
a power iteration (``norm``, ``rank``, ``range_basis``) are computed once, on
first use, and cached on the instance.
"""

from __future__ import annotations

import hashlib
import json
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from scipy.sparse.linalg import LinearOperator

from .errors import BasisPursuitWarning, InvalidProblem

__all__ = [
    "Problem",
    "NormEstimate",
    "NormWarning",
    "RankDeficiencyWarning",
    "RANK_RTOL",
    "FEASIBILITY_RTOL",
    "NORM_RTOL",
    "gram_norm",
]

#: Singular values below ``RANK_RTOL * s_max`` are not significant: they are the
#: numerical rank's cut. At 1e-10 the paper's array-imaging matrix keeps 63 of its 100
#: singular values on the one-wavelength grid and 41 on the half-wavelength grid (59 and
#: 37 at 1e-8): below that level a singular direction carries less than the round-off
#: of a double-precision solve of the data.
RANK_RTOL = 1e-10

#: ``y`` is outside the range of ``A`` (BP infeasible) when its component orthogonal to
#: the exact range (singular values above ``max(m, n) * eps * s_max``) exceeds
#: ``FEASIBILITY_RTOL * ||y||``.
FEASIBILITY_RTOL = 1e-6

#: Dense matrices with ``m*m*n`` up to this get an exact SVD at construction
#: (rank, range, feasibility); larger ones get it lazily, on first use.
_EAGER_SVD_WORK = 2e9


#: A family's stated ``meta["norm"]`` is refused when a product shows ``||A||_2`` above
#: it by more than this (relative; round-off of one transform is ~1e-15).
_STATED_NORM_SLACK = 1e-8

#: The error bound stated for the exact routes (SVD, dense Gram eigenvalue): a few ulps
#: of ``sqrt(lambda_max)`` in double precision, with room.
_SVD_RTOL = 1e-12

#: Lanczos stops when its residual bound puts ``||A||_2`` within this relative error.
NORM_RTOL = 1e-10

#: The least error stated for an iterative estimate: the round-off of the Rayleigh
#: quotient (a sum over d products) and of the reference SVD it is tested against.
_ROUNDOFF_RTOL = 1e-14

#: Lanczos steps per cycle at most, and the memory its basis may take.
_LANCZOS_STEPS = 100
_LANCZOS_BYTES = 2**27
#: Lanczos cycles (each restarted from the last Ritz vector) before the power iteration.
_LANCZOS_CYCLES = 4
#: Power-iteration steps of the fallback: enough for its probabilistic bound to reach
#: about 0.5 % at d = 10^5.
_POWER_STEPS = 2000
#: The probability, over the random start, that the power fallback's bound fails.
NORM_DELTA = 1e-6
#: Beyond this stated relative error the estimate is refused (SolverError): GeLMA's
#: default step keeps 10 % of its stability bound in reserve, which ``||A||^2``
#: underestimated by more than ~10 % would use up.
_NORM_MAX_RTOL = 5e-2


class NormWarning(UserWarning):
    """``||A||_2`` was estimated less accurately than ``NORM_RTOL`` (the bound is stated)."""


@dataclass(frozen=True)
class NormEstimate:
    """``||A||_2`` and how well it is known: ``value <= ||A||_2 <= value / (1 - rtol)``.

    ``rtol = 0`` is a family's exact statement; the exact routes (SVD, dense Gram
    eigenvalue) state round-off. For the iterative routes ``value**2`` is a Rayleigh
    quotient of the Gram matrix, so ``value <= ||A||_2`` always, and ``rtol`` is the
    bound of :func:`gram_norm` (Lanczos: its residual bound; the power fallback: the
    larger of that and a probabilistic bound that holds with probability
    ``1 - NORM_DELTA`` over the random start).
    """

    value: float
    method: str  # "svd", "stated", "gram_eigh", "lanczos" or "power"
    rtol: float
    products: int  # applications of A and of A^* spent


def _start_vector(d: int, dtype: np.dtype) -> np.ndarray:
    """A fixed (seeded) random unit vector of length d, uniform on the sphere."""
    rng = np.random.default_rng(0)
    v = rng.standard_normal(d)
    if np.issubdtype(dtype, np.complexfloating):
        v = v + 1j * rng.standard_normal(d)
    return v / np.linalg.norm(v)


def _checked(v: Any, shape: tuple[int, ...], what: str) -> np.ndarray:
    v = np.asarray(v)
    if v.shape != shape:
        raise InvalidProblem(f"{what} returned shape {v.shape}, expected {shape}")
    if not np.all(np.isfinite(v)):
        raise InvalidProblem(f"{what} returned non-finite values while estimating ||A||_2")
    return v


def _residual_rtol(theta: float, resid: float) -> float:
    """The relative error of ``sqrt(theta)`` when ``lambda_max`` is within ``resid`` of theta.

    ``sigma - sqrt(theta) = (sigma^2 - theta) / (sigma + sqrt(theta)) <= resid / (2 sqrt(theta))``,
    hence relative to sigma at most ``resid / (2 theta)``.
    """
    if theta <= 0.0:
        return 0.0 if resid == 0.0 else 1.0
    return min(1.0, resid / (2.0 * theta))


def _power_rtol(steps: int, d: int) -> float:
    """The power method's probabilistic bound, as a relative error of the square root.

    After ``steps`` steps from a start uniform on the sphere of R^d, the Rayleigh
    quotient of a symmetric positive semi-definite matrix is below
    ``(1 - eps) lambda_max`` with probability at most
    ``0.824 sqrt(d) (1 - eps)^(steps - 1/2)``, whatever its spectrum [KW]_; this is the
    eps at probability ``NORM_DELTA``.

    .. [KW] J. Kuczynski, H. Wozniakowski, "Estimating the largest eigenvalue by the
       power and Lanczos algorithms with a random start", SIAM J. Matrix Anal. Appl.
       13 (1992).
    """
    if steps < 1:
        return 1.0
    eps = -np.expm1(np.log(NORM_DELTA / (0.824 * np.sqrt(d))) / (steps - 0.5))
    return float(min(1.0, 1.0 - np.sqrt(max(1.0 - eps, 0.0))))


def gram_norm(matvec: Any, rmatvec: Any, shape: tuple[int, int], dtype: np.dtype, *,
              rtol: float = NORM_RTOL, max_steps: int | None = None,
              cycles: int = _LANCZOS_CYCLES, power_steps: int = _POWER_STEPS) -> NormEstimate:
    """``||A||_2`` from the largest eigenvalue of the smaller Gram operator (A A^* or A^* A).

    **Lanczos** with full reorthogonalization (twice, classical Gram-Schmidt) from a
    fixed random start: after j steps the top eigenvalue theta of the tridiagonal
    ``T_j`` is a Rayleigh quotient of the Gram matrix G, so ``theta <= lambda_max(G) =
    ||A||^2``, and its Ritz vector u has ``||G u - theta u|| = beta_j |s_j|`` (``s`` the
    top eigenvector of ``T_j``): an eigenvalue of G lies within that residual of theta
    (Parlett, *The Symmetric Eigenvalue Problem*, Thm. 4.5.1), and it is
    ``lambda_max`` for a start with a component on the top eigenvector (the criterion
    ARPACK's ``tol`` states too). It stops when that bound, as a relative error of
    ``sqrt(theta)``, is at most ``rtol``; a zero ``beta_j`` (an invariant subspace: the
    first step for the identity Gram of a row selection of an orthonormal transform)
    makes theta exact. A cycle of at most ``max_steps`` steps (its basis is memory
    bounded) restarts from its Ritz vector, ``cycles`` times.

    **Fallback**: ``power_steps`` steps of the power iteration from the same random
    start, keeping the largest Rayleigh quotient seen. Its stated error is the larger
    of the residual bound and :func:`_power_rtol`, which holds with probability
    ``1 - NORM_DELTA`` whatever the spectrum (the residual bound alone can miss a
    cluster of top eigenvalues).

    A stated error above ``rtol`` gives a :class:`NormWarning`, above 5e-2 a
    :class:`~benchharness.errors.SolverError`; non-finite or misshapen products are
    :class:`InvalidProblem`.
    """
    from scipy.linalg import LinAlgError, eigh_tridiagonal

    from .errors import SolverError

    m, n = shape
    if m <= n:
        d = m

        def apply(v: np.ndarray) -> np.ndarray:
            u = _checked(rmatvec(v), (n,), "A^*")
            return _checked(matvec(u), (m,), "A")
    else:
        d = n

        def apply(v: np.ndarray) -> np.ndarray:
            u = _checked(matvec(v), (m,), "A")
            return _checked(rmatvec(u), (n,), "A^*")
    dtype = np.dtype(dtype)
    if max_steps is None:
        max_steps = max(8, min(_LANCZOS_STEPS, _LANCZOS_BYTES // (d * dtype.itemsize)))
    max_steps = min(max_steps, d)
    start = _start_vector(d, dtype).astype(dtype, copy=False)
    v = start
    theta, bound, products = 0.0, 1.0, 0
    for _ in range(cycles):
        V = np.empty((max_steps + 1, d), dtype=dtype)
        V[0] = v
        alpha = np.empty(max_steps)
        beta = np.empty(max_steps)
        for j in range(max_steps):
            w = apply(V[j])
            products += 2
            alpha[j] = float(np.vdot(V[j], w).real)
            basis = V[: j + 1]
            for _ in range(2):
                w -= basis.T @ (basis.conj() @ w)
            beta[j] = float(np.linalg.norm(w))
            try:
                top, s = eigh_tridiagonal(alpha[: j + 1], beta[:j], select="i",
                                          select_range=(j, j))
            except (LinAlgError, ValueError):
                break
            if float(top[0]) >= theta:
                exact = beta[j] == 0.0 or j + 1 == d
                theta = max(float(top[0]), 0.0)
                bound = 0.0 if exact else _residual_rtol(theta, beta[j] * abs(float(s[-1, 0])))
            v = basis.T @ s[:, 0]
            v /= np.linalg.norm(v)
            if bound <= rtol or beta[j] <= np.finfo(float).eps * theta:
                return _norm_result(theta, bound, "lanczos", products, rtol)
            V[j + 1] = w / beta[j]
    method, v, best_resid = "lanczos", start, np.inf
    for _ in range(power_steps):
        w = apply(v)
        products += 2
        rho = float(np.vdot(v, w).real)
        if rho >= theta:
            theta, method = rho, "power"
            best_resid = float(np.linalg.norm(w - rho * v))
        nw = float(np.linalg.norm(w))
        if nw == 0.0:
            break
        v = w / nw
    if method == "power":
        d_real = 2 * d if dtype.kind == "c" else d
        # the last Rayleigh quotient is that of G^(power_steps - 1) applied to the start
        bound = max(_residual_rtol(theta, best_resid), _power_rtol(power_steps - 1, d_real))
    est = _norm_result(theta, bound, method, products, rtol)
    if est.rtol > _NORM_MAX_RTOL:
        raise SolverError(
            f"||A||_2 not found: after {products} products the estimate {est.value:.6g} is "
            f"known only to a relative {est.rtol:.2g} (Lanczos and power iteration)"
        )
    return est


def _norm_result(theta: float, bound: float, method: str, products: int,
                 rtol: float) -> NormEstimate:
    bound = max(bound, _ROUNDOFF_RTOL)  # the products' and the Ritz value's own round-off
    if bound > rtol:
        warnings.warn(
            f"||A||_2 = {np.sqrt(theta):.12g} known only to a relative {bound:.2g} "
            f"({method}, {products} products; requested {rtol:g})", NormWarning, stacklevel=4)
    return NormEstimate(float(np.sqrt(theta)), method, float(bound), products)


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
        A = self.A
        if isinstance(A, LinearOperator):
            return A.matvec(x) if x.ndim == 1 else A.matmat(x)
        return A @ x

    def rmatvec(self, r: np.ndarray) -> np.ndarray:
        """``A^* @ r`` (conjugate transpose) for r of shape (m,) or (m, k)."""
        A = self.A
        if isinstance(A, LinearOperator):
            return A.rmatvec(r) if r.ndim == 1 else A.rmatmat(r)
        return self.AH @ r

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

    def tau(self, alpha: float | np.ndarray) -> float | np.ndarray:
        """``tau = alpha * ||A^* y||_inf``, the paper's convention."""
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
        U, s, _ = np.linalg.svd(self.dense(), full_matrices=False)
        return U, s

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
    def outside_range(self) -> float | None:
        """``||y - U_r U_r^* y|| / ||y||``: the share of y outside the significant range.

        Zero for noiseless data; for noisy data on a numerically rank-deficient A (the
        paper's imaging matrix) the part of the noise that no significant singular
        direction can explain. The truth module solves BP on the projected data. None
        for an operator.
        """
        if self.is_operator:
            return None
        ny = float(np.linalg.norm(self.y))
        if ny == 0:
            return 0.0
        Ur = self.range_basis()
        return float(np.linalg.norm(self.y - Ur @ (Ur.conj().T @ self.y))) / ny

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
        s = self.singular_values
        if s is None:
            return None
        m, n = self.shape
        U = self._svd[0]  # type: ignore[index]
        Ur = U[:, s > max(m, n) * np.finfo(float).eps * s[0]]
        data, name = (self.b, "b (the noise-free data)") if self.b is not None else (self.y, "y")
        nd = float(np.linalg.norm(data))
        if nd == 0:
            return None
        outside = float(np.linalg.norm(data - Ur @ (Ur.conj().T @ data))) / nd
        if outside <= FEASIBILITY_RTOL:
            return None
        return (f"{name} is outside the range of A (relative distance {outside:.2e} > "
                f"{FEASIBILITY_RTOL:g}): A x = {name.split()[0]} has no solution, basis "
                "pursuit is infeasible")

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
