"""BPDN on a working set: the restricted SOCP and its pricing rule.

Restricted to the columns W, with the rows compressed (:func:`~.restricted.compress_rows`:
``||A_W x - y||^2 = ||B x - c||^2 + rho^2``, rho the part of y outside the range of
A_W), BPDN at sigma is

.. math::

    \\min \\|x\\|_1 \\quad \\text{s.t.} \\quad \\|B x - c\\|_2 \\le \\sqrt{\\sigma^2 - \\rho^2},

feasible exactly when ``rho < sigma``. Its solution x (with ``r = y - A x != 0``) solves
the restricted LASSO at ``tau = ||A_W^* r||_inf`` (the multiplier of the cone is
``||r|| / tau``), so it solves BPDN on all n columns when the LASSO's KKT condition
holds off W, ``|a_j^* r| <= tau`` -- LASSO's pricing rule at that tau
(:mod:`.working_set`). A W whose range is farther than sigma from y grows along the
residual ``y - P y``, as BP's Farkas rounds do; if that residual is orthogonal to all of
A, no x at all reaches sigma (``infeasible``).
"""

from __future__ import annotations

from collections.abc import Callable

import cvxpy as cp
import numpy as np

from ..linalg import Matrix, matvec
from .compression import Block
from .restricted import INITIAL_SIZE, Rows, Step, compress_rows, grow_along, range_rows
from .settings import TruthSettings
from .solvers import SolveOutcome, cvxpy_, spgl1_
from .working_set import KKT_TOL, NEAR

__all__ = ["BPDNProgram", "BPDNPricing", "FIT_RTOL", "FIRST_ORDER_FROM", "first_order"]

#: A working set fits y to sigma when its residual rho is below ``(1 - FIT_RTOL) sigma``
#: (a bound ``sqrt(sigma^2 - rho^2)`` of round-off size is no restricted problem).
FIT_RTOL = 1e-9

#: ``|a_j^* r| <= _FARKAS_RTOL ||r||`` on all columns: r is orthogonal to the range of A.
_FARKAS_RTOL = 1e-10

#: Columns added per round when W cannot fit y: at least this many.
_ADD_MIN = 16

#: From this many entries of the compressed rows B on, the restricted problem goes to
#: SPGL1 instead of an interior point: the SOCP on a dense B has that many nonzeros and
#: Clarabel's factorization grows with the cube of |W| (16 s at |W| = 1024 and 171 s at
#: 2048 on a 2e4 x 1e5 partial DCT, where SPGL1 on all n columns takes 0.5 s). The
#: first-order x is made exact on its support by the certificate's refinement. The
#: paper's imaging matrix (B at most 100 x 1681) stays with the interior point, where
#: SPGL1 is slow on its coherent columns.
FIRST_ORDER_FROM = 512 * 512


def first_order(B: np.ndarray) -> bool:
    """Whether a restricted BPDN on the compressed rows B is SPGL1's (else Clarabel's)."""
    return B.size >= FIRST_ORDER_FROM


class BPDNProgram:
    """``min ||x||_1 s.t. ||B x - c|| <= s`` in CVXPY, s a Parameter (DPP across sigma).

    Complex data through the real embedding (as :class:`~.lasso_program.LassoProgram`:
    CVXPY's own complex path canonicalizes many times slower).
    """

    def __init__(self, B: np.ndarray, c: np.ndarray) -> None:
        self.k = k = B.shape[1]
        self.is_complex = cplx = bool(np.iscomplexobj(B) or np.iscomplexobj(c))
        self.bound = cp.Parameter(nonneg=True, value=1.0)
        if cplx:
            E = np.block([[B.real, -B.imag], [B.imag, B.real]])
            ce = np.r_[c.real, c.imag]
            self.z = cp.Variable(2 * k)
            l1 = cp.sum(cp.norm(cp.vstack([self.z[:k], self.z[k:]]), 2, axis=0))
            fit = cp.norm(E @ self.z - ce, 2)
        else:
            self.z = cp.Variable(k)
            l1 = cp.norm1(self.z)
            fit = cp.norm(B @ self.z - c, 2)
        self.problem = cp.Problem(cp.Minimize(l1), [fit <= self.bound])

    def solve(self, bound: float, settings: TruthSettings) -> SolveOutcome:
        self.bound.value = float(bound)
        run = cvxpy_.run(self.problem, settings)
        z = self.z.value
        x = None
        if run.status in ("optimal", "inaccurate") and z is not None:
            z = np.asarray(z).ravel()
            x = z[: self.k] + 1j * z[self.k:] if self.is_complex else z
        return SolveOutcome(solver=cvxpy_.NAME, version=cvxpy_.version(), status=run.status,
                            x=x, seconds=run.seconds, setup_seconds=run.compile_seconds,
                            iterations=run.iterations, message=run.message)


class BPDNPricing:
    """BPDN's pricing rule at ``sigma`` (set before each loop; one program per W)."""

    def __init__(self, A: Matrix, adjoint: Callable[[np.ndarray], np.ndarray], y: np.ndarray,
                 settings: TruthSettings) -> None:
        self.A, self.adjoint, self.y, self.settings = A, adjoint, y, settings
        self.sigma = float("nan")
        self.tau = float("nan")  # the restricted solution's tau, ||A_W^* r||_inf
        self.programs = 0
        self._W: np.ndarray | None = None
        self._program: BPDNProgram | None = None
        self._rows: Rows | None = None
        self._rho = 0.0
        #: whether the last restricted solve was SPGL1's (:func:`first_order`)
        self.first_order = False

    def _rows_for(self, W: np.ndarray, AW: Block) -> Rows:
        if self._rows is None or self._W is None or not np.array_equal(W, self._W):
            self._rows = compress_rows(AW, self.y)
            self._program = None
            self._rho = float(np.linalg.norm(self._rows.residual))
            self._W = W.copy()
        return self._rows

    def _solve(self, rows: Rows, bound: float) -> SolveOutcome:
        self.first_order = first_order(rows.B)
        if self.first_order:
            out = spgl1_.solve_bpdn(rows.B, rows.c, bound, self.settings)
            if out.found:
                return out
        if self._program is None:
            self._program = BPDNProgram(rows.B, rows.c)
            self.programs += 1
        return self._program.solve(bound, self.settings)

    def step(self, W: np.ndarray, AW: Block) -> Step:
        rows = self._rows_for(W, AW)
        rho = self._rho
        if rho >= (1.0 - FIT_RTOL) * self.sigma:
            grow = self._grow_fit(W, rows.residual, rho)
            if grow.outcome.status != "infeasible" or rho > self.sigma:
                return grow
            # no column off W fits y better (W reaches A's least residual, by the Farkas
            # test) and sigma is at or above it: feasible, with little room left (sigma =
            # rho (1 + 1e-9) leaves 4.5e-5 sigma), which W's own program is given
        out = self._solve(rows, np.sqrt(max(self.sigma ** 2 - rho ** 2, 0.0)))
        if out.status == "infeasible":  # |W| >= m but A_W rank-deficient: its range
            rows = range_rows(AW, self.y)  # is farther than sigma from y
            return self._grow_fit(W, rows.residual, float(np.linalg.norm(rows.residual)))
        if not out.found:
            return Step(out)
        assert out.x is not None
        x = np.zeros(self.A.shape[1], dtype=np.result_type(out.x, self.y))
        x[W] = out.x
        g = np.abs(self.adjoint(self.y - matvec(self.A, x)))  # the full operator's residual
        on = float(g[W].max()) if W.size else 0.0
        self.tau = on if on > 0 else float(g.max())
        v = g / self.tau
        v[W] = 0.0
        if not np.any(v > 1.0 + KKT_TOL):
            return Step(out)
        return Step(out, scores=v - (1.0 - NEAR), count=max(INITIAL_SIZE, W.size))

    def _grow_fit(self, W: np.ndarray, residual: np.ndarray, rho: float) -> Step:
        def message(ratio: float) -> str:
            digits = 3 if rho > self.sigma * (1 + 1e-3) else 10  # rho and sigma apart
            return (f"BPDN: the columns of A reach y only to {rho:.{digits}e} (relative to "
                    f"||y||) > sigma = {self.sigma:.{digits}e}: max |a_j^* r| / ||r|| = "
                    f"{ratio:.1e} off the {W.size} columns used")

        return grow_along(self.adjoint, residual, W, max(_ADD_MIN, min(self.y.size, W.size)),
                          message, _FARKAS_RTOL)
