"""ISTA: proximal gradient for the LASSO ``min tau ||x||_1 + ||A x - y||^2 / 2``, batched."""

from __future__ import annotations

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

__all__ = ["ista"]


def ista(
    problem: Problem,
    taus: Any,
    *,
    max_iter: int = DEFAULT_MAX_ITER,
    tol: float = DEFAULT_TOL,
    references: References | Mapping[str, Any] | None = None,
    step: float | None = None,
) -> list[Trace]:
    """ISTA [1]_ (eq. ista) with the constant step ``h = 1/L``, ``L = ||A||_2^2``.

    Parameters
    ----------
    problem, taus, max_iter, tol, references
        The common signature (:mod:`.registry`; a dense or operator A, real or complex;
        the k taus run as the columns of an (n, k) iterate). The limit is the LASSO
        solution at each tau: 0 for ``tau >= ||A^* y||_inf``.
    step : float, optional
        The step h; default ``1/L`` (``L`` from ``Problem.norm``: an exact SVD or Gram
        eigenvalue, Lanczos for an operator).
        Converges for ``h < 2/L``; larger steps warn and may diverge.

    Returns
    -------
    list of Trace
        One per tau, in order; ``objective`` in the history is
        ``tau ||x||_1 + ||A x - y||^2 / 2``.
        The history holds every iteration up to 5000, then 100 log-spaced ones per
        decade, the budgets of ``vocabulary.BUDGETS`` and the returned iterate
        (:mod:`benchharness.algorithms.history`).

    Notes
    -----
    With :math:`x_0 = 0` and :math:`\\nabla f(x) = A^*(A x - y)`:

    .. math::

        x_{k+1} = \\eta_{\\tau h}\\big(x_k - h \\nabla f(x_k)\\big)
                = \\eta_{\\tau h}\\big(x_k + h A^*(y - A x_k)\\big).

    Two products per iteration, :math:`A x_k` (whose residual the history reuses) and
    :math:`A^* r_k`. For :math:`\\tau \\ge \\|A^* y\\|_\\infty`, :math:`x_1 = 0` exactly
    and the run stops there (with ``tol > 0``); at the boundary ``tau = ||A^* y||_inf``
    itself an entry can survive at the round-off level.

    References
    ----------
    .. [1] M. Moscoso, A. Novikov, G. Papanicolaou, L. Ryzhik, "A differential equations
       approach to l1-minimization with applications to array imaging", Inverse
       Problems 28 (2012), eq. (ista).
    .. [2] I. Daubechies, M. Defrise, C. De Mol, "An iterative thresholding algorithm
       for linear inverse problems with a sparsity constraint", Comm. Pure Appl. Math.
       57 (2004).
    """
    h = proximal_step(problem, step, limit=2.0, method="ISTA")
    batch = TauBatch(problem, taus, algorithm="ista", objective="lasso", max_iter=max_iter,
                     tol=tol, references=references,
                     info={"step": h, "L": lipschitz(problem)})
    s = batch.live(X=batch.zeros(problem.n),
                   threshold=expand_thresholds(h * batch.tau, problem.n))
    for R in batch.steps(s):
        G = batch.adjoint(R)  # A^*(y - A x_k)
        s.X = threshold_step(s.X, h, G, s.threshold)  # eta(x_k + h G), in G
    return batch.traces()


ista.solves = Objective.LASSO  # type: ignore[attr-defined]
