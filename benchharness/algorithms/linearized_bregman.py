"""Linearized Bregman iteration for basis pursuit (Yin, Osher, Goldfarb, Darbon 2008), batched."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ..errors import InvalidParameter
from ..problem import Problem
from ..vocabulary import Objective
from .batch import DEFAULT_MAX_ITER, DEFAULT_TOL, LiveState, TauBatch
from .norms import TINY, column_norms
from .prox import expand_thresholds, soft_threshold_positive
from .references import References
from .steps import lipschitz
from .trace import Trace

__all__ = ["linearized_bregman"]


def linearized_bregman(
    problem: Problem,
    taus: Any,
    *,
    max_iter: int = DEFAULT_MAX_ITER,
    tol: float = DEFAULT_TOL,
    references: References | Mapping[str, Any] | None = None,
    step: float = 1.0,
) -> list[Trace]:
    """Linearized Bregman [1]_ [2]_: the closest relative of GeLMA, for basis pursuit.

    Parameters
    ----------
    problem : Problem
        Dense or LinearOperator A, real or complex.
    taus : array_like of shape (k,)
        The shrinkage thresholds tau, run together as the k columns of an (n, k) iterate.
    max_iter, tol, references
        As for every method; the practical stop needs the change of x *and* of the
        multiplier w below ``tol`` (x stays 0 while w grows, as in GeLMA).
    step : float
        ``delta * h * ||A||^2`` with ``delta = 1 / ||A||^2``: the step h of the dual
        gradient ascent in units of its bound; it converges for ``0 < step < 2`` [2]_.

    Returns
    -------
    list of Trace
        One per tau; the history's objective is ``||x_k||_1``; ``Trace.dual`` is the
        multiplier ``w_k`` (``v_k = A^* w_k``).

    Notes
    -----
    With :math:`v_0 = 0`, :math:`w_0 = 0`, :math:`x_0 = 0`, :math:`\\delta = 1/\\|A\\|^2` and
    :math:`h = \\text{step}`, the iteration of [1]_ [2]_:

    .. math::

        v_{k+1} = v_k + h A^*(y - A x_k), \\qquad x_{k+1} = \\delta\\, \\eta_\\tau(v_{k+1}),

    is gradient ascent on the dual of

    .. math::

        \\min_x \\; \\tau \\|x\\|_1 + \\frac{1}{2\\delta} \\|x\\|_2^2 \\quad
        \\text{s.t.} \\quad A x = y,

    whose gradient is :math:`\\delta \\|A\\|^2`-Lipschitz, so it converges for
    :math:`0 < \\delta h \\|A\\|^2 < 2` (gradient ascent below twice its inverse Lipschitz
    constant), and its limit is the solution of
    that problem. **What tau means**: that limit is the BP solution (the one of least
    l2 norm among BP solutions) for every tau at or above a threshold (exact
    regularization: Friedlander and Tseng 2007; [2]_ in the scaled form: for
    ``1 / (2 delta tau)`` small enough); below it the limit is a
    different, denser vector, and ``err_own`` (to x_bp) does not go to 0. With
    ``tau = alpha ||A^* y||_inf`` and ``delta = 1 / ||A||^2`` the iteration is invariant
    under ``A, y -> cA, cy``, so alpha plays GeLMA's part: large alpha, exact BP, slower
    start (``x`` stays 0 until ``|v|`` reaches tau: about ``alpha / step`` iterations).
    Two products per iteration, ``A x_k`` and ``A^* r_k``.

    References
    ----------
    .. [1] W. Yin, S. Osher, D. Goldfarb, J. Darbon, "Bregman iterative algorithms for
       l1-minimization with applications to compressed sensing", SIAM J. Imaging Sci. 1
       (2008).
    .. [2] W. Yin, "Analysis and generalizations of the linearized Bregman method",
       SIAM J. Imaging Sci. 3 (2010).
    """
    if isinstance(step, bool) or not isinstance(step, (int, float)) or not 0 < step < 2:
        raise InvalidParameter(f"step must be in (0, 2) (delta h ||A||^2), got {step!r}")
    L = lipschitz(problem)
    delta = 1.0 / L
    h = float(step)
    batch = TauBatch(problem, taus, algorithm="linearized_bregman", objective="l1",
                     max_iter=max_iter, tol=tol, references=references,
                     info={"step": h, "delta": delta, "L": L})
    s = batch.live(X=batch.zeros(problem.n), V=batch.zeros(problem.n),
                   W=batch.zeros(problem.m),  # the multiplier: v = A^* w
                   step=np.zeros(batch.k),  # ||w_k - w_{k-1}|| = h ||r_{k-1}||
                   threshold=expand_thresholds(batch.tau, problem.n))

    def w_change(s: LiveState) -> np.ndarray:
        return s.step / np.maximum(column_norms(s.W), TINY)

    # the multiplier w is the dual estimate itself (GeLMA's is z + r)
    for R in batch.steps(s, dual=lambda s, R: s.W - R, extra_change=w_change):
        s.V += h * batch.adjoint(R)  # v_{k+1} = v_k + h A^*(y - A x_k)
        s.W += h * R
        s.step = h * column_norms(R)
        s.X = delta * soft_threshold_positive(s.V, s.threshold)  # x_{k+1} = delta eta(v)
    return batch.traces()


linearized_bregman.solves = Objective.BP  # type: ignore[attr-defined]
