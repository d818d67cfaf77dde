"""Conditioning: a scalar rescaling and, for BP, row compression to the numerical range.

The solvers see an equivalent problem with ``||A'||_2 = 1`` and ``||y'||_2 = 1``:

.. math::

    A' = U_r^* A / \\sigma_1, \\qquad y' = U_r^* y / \\|y\\|_2, \\qquad x = c\\, x',
    \\qquad c = \\|y\\|_2 / \\sigma_1 ,

where ``sigma_1 = ||A||_2`` and ``U_r`` (m x r) holds the left singular vectors of the
``r`` singular values above ``RANK_RTOL * sigma_1`` (``U_r = I`` when A has full
numerical rank). Why:

* Scaling. The paper's array-imaging matrix has ``||A||_2 ~ 3e-5``: absolute solver
  tolerances (1e-10) would then mean nothing. A scalar scaling of A and y leaves the
  BP solution's support and shape unchanged (``x = c x'``); for LASSO it maps
  ``tau`` to ``tau' = tau / (sigma_1 ||y||)`` and the objective to ``sigma_1^2 c^2 P'``.
* Compression (BP). The same matrix has only about 60 significant singular values
  out of 100: its rows are numerically dependent and Clarabel stops with
  ``NumericalError`` on ``A x = y``. ``U_r^* A x = U_r^* y`` keeps exactly the
  equations that carry information. When ``y`` is consistent (its component outside
  the numerical range is below ``FEASIBILITY_RTOL``), nothing is lost.
  LASSO does not need it to be solvable (``[A, -I]`` has full row rank) but gains
  speed: ``||A x - y||^2 = ||U_r^*(A x - y)||^2 + ||U_perp^* y||^2 + O(sigma_{r+1})``.

The solvers' answers are mapped back with :meth:`Conditioned.x_out` and
:meth:`Conditioned.w_out`; every optimality check is made on the original A and y.
Everything done is recorded by :meth:`Conditioned.info`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..linalg import RANK_RTOL, thin_svd
from ..problem import Problem

__all__ = ["Conditioned", "condition", "dense_matrix", "norm_scale", "scale_operator",
           "scale_only"]


@dataclass(frozen=True, eq=False)
class Conditioned:
    """The scaled (and for BP compressed) data the solvers see, and how to map back.

    Attributes
    ----------
    A, y : ndarray
        ``A'`` (r x n) and ``y'`` (r,), with ``||A'||_2 = 1``, ``||y'||_2 = 1``.
    basis : ndarray or None
        ``U_r`` (m x r) when the rows were compressed, else None.
    sigma1 : float
        ``||A||_2`` (exact, from the SVD).
    x_scale : float
        ``c = ||y|| / sigma1``: ``x = c x'``.
    y_norm : float
        ``||y||_2``.
    rank : int
        Numerical rank at ``RANK_RTOL``.
    range_residual : float
        ``||y - U_r U_r^* y|| / ||y||``: how much of y the compression drops.
    """

    A: np.ndarray
    y: np.ndarray
    basis: np.ndarray | None
    sigma1: float
    x_scale: float
    y_norm: float
    rank: int
    m: int
    range_residual: float

    @property
    def is_complex(self) -> bool:
        return bool(np.iscomplexobj(self.A))

    @property
    def compressed(self) -> bool:
        return self.basis is not None

    def x_out(self, x_scaled: np.ndarray) -> np.ndarray:
        """``x = c x'``."""
        return self.x_scale * np.asarray(x_scaled)

    def w_out(self, w_scaled: np.ndarray) -> np.ndarray:
        """Dual vector of the original BP from the conditioned one.

        The conditioned dual is ``max Re(y'^* w') s.t. ||A'^* w'||_inf <= 1``. With
        ``w = U_r w' / sigma_1`` we get ``A^* w = A'^* w'`` (up to the dropped singular
        values) and ``Re(y^* w) = c Re(y'^* w')``, so optimality carries over.
        """
        w = np.asarray(w_scaled) / self.sigma1
        return w if self.basis is None else self.basis @ w

    def tau_in(self, tau: float) -> float:
        """LASSO ``tau' = tau / (sigma_1^2 c) = tau / (sigma_1 ||y||)``."""
        return float(tau) / (self.sigma1 * self.y_norm)

    def info(self) -> dict[str, float | int | bool]:
        return {
            "scale_A": 1.0 / self.sigma1,
            "scale_x": self.x_scale,
            "norm_A": self.sigma1,
            "rank": self.rank,
            "rows": self.m,
            "compressed_rows": int(self.A.shape[0]),
            "compressed": self.compressed,
            "range_residual": self.range_residual,
        }


def dense_matrix(problem: Problem, limit: int) -> np.ndarray | None:
    """A as a dense array, densifying an operator when ``m * n <= limit``; else None."""
    if not problem.is_operator:
        return problem.dense()
    if problem.m * problem.n > limit:
        return None
    return problem.dense()


def condition(
    A: np.ndarray,
    y: np.ndarray,
    *,
    compress: bool,
    svd: tuple[np.ndarray, np.ndarray] | None = None,
    rtol: float = RANK_RTOL,
) -> Conditioned:
    """Scale A and y to unit norm; for ``compress=True`` keep the numerical range only.

    Parameters
    ----------
    A, y : ndarray
        Dense data (m x n, m).
    compress : bool
        Project the rows on ``U_r`` when the numerical rank r is below m.
    svd : (U, s), optional
        A thin SVD of A already at hand (``Problem`` caches one).
    rtol : float
        Singular values above ``rtol * sigma_1`` are significant.
    """
    U, s = thin_svd(A) if svd is None else svd
    m = A.shape[0]
    sigma1 = float(s[0])
    rank = int(np.count_nonzero(s > rtol * sigma1))
    y_norm = float(np.linalg.norm(y))
    if y_norm == 0.0:
        y_norm = 1.0  # y = 0: the solution is 0 and any positive scale will do
    basis = None
    range_res = 0.0
    Ac, yc = A, y
    if compress and rank < m:
        basis = np.ascontiguousarray(U[:, :rank])
        Ac = basis.conj().T @ A
        yc = basis.conj().T @ y
        range_res = float(np.linalg.norm(y - basis @ yc)) / y_norm
    return Conditioned(
        A=np.ascontiguousarray(Ac / sigma1),
        y=np.asarray(yc / y_norm),
        basis=basis,
        sigma1=sigma1,
        x_scale=y_norm / sigma1,
        y_norm=y_norm,
        rank=rank,
        m=m,
        range_residual=range_res,
    )


#: Power iterations on ``A^* A`` for the scale of a large A.
_POWER_STEPS = 8


def norm_scale(problem: Problem) -> float:
    """The scale the truth divides A by, about ``||A||_2``: :attr:`Problem.norm_at_hand` if
    known, else a short power iteration (not :attr:`Problem.norm_estimate`, which says how
    an exact norm was found).

    ``Problem.norm`` is exact but costs an m x m Gram product for a dense A (measured
    10 s of a 20 s truth on a loaded machine at 1000 x 5000); 20 products with A and
    A^* cost ~1 % of that; the estimate is a lower bound, within tens of per cent after
    8 steps (a scale, not a tolerance).
    """
    known = problem.norm_at_hand
    if known is not None:
        return known or 1.0
    rng = np.random.default_rng(0)
    v = rng.standard_normal(problem.n)
    if np.issubdtype(problem.dtype, np.complexfloating):
        v = v + 1j * rng.standard_normal(problem.n)
    v /= np.linalg.norm(v)
    sigma2 = 0.0
    for _ in range(_POWER_STEPS):
        u = problem.rmatvec(problem.matvec(v))
        sigma2 = float(np.linalg.norm(u))
        if sigma2 == 0.0:
            return 1.0
        v = u / sigma2
    return float(np.sqrt(sigma2))


def scale_operator(problem: Problem) -> Conditioned:
    """Scaling only, for an operator kept as one: ``A' = A / ||A||_2`` (a LinearOperator).

    No SVD and no row compression (an operator has neither); the rank is the family's
    ``meta['rank']`` when stated, else taken as m. Columns of ``A'`` come from
    :func:`~benchharness.linalg.columns` (A applied to unit vectors).
    """
    from scipy.sparse.linalg import aslinearoperator

    m = problem.m
    sigma1 = norm_scale(problem)
    y_norm = float(np.linalg.norm(problem.y)) or 1.0
    op = aslinearoperator(problem.A) * (1.0 / sigma1)
    stated = getattr(problem.A, "columns", None)
    if callable(stated):  # keep the closed-form columns through the scaling

        def scaled_columns(cols: np.ndarray) -> np.ndarray:
            return np.asarray(stated(cols)) * (1.0 / sigma1)

        op.columns = scaled_columns  # type: ignore[attr-defined]
    stated_gram = getattr(problem.A, "gram", None)
    if callable(stated_gram):  # and the closed-form Gram (linalg.has_gram)

        def scaled_gram(left: np.ndarray, right: np.ndarray) -> np.ndarray:
            return np.asarray(stated_gram(left, right)) * (1.0 / sigma1 ** 2)

        op.gram = scaled_gram  # type: ignore[attr-defined]
    rank = problem.rank if problem.rank is not None else m
    return Conditioned(A=op, y=problem.y / y_norm, basis=None, sigma1=sigma1,  # type: ignore[arg-type]
                       x_scale=y_norm / sigma1, y_norm=y_norm, rank=int(rank), m=m,
                       range_residual=0.0)


def scale_only(problem: Problem) -> Conditioned:
    """``A' = A / ||A||``, ``y' = y / ||y||`` without SVD or compression: an array for a
    dense A (``||A||`` by :func:`norm_scale`), :func:`scale_operator` for an operator."""
    if problem.is_operator:
        return scale_operator(problem)
    sigma1 = norm_scale(problem)
    y_norm = float(np.linalg.norm(problem.y)) or 1.0
    return Conditioned(A=np.asarray(problem.A) / sigma1, y=problem.y / y_norm, basis=None,
                       sigma1=sigma1, x_scale=y_norm / sigma1, y_norm=y_norm, rank=problem.m,
                       m=problem.m, range_residual=0.0)
