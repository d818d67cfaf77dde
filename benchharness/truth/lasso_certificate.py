"""The LASSO optimality certificate: the subgradient (KKT) condition, checked in numpy.

x minimizes ``P(x) = tau ||x||_1 + 1/2 ||A x - y||^2`` exactly when

.. math::

    g = A^*(y - A x) \\in \\tau\\, \\partial\\|x\\|_1 :\\quad
    g_i = \\tau \\operatorname{sign}(x_i) \\ (x_i \\ne 0), \\qquad |g_i| \\le \\tau \\ (x_i = 0).

``kkt_residual`` is the largest violation divided by tau. The fit ``A x`` and hence g
are the same at every minimizer, every minimizer is supported in the equicorrelation
set ``E = {i : |g_i| = tau}`` with the phases ``s_E = g_E / tau``, and two minimizers
differ by ``diag(s_E) c`` with c real and ``A_E diag(s_E) c = 0``; so the minimizer is
unique when ``A_E diag(s_E)`` is injective on real vectors -- for real data the
injectivity of ``A_E`` [1]_, for complex data possible up to ``|E| = 2m``.
Numerically E is S plus the off-support i with ``|g_i| > (1 - UNIQUE_MARGIN) tau``.
(At ``tau = ||A^* y||_inf`` the solution 0 is unique with ``|g_i| = tau`` at one i:
strict complementarity is sufficient, not necessary.)

Independently of the support, the dual ``D(w) = Re(y^* w) - 1/2 ||w||^2`` over
``||A^* w||_inf <= tau`` gives a certified bound: for ``w = s (y - A x)`` scaled by
``s = min(1, tau / ||A^*(y - A x)||_inf)``, ``0 <= P(x) - P(x*) <= P(x) - D(w)``
(:func:`lasso_duality_gap`); at the solution the gap is 0.

References
----------
.. [1] R. J. Tibshirani, "The lasso problem and uniqueness", Electron. J. Statist. 7,
   2013, Lemma 2.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..linalg import Matrix, columns, matvec, rmatvec
from .compression import SupportFit
from .refine import (
    equicorrelation_candidates,
    injective_on_phases,
    refine_lasso,
    sign,
    support_candidates,
)
from .settings import CERT_TOL, UNIQUE_MARGIN

__all__ = ["LassoCertificate", "check_lasso", "lasso_duality_gap", "lasso_optimality_check",
           "lasso_objective"]

#: A certified refinement with KKT residual and gap below this is exact to round-off.
_ROUND_OFF = 1e-11


@dataclass(frozen=True, eq=False)
class LassoCertificate:
    """The residuals of the LASSO optimality conditions at one x.

    Attributes
    ----------
    kkt_residual : ``max_i dist(g_i, tau d|x_i|) / tau`` with ``g = A^*(y - A x)``
    duality_gap : ``(P(x) - D(w)) / P(x)`` for the scaled residual w (certified)
    off_support_max : ``max_{x_i = 0} |g_i| / tau``
    passed : ``kkt_residual <= tol`` and ``duality_gap <= tol``
    unique : ``A_E diag(s_E)`` injective on real vectors, E the (numerical)
        equicorrelation set; decided only for a certificate that passed (False
        otherwise: a non-optimal x has no uniqueness to prove)
    """

    kkt_residual: float
    duality_gap: float
    off_support_max: float
    passed: bool
    unique: bool
    tol: float
    support: np.ndarray = field(repr=False)

    @property
    def certified(self) -> bool:
        return self.passed and self.unique

    @property
    def violation(self) -> float:
        return max(self.kkt_residual, self.duality_gap) / self.tol

    def residuals(self) -> dict[str, float]:
        return {
            "kkt_residual": self.kkt_residual,
            "duality_gap": self.duality_gap,
            "off_support_max": self.off_support_max,
            "support_size": float(self.support.size),
        }

    def describe(self) -> str:
        verdict = ("certified unique optimum" if self.certified else
                   "optimal, uniqueness not certified" if self.passed else "not certified")
        return (f"{verdict}: KKT {self.kkt_residual:.1e}, gap {self.duality_gap:.1e}, "
                f"max off-support |g|/tau {self.off_support_max:.6f}, |S| = {self.support.size}, "
                f"tol {self.tol:g}")


def lasso_objective(A: Matrix, y: np.ndarray, x: np.ndarray, tau: float) -> float:
    """``tau ||x||_1 + 1/2 ||A x - y||^2``."""
    r = matvec(A, x) - y
    return float(tau * np.abs(x).sum() + 0.5 * np.vdot(r, r).real)


def lasso_duality_gap(A: Matrix, y: np.ndarray, x: np.ndarray, tau: float) -> float:
    """Relative certified gap ``(P(x) - D(w)) / max(P(x), tiny)`` for any x.

    ``w = s (y - A x)`` with ``s = min(1, tau / ||A^* (y - A x)||_inf)`` is dual feasible.
    """
    r = y - matvec(A, x)
    g = float(np.max(np.abs(rmatvec(A, r)))) if r.size else 0.0
    s = 1.0 if g <= tau else tau / g
    w = s * r
    primal = float(tau * np.abs(x).sum() + 0.5 * np.vdot(r, r).real)
    dual = float(np.vdot(y, w).real - 0.5 * np.vdot(w, w).real)
    return max(primal - dual, 0.0) / max(primal, np.finfo(float).tiny)


def _unique_sets(sets: list[np.ndarray]) -> list[np.ndarray]:
    seen: set[bytes] = set()
    out = []
    for S in sets:
        key = np.sort(S).tobytes()
        if key not in seen:
            seen.add(key)
            out.append(np.sort(S))
    return out


def check_lasso(
    A: Matrix,
    y: np.ndarray,
    x: np.ndarray,
    tau: float,
    *,
    support: np.ndarray | None = None,
    tol: float = CERT_TOL,
) -> LassoCertificate:
    """Measure the LASSO optimality conditions of x *as given*.

    ``support`` defaults to the exact nonzeros of x: an interior-point x with 1e-12
    everywhere fails uniqueness (and the KKT on its tiny entries); refine it first
    (:func:`lasso_optimality_check`).
    """
    x = np.asarray(x)
    if support is None:
        support = np.flatnonzero(x)
    support = np.asarray(support, dtype=int)
    g = rmatvec(A, y - matvec(A, x))
    on = np.zeros(x.size, dtype=bool)
    on[support] = True
    a = np.abs(x)
    s = np.zeros_like(g)
    nz = on & (a > 0)
    s[nz] = x[nz] / a[nz]
    viol_on = float(np.max(np.abs(g[on] - tau * s[on]))) if on.any() else 0.0
    ag_off = np.abs(g[~on])
    off_max = float(ag_off.max()) / tau if ag_off.size else 0.0
    kkt = max(viol_on / tau, max(off_max - 1.0, 0.0))
    gap = lasso_duality_gap(A, y, x, tau)
    tight = np.flatnonzero(~on)[ag_off > (1.0 - UNIQUE_MARGIN) * tau]
    E = np.union1d(support, tight)
    # Injective on real vectors needs |E| <= m real equations (2m complex): a larger E
    # (an x far from optimal has |g| > tau almost everywhere) is decided without
    # forming A_E, which for an operator would mean |E| products.
    # Only a passing x needs it: a failed candidate (the refinement tries several) can
    # have a large E, and its A_E cost 37 s and gigabytes at m = 10^5 for nothing.
    m = int(A.shape[0])
    cplx = bool(np.issubdtype(A.dtype, np.complexfloating) or np.iscomplexobj(g))
    passed = bool(kkt <= tol and gap <= tol)
    unique = passed and E.size <= (2 * m if cplx else m) and _injective(A, E, sign(g[E]), cplx)
    return LassoCertificate(kkt_residual=kkt, duality_gap=gap, off_support_max=off_max,
                            passed=passed, unique=bool(unique),
                            tol=tol, support=support)


def _injective(A: Matrix, E: np.ndarray, s: np.ndarray, cplx: bool) -> bool:
    """``A_E diag(s)`` injective on real vectors; through the closed-form Gram when A has one."""
    if not cplx and E.size and SupportFit.gram_path(A, E.size):
        return SupportFit.of(A, E) is not None
    return injective_on_phases(columns(A, E), s)


def lasso_optimality_check(
    A: Matrix,
    y: np.ndarray,
    x: np.ndarray,
    tau: float,
    *,
    max_size: int | None = None,
    scale: float | None = None,
    tol: float = CERT_TOL,
) -> tuple[np.ndarray, LassoCertificate]:
    """Refine a solver's LASSO x on candidate supports and certify the best refinement.

    Returns ``(x_hat, certificate)``; ``x_hat`` is x itself when no refinement is
    better than x (then the certificate is of x on its 1e-12 support).
    """
    m, n = A.shape
    cplx = bool(np.iscomplexobj(A) or np.iscomplexobj(y))
    # Unique minimizers have |S| <= m (real) or |S| <= 2m - 1 (complex; see check_lasso).
    limit = (2 * m - 1 if cplx else m) if max_size is None else max_size
    if scale is None:
        scale = float(np.linalg.norm(y)) / max(float(np.linalg.norm(A, 2)), np.finfo(float).tiny)
    best_x = np.asarray(x)
    a = np.abs(best_x)
    S0 = np.flatnonzero(a > 1e-12 * a.max()) if a.size and a.max() > 0 else np.array([], int)
    best = check_lasso(A, y, best_x, tau, support=S0, tol=tol)
    g = rmatvec(A, y - matvec(A, best_x))
    # The empty support first: at tau = ||A^* y||_inf both 0 and a round-off x_i fit,
    # and 0 is the answer (the early stop below would otherwise keep the first).
    candidates = [np.array([], dtype=int)]
    candidates += equicorrelation_candidates(np.abs(g) / tau, max_size=limit)
    candidates += support_candidates(x, max_size=limit, scale=scale)
    # A second start whose signs (phases) are those of g / tau, which the solution has
    # on its support: better than the raw x's where its entries are tiny.
    x_raw = np.asarray(x)
    a = np.abs(x_raw)
    x_g = np.where(a > 0, a, np.finfo(float).eps * max(float(a.max()), 1.0)) * sign(g)
    for S in _unique_sets(candidates):
        for start in (x_raw, x_g):
            xh = refine_lasso(A, y, tau, S, start)
            if xh is None:
                continue
            cert = check_lasso(A, y, xh, tau, support=S, tol=tol)
            if (cert.certified, cert.passed, -cert.violation) > (
                best.certified, best.passed, -best.violation
            ):
                best, best_x = cert, xh
            if cert.certified:
                break
        if best.certified and max(best.kkt_residual, best.duality_gap) <= _ROUND_OFF:
            break  # exact to round-off: no other support can do better
    return best_x, best
