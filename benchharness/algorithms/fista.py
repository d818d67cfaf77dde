"""FISTA, the accelerated proximal gradient method of Beck and Teboulle, batched over taus."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from ..problem import Problem
from ..vocabulary import Objective
from .batch import DEFAULT_MAX_ITER, DEFAULT_TOL, TauBatch
from .fused import threshold_step
from .prox import expand_thresholds
from .references import References
from .steps import lipschitz, proximal_step
from .trace import Trace

__all__ = ["fista"]


def fista(
    problem: Problem,
    taus: Any,
    *,
    max_iter: int = DEFAULT_MAX_ITER,
    tol: float = DEFAULT_TOL,
    references: References | Mapping[str, Any] | None = None,
    step: float | None = None,
) -> list[Trace]:
    """FISTA [1]_ (eqs. fista1-fista3) [2]_ for the LASSO, constant step ``h = 1/L``.

    Parameters
    ----------
    problem, taus, max_iter, tol, references
        As for :func:`.ista.ista`, with the same limit.
    step : float, optional
        The step h; default ``1/L``, ``L = ||A||_2^2``. The ``O(1/k^2)`` bound needs
        ``h <= 1/L``; larger steps warn.

    Returns
    -------
    list of Trace
        One per tau, in order; ``objective`` in the history is
        ``F(x_k) = tau ||x_k||_1 + ||A x_k - y||^2 / 2`` at the iterate ``x_k`` (not at
        the extrapolated point).
        The history holds every iteration up to 5000, then 100 log-spaced ones per
        decade, the budgets of ``vocabulary.BUDGETS`` and the returned iterate
        (:mod:`benchharness.algorithms.history`).

    Notes
    -----
    With :math:`x_0 = 0`, :math:`\\xi_1 = x_0`, :math:`t_1 = 1` and
    :math:`p(\\xi) = \\eta_{\\tau h}(\\xi + h A^*(y - A\\xi))`:

    .. math::

        x_k = p(\\xi_k), \\qquad
        t_{k+1} = \\frac{1 + \\sqrt{1 + 4 t_k^2}}{2}, \\qquad
        \\xi_{k+1} = x_k + \\frac{t_k - 1}{t_{k+1}} (x_k - x_{k-1}).

    For :math:`h = 1/L`, :math:`F(x_k) - F^* \\le 2L\\|x_0 - x^*\\|^2 / (k+1)^2`
    ([2]_, Thm. 4.4). Each iteration does two products: :math:`A x_k`, from which
    :math:`A\\xi_{k+1} = A x_k + \\beta_k (A x_k - A x_{k-1})` follows by linearity (so
    the residual of :math:`x_k` is known for the history at no cost), and
    :math:`A^*(y - A\\xi_{k+1})`.

    References
    ----------
    .. [1] M. Moscoso, A. Novikov, G. Papanicolaou, L. Ryzhik, "A differential equations
       approach to l1-minimization with applications to array imaging", Inverse
       Problems 28 (2012), eqs. (fista1)-(fista3).
    .. [2] A. Beck, M. Teboulle, "A fast iterative shrinkage-thresholding algorithm for
       linear inverse problems", SIAM J. Imaging Sci. 2 (2009).
    """
    h = proximal_step(problem, step, limit=1.0, method="FISTA")
    batch = TauBatch(problem, taus, algorithm="fista", objective="lasso", max_iter=max_iter,
                     tol=tol, references=references,
                     info={"step": h, "L": lipschitz(problem)})
    s = batch.live(X=batch.zeros(problem.n), AX_prev=batch.zeros(problem.m),
                   threshold=expand_thresholds(h * batch.tau, problem.n))
    t = 1.0
    for R in batch.steps(s, delta=True):  # s.D = x_k - x_{k-1}
        beta = 0.0  # xi_1 = x_0
        if batch.iteration > 1:
            t_next = (1.0 + math.sqrt(1.0 + 4.0 * t * t)) / 2.0
            beta = (t - 1.0) / t_next
            t = t_next
        if beta:
            D_AX = s.AX - s.AX_prev
            D_AX *= beta
            R_xi = R - D_AX  # y - A xi, by linearity: no product
        else:
            R_xi = R
        G = batch.adjoint(R_xi)  # A^*(y - A xi)
        s.AX_prev = s.AX
        # eta(xi + h G) in G, xi = x_k + beta (x_k - x_{k-1}) formed inside (D used up)
        s.X = threshold_step(s.X, h, G, s.threshold, D=s.D if beta else None, beta=beta)
    return batch.traces()


fista.solves = Objective.LASSO  # type: ignore[attr-defined]
