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
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InvalidParameter
from ..problem import Problem
from ._certificate import check_params, plant
from ._common import add_noise, streams

__all__ = ["NAME", "make"]

NAME = "certified_lasso"


def make(
    *,
    seed: int = 0,
    beta: float = 0.0,
    m: int = 100,
    n: int = 400,
    k: int = 10,
    lam: float = 0.1,
    complex: bool = False,
    dynamic_range: str = "low",
    matrix: str = "gaussian",
    min_margin: float = 0.05,
) -> Problem:
    """A planted k-sparse x that is the unique LASSO minimizer at tau = lam (y = A x + lam w).

    Parameters are those of ``certified``, plus ``lam > 0``, the LASSO weight tau at
    which x is exact.
    """
    check_params(m, n, k, complex, dynamic_range, matrix, min_margin)
    if isinstance(lam, bool) or not isinstance(lam, (int, float)) or not (
        math.isfinite(lam) and lam > 0
    ):
        raise InvalidParameter(f"lam must be a positive number, got {lam!r}")
    rng_a, rng_x, rng_e = streams(seed)
    planted = plant(rng_a, rng_x, m=m, n=n, k=k, complex_=complex,
                    dynamic_range=dynamic_range, matrix=matrix, min_margin=min_margin)
    A, x = planted.A, planted.x
    b = A @ x
    data, e = add_noise(b + lam * planted.w, beta, rng_e)
    alpha = lam / float(np.max(np.abs(A.conj().T @ data)))
    params = dict(m=m, n=n, k=k, lam=float(lam), complex=complex, dynamic_range=dynamic_range,
                  matrix=matrix, min_margin=float(min_margin))
    meta = dict(family=NAME, params=params, seed=int(seed), beta=float(beta), lam=float(lam),
                tau=float(lam), alpha=alpha, **planted.meta())
    return Problem(A, data, x_true=x, b=b, noise=e, meta=meta)
