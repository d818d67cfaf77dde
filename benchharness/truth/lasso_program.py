"""The primary LASSO program: ``min tau ||x||_1 + 1/2 ||A x - y||^2`` in CVXPY, tau a Parameter.

One program is canonicalized once (DPP) and re-solved for every tau, the later solves
reusing CVXPY's parameter-to-data map; the speed-up over rebuilding is measured by
``benchmarks/bench_truth.py``.

Formulations, measured:

* Real data: ``cp.sum_squares(A @ x - y)``. CVXPY already introduces a residual
  variable ``r = A x - y`` with a diagonal quadratic -- identical, after
  canonicalization, to writing r by hand (450 variables both ways at 50 x 200). The
  Gram form ``x^T (A^T A) x`` puts a dense n x n block in the KKT matrix; it is kept
  as ``formulation="gram"`` for the benchmark only.
* Complex data: the real embedding ``z = (Re x, Im x)``, ``|x_j| = ||(z_j, z_{n+j})||``
  and ``A x -> [[A_r, -A_i], [A_i, A_r]] z``. CVXPY's own complex path
  (``cp.Variable(n, complex=True)`` with ``cp.sum_squares``) took 27-28 s to
  canonicalize the 100 x 1681 imaging LASSO, the embedding 1.2 s, for the same
  Clarabel problem size.
"""

from __future__ import annotations

import time

import cvxpy as cp
import numpy as np

from ..errors import InvalidParameter
from .settings import TruthSettings
from .solvers import SolveOutcome, cvxpy_

__all__ = ["LassoProgram", "FORMULATIONS"]

FORMULATIONS = ("residual", "gram")


class LassoProgram:
    """``min tau ||x||_1 + 1/2 ||A x - y||^2`` as one CVXPY problem with tau a Parameter.

    Parameters
    ----------
    A, y : ndarray
        The (conditioned) data, real or complex.
    formulation : {"residual", "gram"}
        ``residual``: ``cp.sum_squares(A @ x - y)`` (CVXPY adds r = A x - y), complex
        data through the real embedding; ``gram``: ``1/2 x^T (A^T A) x - (A^T y)^T x``
        (real data only; for measurement).
    """

    def __init__(self, A: np.ndarray, y: np.ndarray, *, formulation: str = "residual") -> None:
        if formulation not in FORMULATIONS:
            raise InvalidParameter(
                f"formulation must be one of {FORMULATIONS}, got {formulation!r}")
        self.n = n = A.shape[1]
        self.is_complex = cplx = bool(np.iscomplexobj(A) or np.iscomplexobj(y))
        self.tau = cp.Parameter(nonneg=True, value=1.0)
        if cplx:
            if formulation != "residual":
                raise InvalidParameter("the gram formulation is for real data")
            E = np.block([[A.real, -A.imag], [A.imag, A.real]])
            ye = np.r_[y.real, y.imag]
            self.z = cp.Variable(2 * n)
            moduli = cp.norm(cp.vstack([self.z[:n], self.z[n:]]), 2, axis=0)
            objective = self.tau * cp.sum(moduli) + 0.5 * cp.sum_squares(E @ self.z - ye)
        else:
            self.z = cp.Variable(n)
            if formulation == "residual":
                fit = 0.5 * cp.sum_squares(A @ self.z - y)
            else:
                G = A.T @ A
                fit = 0.5 * cp.quad_form(self.z, cp.psd_wrap((G + G.T) / 2)) - (A.T @ y) @ self.z
            objective = self.tau * cp.norm1(self.z) + fit
        self.problem = cp.Problem(cp.Minimize(objective))

    def _x(self) -> np.ndarray | None:
        z = self.z.value
        if z is None:
            return None
        z = np.asarray(z).ravel()
        return z[: self.n] + 1j * z[self.n :] if self.is_complex else z

    def solve(self, tau: float, settings: TruthSettings) -> SolveOutcome:
        """Solve at ``tau`` (conditioned units); the first call canonicalizes."""
        t0 = time.perf_counter()
        self.tau.value = float(tau)
        run = cvxpy_.run(self.problem, settings)
        x = self._x() if run.status in ("optimal", "inaccurate") else None
        return SolveOutcome(
            solver=cvxpy_.NAME, version=cvxpy_.version(), status=run.status, x=x,
            seconds=time.perf_counter() - t0, setup_seconds=run.compile_seconds,
            iterations=run.iterations, message=run.message,
        )
