"""Planted x with a dual certificate proving it the unique BP solution (exact ground truth).

The matrix (unit-norm columns, Gaussian or Bernoulli, real or complex; or the
``partial_dct`` family's operator, real, never formed) and the k-sparse x are drawn,
then certified: ``A_S`` has full column rank (``meta["cond_AS"]``) and
``w = meta["certificate_w"]`` satisfies

    A_S^* w = s = x_S / |x_S|,   ||A_{S^c}^* w||_inf = 1 - margin < 1,

which makes x the unique solution of ``min ||z||_1 s.t. A z = A x``. The minimum-norm
certificate is used when it suffices, else the largest-margin one from an LP (real) or
SOCP (complex; on an operator the minimum-norm one only, computed from ``A_S`` and one
adjoint product: ``_planted``); ``meta["certificate_method"]`` says which,
``meta["certificate_margin"]`` gives ``1 - ||A_{S^c}^* w||_inf``. Draws whose margin
is below ``min_margin`` are redrawn (``meta["attempts"]`` counts them) up to a bound,
then :class:`InvalidParameter`.

With ``beta > 0`` the data are ``y = A x + e`` and x is no longer the BP solution of
``A z = y``: the certificate is about the noise-free data ``b``.
"""

from __future__ import annotations

from ..problem import Problem
from ._common import assemble, streams
from ._planted import check_params, plant

__all__ = ["NAME", "make"]

NAME = "certified"


def make(
    *,
    seed: int = 0,
    beta: float = 0.0,
    m: int = 100,
    n: int = 400,
    k: int = 10,
    complex: bool = False,
    dynamic_range: str = "low",
    matrix: str = "gaussian",
    min_margin: float = 0.05,
) -> Problem:
    """A planted k-sparse x certified (dual certificate, stored) as the unique BP solution.

    Parameters
    ----------
    m, n, k : int
        Rows, columns, nonzeros.
    complex : bool
        Complex matrix and signal (phases uniform) instead of real (signs +-1).
    dynamic_range : {"low", "high"}
        ``low``: magnitudes uniform on [1, 2]; ``high``: log-uniform on [1, 1e5], as in
        the Lorenz-Pfetsch-Tillmann basis-pursuit test set.
    matrix : {"gaussian", "bernoulli", "partial_dct"}
        Normalized Gaussian columns, or entries ``+-1/sqrt(m)`` (complex:
        ``(+-1 +-i)/sqrt(2m)``), or m random rows of the orthonormal n-point DCT-II as a
        LinearOperator (real only; ``meta`` then also holds ``rows``, ``rank = m`` and
        ``norm = 1`` as the ``partial_dct`` family's does; m x n up to 10^5 x 10^6).
    min_margin : float
        Smallest acceptable certificate margin ``1 - ||A_{S^c}^* w||_inf``, in [0, 1);
        the margin is always strictly positive.
    """
    check_params(m, n, k, complex, dynamic_range, matrix, min_margin)
    rng_a, rng_x, rng_e = streams(seed)
    planted = plant(rng_a, rng_x, m=m, n=n, k=k, complex_=complex,
                    dynamic_range=dynamic_range, matrix=matrix, min_margin=min_margin)
    params = dict(m=m, n=n, k=k, complex=complex, dynamic_range=dynamic_range, matrix=matrix,
                  min_margin=float(min_margin))
    meta = dict(family=NAME, params=params, seed=int(seed), **planted.meta())
    return assemble(planted.A, planted.x, beta=beta, noise_rng=rng_e, meta=meta)
