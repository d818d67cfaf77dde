"""The restricted BP on a working set W: ``A_W`` posed in the smaller of two forms, and
its solve by CVXPY + Clarabel (as the full-size primary).

BP restricted to W, ``min ||x_W||_1 s.t. A_W x_W = y``, has the dual
``max Re(y^* w) s.t. ||A_W^* w||_inf <= 1``; :mod:`.column_generation` prices all
columns with its w. The dense block Clarabel factorizes has ``min(r, d)`` rows,
``r = rank A_W`` and ``d = |W| - r``:

* *range form* (``d >= r``, or ``A_W`` rank-deficient): the rows compressed to the
  range of ``A_W``, ``min ||x||_1 s.t. B x = c`` with ``B = U^* A_W`` (r x |W|),
  ``c = U^* y``; the dual maps back as ``w = U w'``.
* *null-space form* (``A_W`` of full row rank and ``d < r``: noisy data, whose BP
  solution has about m nonzeros): with ``A_W^* = Q_1 R_1`` (QR), ``N = Q_2`` a basis
  of the null space and ``x_p = Q_1 R_1^{-*} y``, ``min ||x||_1 s.t. x - N z = x_p``.
  Its multiplier g is a subgradient of ``||x||_1`` with ``N^* g = 0``, i.e.
  ``g = A_W^* w`` with ``w = R_1^{-1} Q_1^* g``. On the 1000 x 5000 noisy Gaussian
  (``|W| ~ 1080``, d ~ 80) this replaces a 1000-row dense block by an 80-column one.

A W whose range misses y is *infeasible*: :attr:`Restricted.farkas` holds
``r = y - P_{range A_W} y``, along which the loop grows W.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import cvxpy as cp
import numpy as np
import scipy.linalg as sla

from ..linalg import rcond_triangular
from ..problem import FEASIBILITY_RTOL
from . import restricted
from .compression import Block
from .restricted import compress_rows, range_rows
from .settings import TruthSettings
from .solvers import SolveOutcome, cvxpy_

__all__ = ["SINGULAR_RCOND", "Restricted", "restrict", "solve_by_cvxpy"]

#: Reciprocal condition number below which a triangular factor counts as singular.
SINGULAR_RCOND = 1e-10


@dataclass(frozen=True, eq=False)
class Restricted:
    """``A_W`` factored for one restricted solve (see the module docstring).

    ``form`` is ``"range"`` (``B``, ``c``, ``basis``: ``w = basis w'``, None for the
    identity) or ``"null"`` (``N``, ``x_p``, ``Q1``, ``R1``: ``w = R1^{-1} Q1^* g``).
    ``residual`` is ``||y - P y|| / ||y||`` with P the projector on the range of
    ``A_W``; ``farkas`` the vector ``y - P y`` when that exceeds ``FEASIBILITY_RTOL``.
    """

    form: str
    rank: int
    residual: float
    farkas: np.ndarray | None = None
    B: np.ndarray | None = None
    c: np.ndarray | None = None
    basis: np.ndarray | None = None
    N: np.ndarray | None = None
    x_p: np.ndarray | None = None
    Q1: np.ndarray | None = None
    R1: np.ndarray | None = None
    upper: bool = False  # B upper triangular (range form: :attr:`.compression.Rows.upper`)

    @property
    def feasible(self) -> bool:
        return self.farkas is None

    def dual(self, multiplier: np.ndarray) -> np.ndarray:
        """The restricted dual w (m,) from the solver's multiplier of this form."""
        if self.form == "null":
            assert self.Q1 is not None and self.R1 is not None
            return np.asarray(sla.solve_triangular(self.R1, self.Q1.conj().T @ multiplier))
        return multiplier if self.basis is None else self.basis @ multiplier


def _range_form(rows: restricted.Rows, y: np.ndarray) -> Restricted:
    rel = rows.residual_norm(y)
    farkas = rows.residual if rel > FEASIBILITY_RTOL else None
    return Restricted(form="range", rank=rows.rank, residual=rel, farkas=farkas, B=rows.B,
                      c=rows.c, basis=rows.basis, upper=rows.upper)


def restrict(AW: Block, y: np.ndarray) -> Restricted:
    """``A_W`` (m x k) posed for the restricted BP: the null-space form when ``A_W`` has
    full row rank and ``k - m < m``, else the rows compressed (:func:`.compress_rows`)."""
    m, k = AW.shape
    if k < m:
        return _range_form(compress_rows(AW, y), y)
    assert isinstance(AW, np.ndarray)  # a Gram block has k <= m / 2 (compression.use_gram)
    Q, R = np.linalg.qr(AW.conj().T, mode="complete")
    R1 = R[:m]
    if rcond_triangular(R1) <= SINGULAR_RCOND:  # dependent rows: keep the numerical range
        return _range_form(range_rows(AW, y), y)
    if k - m >= m:
        return _range_form(compress_rows(AW, y), y)
    Q1 = Q[:, :m]
    x_p = Q1 @ sla.solve_triangular(R1, y, trans="C")
    return Restricted(form="null", rank=m, residual=0.0, N=Q[:, m:], x_p=x_p, Q1=Q1, R1=R1)


def solve_by_cvxpy(
    sys: Restricted, settings: TruthSettings
) -> tuple[SolveOutcome, np.ndarray | None]:
    """CVXPY + Clarabel on the restricted BP in the form of ``sys``; (outcome on W, w)."""
    t0 = time.perf_counter()
    if sys.form == "null":
        assert sys.N is not None and sys.x_p is not None
        k, d = sys.N.shape
        cplx = bool(np.iscomplexobj(sys.N) or np.iscomplexobj(sys.x_p))
        x = cp.Variable(k, complex=cplx)
        if d:
            z = cp.Variable(d, complex=cplx)
            eq = x - sys.N @ z == sys.x_p
        else:  # |W| = m: x = x_p (CVXPY refuses an empty complex N)
            eq = x == sys.x_p
    else:
        assert sys.B is not None and sys.c is not None
        k = sys.B.shape[1]
        cplx = bool(np.iscomplexobj(sys.B) or np.iscomplexobj(sys.c))
        x = cp.Variable(k, complex=cplx)
        eq = sys.B @ x == sys.c
    prob = cp.Problem(cp.Minimize(cp.norm1(x)), [eq])
    build = time.perf_counter() - t0
    run = cvxpy_.run(prob, settings)
    found = run.status in ("optimal", "inaccurate") and x.value is not None
    w = None
    if found and eq.dual_value is not None:
        # CVXPY's multiplier has the opposite sign of w (A^* w in d||x||_1).
        w = sys.dual(-np.asarray(eq.dual_value).ravel())
    out = SolveOutcome(
        solver=cvxpy_.NAME, version=cvxpy_.version(), status=run.status,
        x=np.asarray(x.value).ravel() if found else None, dual=w,
        seconds=time.perf_counter() - t0, setup_seconds=build + run.compile_seconds,
        iterations=run.iterations, message=run.message,
    )
    return out, w
