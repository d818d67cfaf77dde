"""Planted x that is, by construction, the unique LASSO minimizer at ``tau = lam``.

The L1TestPack construction (Lorenz 2013): take the certified pair (x, w) of the
``certified`` family (same parameters, same draws for the same seed) and set

    y = A x + lam w.

Then ``A^*(y - A x) = lam A^* w`` equals ``lam s`` on the support and has modulus
``lam (1 - margin) < lam`` off it: the optimality condition of
``min tau ||z||_1 + 1/2 ||A z - y||^2`` at ``tau = lam``, strictly, and with ``A_S`` of full
column rank x is its unique minimizer. ``meta["lam"]`` (= ``meta["tau"]``) is that
tau, and ``meta["alpha"] = lam / ||A^* y||_inf`` the same value in the paper's
convention.

What the fields hold: ``x_true`` is the planted x; ``b = A x`` (the BP-clean data);
``lam w`` is part of the data, not noise, so ``noise`` is only the random term and

    y = b + lam * certificate_w + noise.

With ``beta > 0`` the noise has standard deviation ``beta ||A x + lam w|| / sqrt(m)``
and x is no longer the exact LASSO minimizer; at ``beta = 0`` it is.

**Given alpha instead of lam.** A case sets tau through ``alpha`` (``tau = alpha
||A^* y||_inf``), and an absolute lam is hit by no round alpha. So ``alpha`` in (0, 1)
may be given instead: lam is then the root of ``lam = alpha ||A^*(A x + lam w)||_inf``,
and a cell at that alpha runs at ``tau = lam`` (to round-off), where x is the exact
answer. With ``mu = 1 / lam``, ``h(mu) = ||mu A^* A x + A^* w||_inf`` is convex with
``h(0) = ||A^* w||_inf = 1``, so ``h(mu) = 1 / alpha > 1`` has exactly one root in
``mu > 0``, found by bracketing and ``scipy.optimize.brentq``. The root is taken on
the noise-free data (with ``beta > 0`` x is not the minimizer anyway).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from ..errors import InvalidParameter
from ..problem import Problem
from ._common import add_noise, is_real, streams
from ._planted import check_params, plant
from .partial_dct import PartialDCT

__all__ = ["NAME", "make"]

NAME = "certified_lasso"


def make(
    *,
    seed: int = 0,
    beta: float = 0.0,
    m: int = 100,
    n: int = 400,
    k: int = 10,
    lam: float | None = None,
    alpha: float | None = None,
    complex: bool = False,
    dynamic_range: str = "low",
    matrix: str = "gaussian",
    min_margin: float = 0.05,
) -> Problem:
    """A planted k-sparse x that is the unique LASSO minimizer at tau = lam (y = A x + lam w).

    Parameters are those of ``certified`` (``matrix="partial_dct"`` included: the
    operator, with its ``rows``, ``rank`` and ``norm`` in ``meta``), plus at most one of
    ``lam > 0``, the LASSO
    weight tau at which x is exact (default 0.1), and ``alpha`` in (0, 1), the same
    point in the paper's convention ``tau = alpha ||A^* y||_inf`` (module notes).
    """
    check_params(m, n, k, complex, dynamic_range, matrix, min_margin)
    if lam is not None and alpha is not None:
        raise InvalidParameter("give lam or alpha, not both")
    if lam is not None and not (is_real(lam) and lam > 0):
        raise InvalidParameter(f"lam must be a positive number, got {lam!r}")
    if alpha is not None and not (is_real(alpha) and 0 < alpha < 1):
        raise InvalidParameter(f"alpha must be a number in (0, 1), got {alpha!r}")
    rng_a, rng_x, rng_e = streams(seed)
    planted = plant(rng_a, rng_x, m=m, n=n, k=k, complex_=complex,
                    dynamic_range=dynamic_range, matrix=matrix, min_margin=min_margin)
    A, x = planted.A, planted.x
    b = A @ x if isinstance(A, np.ndarray) else A.matvec(x)
    if alpha is not None:
        lam = _lam_of_alpha(A, b, planted.w, float(alpha))
    elif lam is None:
        lam = 0.1
    data, e = add_noise(b + lam * planted.w, beta, rng_e)
    alpha_of_lam = lam / float(np.max(np.abs(_adjoint(A, data))))
    params = dict(m=m, n=n, k=k, lam=float(lam), complex=complex, dynamic_range=dynamic_range,
                  matrix=matrix, min_margin=float(min_margin))
    if alpha is not None:
        params["alpha"] = float(alpha)
    meta = dict(family=NAME, params=params, seed=int(seed), beta=float(beta), lam=float(lam),
                tau=float(lam), alpha=alpha_of_lam, **planted.meta())
    return Problem(A, data, x_true=x, b=b, noise=e, meta=meta)


def _adjoint(A: np.ndarray | PartialDCT, v: np.ndarray) -> np.ndarray:
    """``A^* v`` for a dense matrix or an operator."""
    return A.conj().T @ v if isinstance(A, np.ndarray) else A.rmatvec(v)


def _lam_of_alpha(A: np.ndarray | PartialDCT, b: np.ndarray, w: np.ndarray,
                  alpha: float) -> float:
    """The lam with ``lam = alpha ||A^*(b + lam w)||_inf`` (unique: module notes)."""
    c, d = _adjoint(A, b), _adjoint(A, w)
    level = 1.0 / alpha

    def h(mu: float) -> float:
        return float(np.max(np.abs(mu * c + d))) - level

    hi = 1.0 / float(np.max(np.abs(c)))  # h(0) < 0; double until h(hi) > 0 (h grows)
    while h(hi) <= 0:
        hi *= 2.0
    mu = brentq(h, 0.0, hi, xtol=1e-15 * hi, rtol=4 * np.finfo(float).eps)
    return 1.0 / mu

