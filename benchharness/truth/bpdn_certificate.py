"""The BPDN optimality certificate: a LASSO certificate at the tau where ``||r|| = sigma``.

For ``sigma < ||y||`` let x be a LASSO minimizer at ``tau > 0`` with
``||y - A x||_2 = sigma``. Every z with ``||A z - y|| <= sigma`` then has

.. math::

    \\tau \\|z\\|_1 + \\tfrac12 \\sigma^2 \\ \\ge\\ \\tau \\|z\\|_1 + \\tfrac12 \\|A z - y\\|^2
    \\ \\ge\\ \\tau \\|x\\|_1 + \\tfrac12 \\sigma^2 ,

so ``||z||_1 >= ||x||_1``: x solves BPDN at sigma. An equal-l1 z would be a LASSO
minimizer too, so x is the unique BPDN solution when it is the unique LASSO minimizer
[1]_. Both conditions are checked on the original A and y, none is assumed: the LASSO
KKT condition and duality gap at ``tau = ||A^*(y - A x)||_inf``
(:func:`~.lasso_certificate.check_lasso`) and the fit.

The fit is met only to a tolerance, ``||r|| = sigma (1 + e)``, and the chain above then
bounds the l1 norm only to ``| ||r||^2 - sigma^2 | / (2 tau)`` (exactly, for a feasible
x: every feasible z has ``||z||_1 >= ||x||_1`` minus it; to first order past the
constraint). Near the least residual ``min ||A x - y||`` tau tends to 0 and that bound
grows without limit for a fixed e: two LASSO points 3 % apart in l1 both fit a sigma to
1e-6. So the fit is judged twice: ``| ||r|| - sigma | / sigma`` (feasibility) and
``| ||r||^2 - sigma^2 | / (2 tau ||x||_1)`` (the l1 norm's relative gap), both to tol.

A solver's x meets the constraint to its own tolerance (1e-9 or so), and refining it on
its support at fixed tau (:func:`~.refine.refine_lasso`) keeps that error. So tau is
refined too: on the certified support S with its signs, ``x_S(tau)`` is the LASSO
stationary point and ``f(tau) = ||y - A x_S(tau)|| - sigma`` is smooth (affine ``x_S``
for real data); a few secant steps on f find the tau with ``||r|| = sigma`` to
round-off -- a point on the Pareto curve of van den Berg and Friedlander, found on a
fixed support where it is exact.

For ``sigma >= ||y||``, x = 0 is feasible and the unique point of least l1 norm.

References
----------
.. [1] E. van den Berg, M. P. Friedlander, "Probing the Pareto frontier for basis
   pursuit solutions", SIAM J. Sci. Comput. 31(2), 2008 (BPDN(sigma) = LASSO(tau) on
   the Pareto curve).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..linalg import Matrix, matvec, rmatvec
from .lasso_certificate import LassoCertificate, check_lasso, lasso_optimality_check
from .refine import refine_lasso
from .settings import CERT_TOL

__all__ = ["BPDNCertificate", "check_bpdn", "bpdn_optimality_check", "match_sigma"]

#: Secant steps on tau allowed when matching ``||r|| = sigma`` on a fixed support.
_SECANT_STEPS = 30


@dataclass(frozen=True, eq=False)
class BPDNCertificate:
    """The BPDN optimality conditions at one x: the LASSO certificate at ``tau`` plus the fit.

    ``sigma_residual`` is ``| ||y - A x|| - sigma | / sigma``, ``l1_gap`` the bound on
    the l1 norm's relative gap the fit leaves, ``| ||r||^2 - sigma^2 | / (2 tau ||x||_1)``
    (module notes); ``passed`` needs the LASSO certificate to pass and both at most
    ``tol``; ``unique`` is the LASSO's.
    """

    lasso: LassoCertificate
    tau: float
    sigma_residual: float
    tol: float
    l1_gap: float

    @property
    def passed(self) -> bool:
        return (self.lasso.passed and self.sigma_residual <= self.tol
                and self.l1_gap <= self.tol)

    @property
    def unique(self) -> bool:
        return self.passed and self.lasso.unique

    @property
    def certified(self) -> bool:
        return self.passed and self.unique

    @property
    def support(self) -> np.ndarray:
        return self.lasso.support

    @property
    def violation(self) -> float:
        return max(self.lasso.violation, self.sigma_residual / self.tol,
                   self.l1_gap / self.tol)

    def residuals(self) -> dict[str, float]:
        return {**self.lasso.residuals(), "sigma_residual": self.sigma_residual,
                "l1_gap": self.l1_gap, "tau": self.tau}

    def describe(self) -> str:
        return (f"{self.lasso.describe()}; | ||r|| - sigma | / sigma {self.sigma_residual:.1e}, "
                f"l1 gap {self.l1_gap:.1e} at tau {self.tau:.6e}")


def _residual_norm(A: Matrix, y: np.ndarray, x: np.ndarray) -> float:
    return float(np.linalg.norm(y - matvec(A, x)))


def check_bpdn(A: Matrix, y: np.ndarray, x: np.ndarray, sigma: float, *,
               tau: float | None = None, support: np.ndarray | None = None,
               tol: float = CERT_TOL) -> BPDNCertificate:
    """Measure the BPDN optimality conditions of x as given (``sigma < ||y||``).

    ``tau`` defaults to ``||A^*(y - A x)||_inf``, the only tau at which a nonzero x can
    satisfy the LASSO conditions.
    """
    x = np.asarray(x)
    r = y - matvec(A, x)
    if tau is None:
        tau = float(np.max(np.abs(rmatvec(A, r))))
    lc = check_lasso(A, y, x, tau, support=support, tol=tol)
    r_norm = float(np.linalg.norm(r))
    fit = abs(r_norm - sigma) / sigma
    excess = abs(r_norm - sigma) * (r_norm + sigma)  # | ||r||^2 - sigma^2 |, no cancellation
    scale = 2.0 * float(tau) * float(np.sum(np.abs(x)))
    l1_gap = excess / scale if scale > 0 else (0.0 if excess == 0 else float("inf"))
    return BPDNCertificate(lasso=lc, tau=float(tau), sigma_residual=fit, tol=tol,
                           l1_gap=l1_gap)


def match_sigma(A: Matrix, y: np.ndarray, sigma: float, support: np.ndarray, x: np.ndarray,
                tau: float) -> tuple[np.ndarray, float] | None:
    """``(x_S(tau*), tau*)`` with ``||y - A x_S(tau*)|| = sigma`` by secant steps on tau,
    the signs (phases) of x kept on S; None when a step leaves them (S was wrong)."""
    def f(t: float, start: np.ndarray) -> tuple[np.ndarray | None, float]:
        xt = refine_lasso(A, y, t, support, start)
        return xt, (float("nan") if xt is None else _residual_norm(A, y, xt) - sigma)

    x0, f0 = f(tau, x)
    if x0 is None:
        return None
    t0, t1 = tau, tau * (1.0 - 1e-6 * np.sign(f0 or 1.0))
    x1, f1 = f(t1, x0)
    best = (abs(f0), x0, t0)
    for _ in range(_SECANT_STEPS):
        if x1 is None or not np.isfinite(f1):
            break
        best = min(best, (abs(f1), x1, t1), key=lambda b: b[0])
        if abs(f1) <= 1e-15 * sigma or f1 == f0:
            break
        t2 = t1 - f1 * (t1 - t0) / (f1 - f0)
        if not (np.isfinite(t2) and t2 > 0):
            break
        t0, f0 = t1, f1
        t1 = t2
        x1, f1 = f(t1, x1)
    return best[1], best[2]


def bpdn_optimality_check(A: Matrix, y: np.ndarray, x: np.ndarray, sigma: float, *,
                          scale: float | None = None, tol: float = CERT_TOL
                          ) -> tuple[np.ndarray, BPDNCertificate]:
    """Refine a solver's BPDN x (support, then tau) and certify the refinement.

    Returns ``(x_hat, certificate)``; x_hat is the best candidate found (x itself when
    no refinement did better).
    """
    x = np.asarray(x)
    tau = float(np.max(np.abs(rmatvec(A, y - matvec(A, x)))))
    best = check_bpdn(A, y, x, sigma, tau=tau, tol=tol)
    best_x = x
    x_hat, lc = lasso_optimality_check(A, y, x, tau, scale=scale, tol=tol)
    if lc.passed:
        candidate = check_bpdn(A, y, x_hat, sigma, tau=tau, support=lc.support, tol=tol)
        if candidate.violation < best.violation:
            best, best_x = candidate, x_hat
        matched = match_sigma(A, y, sigma, lc.support, x_hat, tau)
        if matched is not None:
            xm, tm = matched
            candidate = check_bpdn(A, y, xm, sigma, tau=tm, support=lc.support, tol=tol)
            if (candidate.certified, -candidate.violation) >= (best.certified, -best.violation):
                best, best_x = candidate, xm
    return best_x, best
