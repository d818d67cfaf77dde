"""The numerical core: products with A, its norm and range, BP feasibility, the largest-margin dual.

Everything here works on a dense array or a scipy ``LinearOperator`` alike and knows
nothing of problems, solvers or truths; :class:`~benchharness.problem.Problem`, the
truth module and the instance families call it:

* products: :func:`matvec`, :func:`rmatvec` (``A^* r``), :func:`columns` (a dense
  block ``A_S``), :func:`gram_block` (a block of ``A^* A`` where the operator states a
  closed form, :func:`has_gram`), :func:`rcond_triangular`;
* the operator norm: :func:`gram_norm` (Lanczos on the smaller Gram operator, a power
  iteration as the fallback) and its :class:`NormEstimate`;
* the range: :func:`thin_svd`, :func:`range_residuals`, and BP feasibility,
  :func:`bp_infeasibility` (the rule with its one message, ``FEASIBILITY_RTOL``);
* the dual certificate of largest margin, :func:`largest_margin_dual` (the LP / SOCP
  behind both a planted certificate and the truth's last candidate).
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any, TypeAlias

import numpy as np
import scipy.linalg as sla
from scipy.optimize import linprog
from scipy.sparse.linalg import LinearOperator

from .errors import InvalidProblem, SolverError

__all__ = [
    "Matrix",
    "matvec",
    "rmatvec",
    "columns",
    "has_gram",
    "gram_block",
    "rcond_triangular",
    "NormEstimate",
    "NormWarning",
    "NORM_RTOL",
    "NORM_DELTA",
    "gram_norm",
    "RANK_RTOL",
    "FEASIBILITY_RTOL",
    "thin_svd",
    "range_residuals",
    "bp_infeasibility",
    "largest_margin_dual",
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

Matrix: TypeAlias = np.ndarray | LinearOperator


def matvec(A: Matrix, x: np.ndarray) -> np.ndarray:
    """``A x`` for x of shape (n,) or (n, k)."""
    if isinstance(A, LinearOperator):
        if x.ndim == 1:
            return np.asarray(A.matvec(x)).ravel()
        return np.asarray(A.matmat(x))
    return A @ x


def rmatvec(A: Matrix, w: np.ndarray, *, AH: np.ndarray | None = None) -> np.ndarray:
    """``A^* w`` (conjugate transpose) for w of shape (m,) or (m, k).

    A dense A is used as ``(w^* A)^*``, which does not copy A (``A.conj().T @ w`` copies
    it on every call: 3.5-10x slower, measured in issue 4); ``AH``, a stored
    ``A^*``, is used as it is (:attr:`~benchharness.problem.Problem.AH`).
    """
    if isinstance(A, LinearOperator):
        if w.ndim == 1:
            return np.asarray(A.rmatvec(w)).ravel()
        return np.asarray(A.rmatmat(w))
    if AH is not None:
        return AH @ w
    if np.iscomplexobj(A) or np.iscomplexobj(w):
        return (np.conj(w).T @ A).conj().T
    return A.T @ w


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


def has_gram(A: Matrix) -> bool:
    """Does A state its Gram matrix in closed form (a ``gram(left, right)`` method)?

    An operator that does (the partial DCT) lets a restricted solve work on the
    ``|W| x |W|`` block ``A_W^* A_W`` instead of the ``m x |W|`` columns.
    """
    return isinstance(A, LinearOperator) and callable(getattr(A, "gram", None))


def gram_block(A: Matrix, left: np.ndarray, right: np.ndarray) -> np.ndarray:
    """``(A^* A)[left][:, right]`` from the operator's closed form (:func:`has_gram`)."""
    stated = getattr(A, "gram", None)
    if not callable(stated):
        raise TypeError(f"{type(A).__name__} states no closed-form Gram matrix")
    return np.asarray(stated(np.asarray(left, dtype=np.int64),
                             np.asarray(right, dtype=np.int64)))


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


# -- the operator norm ---------------------------------------------------------------------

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
    apply, d = _gram_operator(matvec, rmatvec, shape)
    dtype = np.dtype(dtype)
    if max_steps is None:
        max_steps = max(8, min(_LANCZOS_STEPS, _LANCZOS_BYTES // (d * dtype.itemsize)))
    start = _start_vector(d, dtype).astype(dtype, copy=False)
    lanczos = _lanczos(apply, start, min(max_steps, d), cycles, rtol)
    if lanczos.converged:
        return _norm_result(lanczos.theta, lanczos.bound, "lanczos", lanczos.products, rtol)
    found = _power(apply, start, lanczos, power_steps, 2 * d if dtype.kind == "c" else d)
    est = _norm_result(found.theta, found.bound, found.method, found.products, rtol)
    if est.rtol > _NORM_MAX_RTOL:
        raise SolverError(
            f"||A||_2 not found: after {est.products} products the estimate {est.value:.6g} "
            f"is known only to a relative {est.rtol:.2g} (Lanczos and power iteration)"
        )
    return est


@dataclass
class _GramEstimate:
    """The largest Rayleigh quotient theta of the Gram operator found so far, its stated
    relative error (of ``sqrt(theta)``), the products spent and the route."""

    theta: float
    bound: float
    products: int
    method: str = "lanczos"
    converged: bool = False  # bound <= rtol (or the Krylov space is exhausted)


def _gram_operator(matvec: Any, rmatvec: Any, shape: tuple[int, int]
                   ) -> tuple[Callable[[np.ndarray], np.ndarray], int]:
    """The smaller Gram operator (A A^* when m <= n, else A^* A), its products checked,
    and its dimension d."""
    m, n = shape
    if m <= n:
        def apply(v: np.ndarray) -> np.ndarray:
            u = _checked(rmatvec(v), (n,), "A^*")
            return _checked(matvec(u), (m,), "A")
        return apply, m

    def apply_t(v: np.ndarray) -> np.ndarray:
        u = _checked(matvec(v), (m,), "A")
        return _checked(rmatvec(u), (n,), "A^*")
    return apply_t, n


def _lanczos(apply: Callable[[np.ndarray], np.ndarray], start: np.ndarray, max_steps: int,
             cycles: int, rtol: float) -> _GramEstimate:
    """``cycles`` Lanczos cycles of at most ``max_steps`` steps from ``start``, each
    restarted from the last Ritz vector (see :func:`gram_norm`)."""
    from scipy.linalg import LinAlgError, eigh_tridiagonal

    d, dtype = start.size, start.dtype
    v = start
    est = _GramEstimate(theta=0.0, bound=1.0, products=0)
    for _ in range(cycles):
        V = np.empty((max_steps + 1, d), dtype=dtype)
        V[0] = v
        alpha = np.empty(max_steps)
        beta = np.empty(max_steps)
        for j in range(max_steps):
            w = apply(V[j])
            est.products += 2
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
            if float(top[0]) >= est.theta:
                exact = beta[j] == 0.0 or j + 1 == d
                est.theta = max(float(top[0]), 0.0)
                est.bound = (0.0 if exact else
                             _residual_rtol(est.theta, beta[j] * abs(float(s[-1, 0]))))
            v = basis.T @ s[:, 0]
            v /= np.linalg.norm(v)
            if est.bound <= rtol or beta[j] <= np.finfo(float).eps * est.theta:
                est.converged = True
                return est
            V[j + 1] = w / beta[j]
    return est


def _power(apply: Callable[[np.ndarray], np.ndarray], start: np.ndarray,
           lanczos: _GramEstimate, steps: int, d_real: int) -> _GramEstimate:
    """The power fallback from ``start``: the Lanczos estimate, or a larger Rayleigh
    quotient with the larger of its residual and its probabilistic bound
    (:func:`_power_rtol` in ``d_real`` real dimensions)."""
    est = replace(lanczos)
    v, best_resid = start, np.inf
    for _ in range(steps):
        w = apply(v)
        est.products += 2
        rho = float(np.vdot(v, w).real)
        if rho >= est.theta:
            est.theta, est.method = rho, "power"
            best_resid = float(np.linalg.norm(w - rho * v))
        nw = float(np.linalg.norm(w))
        if nw == 0.0:
            break
        v = w / nw
    if est.method == "power":
        # the last Rayleigh quotient is that of G^(steps - 1) applied to the start
        est.bound = max(_residual_rtol(est.theta, best_resid), _power_rtol(steps - 1, d_real))
    return est


def _norm_result(theta: float, bound: float, method: str, products: int,
                 rtol: float) -> NormEstimate:
    bound = max(bound, _ROUNDOFF_RTOL)  # the products' and the Ritz value's own round-off
    if bound > rtol:
        warnings.warn(
            f"||A||_2 = {np.sqrt(theta):.12g} known only to a relative {bound:.2g} "
            f"({method}, {products} products; requested {rtol:g})", NormWarning, stacklevel=4)
    return NormEstimate(float(np.sqrt(theta)), method, float(bound), products)


# -- the range -----------------------------------------------------------------------------

def thin_svd(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Left singular vectors (m x min(m, n)) and singular values, descending."""
    U, s, _ = np.linalg.svd(A, full_matrices=False)
    return U, s


def _exact_cut(U: np.ndarray, s: np.ndarray, n: int) -> float:
    """Singular values above this span the exact range: ``max(m, n) eps s_1``."""
    return max(U.shape[0], n) * np.finfo(float).eps * float(s[0])


def range_residuals(
    U: np.ndarray, s: np.ndarray, y: np.ndarray, n: int, rtol: float = RANK_RTOL
) -> tuple[float, float]:
    """``(exact, numerical)``: relative parts of y outside the exact and the numerical range.

    ``U``, ``s`` are a thin SVD of an m x n matrix; the exact range uses singular
    values above ``max(m, n) eps s_1``, the numerical one those above ``rtol s_1``.
    """
    ny = float(np.linalg.norm(y))
    if ny == 0.0:
        return 0.0, 0.0
    out = []
    for cut in (_exact_cut(U, s, n), rtol * s[0]):
        Ur = U[:, s > cut]
        out.append(float(np.linalg.norm(y - Ur @ (Ur.conj().T @ y))) / ny)
    return out[0], out[1]


def bp_infeasibility(U: np.ndarray, s: np.ndarray, data: np.ndarray, n: int,
                     name: str = "y") -> tuple[float, str | None]:
    """``(distance, reason)``: is ``A x = data`` solvable (the BP feasibility rule)?

    ``distance`` is the relative part of ``data`` outside the exact range of A (thin
    SVD ``U``, ``s``; n columns); ``reason`` is None when it is at most
    ``FEASIBILITY_RTOL``, else the one message every layer shows. ``name`` says what
    ``data`` is (``"y"``, or ``"b (the noise-free data)"``).
    """
    distance = range_residuals(U, s, data, n)[0]
    if distance <= FEASIBILITY_RTOL:
        return distance, None
    return distance, (f"{name} is outside the range of A (relative distance {distance:.2e} > "
                      f"{FEASIBILITY_RTOL:g}): A x = {name.split()[0]} has no solution, basis "
                      "pursuit is infeasible")


# -- the dual certificate of largest margin ------------------------------------------------

def largest_margin_dual(Aoff: np.ndarray, w0: np.ndarray, N: np.ndarray, *,
                        time_limit: float | None = None) -> np.ndarray:
    """``argmin_w max_j |a_j^* w|`` over the affine set ``w = w0 + N z``.

    With ``w0`` one solution of ``A_S^* w = s`` and ``N`` an orthonormal basis of
    ``null(A_S^*)`` this is the certificate of largest margin for the support S and
    signs s, over the columns ``Aoff`` off S:

    .. math::

        t^* = \\min_w \\; \\|A_{S^c}^* w\\|_\\infty \\quad \\text{s.t.} \\quad A_S^* w = s .

    ``t* < 1`` (with ``A_S`` injective) proves the x with that support and signs the
    unique BP solution. Parametrizing the affine set removes the equality constraints,
    so the returned w satisfies ``A_S^* w = s`` to round-off whatever the optimizer's
    tolerance. Real: an LP in (z, t) by HiGHS; complex: an SOCP by CVXPY + Clarabel.
    The caller re-checks the w it gets (a certificate is checked, never trusted).
    Raises :class:`~benchharness.errors.SolverError` when the optimizer fails.
    """
    g = Aoff.conj().T @ w0
    B = Aoff.conj().T @ N
    q, p = N.shape[1], B.shape[0]
    if q == 0:
        return w0
    if not np.iscomplexobj(B):
        c = np.zeros(q + 1)
        c[-1] = 1.0
        ones = np.ones((p, 1))
        A_ub = np.vstack([np.hstack([B, -ones]), np.hstack([-B, -ones])])
        options = {} if time_limit is None else {"time_limit": float(time_limit)}
        res = linprog(c, A_ub=A_ub, b_ub=np.concatenate([-g, g]),
                      bounds=[(None, None)] * q + [(0, None)], method="highs",
                      options=options)
        if res.status != 0 or res.x is None:
            raise SolverError(f"HiGHS failed on the certificate LP: {res.message}")
        return w0 + N @ res.x[:q]
    import cvxpy as cp  # deferred: importing CVXPY costs about a second

    z = cp.Variable(q, complex=True)
    t = cp.Variable(nonneg=True)
    prob = cp.Problem(cp.Minimize(t), [cp.abs(g + B @ z) <= t])
    opts = {} if time_limit is None else {"time_limit": float(time_limit)}
    try:
        prob.solve(solver=cp.CLARABEL, **opts)
    except cp.error.SolverError as exc:
        raise SolverError(f"Clarabel failed on the certificate SOCP: {exc}") from exc
    if prob.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) or z.value is None:
        raise SolverError(f"Clarabel did not solve the certificate SOCP (status {prob.status})")
    return w0 + N @ np.asarray(z.value)
