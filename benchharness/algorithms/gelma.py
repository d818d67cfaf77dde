"""GeLMA, the generalized Lagrange multiplier algorithm: exact basis pursuit for every tau > 0.

Step rule
---------
GeLMA iterates on the data scaled by a scalar ``c`` (``A -> cA``, ``y -> cy``): the BP
solution does not change, and neither does ``alpha`` (``tau' = alpha ||(cA)^* cy||_inf
= c^2 tau``). It is linearly stable on every support S exactly when

    dt < 1   and   dt * ||c A_S||_2^2 * (1 - dt/2) < 2

(derivation: :func:`.steps.gelma_step`). The paper's ``dt < 1/||A||`` is not scale
invariant: on the raw array-imaging matrix (``||A||_2 ~ 3e-5``) it allows ``dt ~ 3e4``
and diverges, while ``dt = 1`` stalls and ``dt > 1`` diverges at every scale. The
default (``dt=None, scale=None``) takes ``dt = 0.5`` and ``c = sqrt(4.8) / ||A||_2``,
so that ``dt ||cA||^2 (1 - dt/2) = 1.8``: 90 % of the bound for the whole matrix,
hence for every support the iteration can visit. Column normalization would change
the problem (a weighted l1 in physical units) and is never done here.

``tau`` and ``alpha`` keep their meaning in the problem's units: ``Trace.tau`` is
``alpha ||A^* y||_inf`` of the problem, ``Trace.alpha = tau / ||A^* y||_inf``;
``Trace.info`` records ``dt``, ``scale`` (c), ``scaled_norm`` (``||cA||``),
``primal_step`` (``c^2 dt``), ``stability`` (``dt ||cA||^2 (1 - dt/2) / 2``) and
``tau_scaled`` (``c^2 tau``, the tau of the scaled problem).

Measured (``tests/algorithms/test_gelma.py``, ``test_steps.py``, ``docs/algorithms.md``):
the default reaches the BP solution to 1e-6 for alpha in {0.5, 2, 20, 200} on Gaussian,
certified complex, partial-DCT and the paper's array-imaging instance, and gives the same
iterates on A and y scaled by 1e-5. The bound is sharp: on an instance whose solution's
support carries ``||A||``, a scale at 0.95 of it converges and one at 1.05 does not (the
growing mode, clipped by the threshold, oscillates far from the solution); ``dt = 1``
stalls at every scale.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ..problem import Problem
from .batch import DEFAULT_MAX_ITER, DEFAULT_TOL, TauBatch
from .norms import TINY, column_norms
from .prox import expand_thresholds, soft_threshold_positive
from .references import References
from .steps import gelma_step
from .trace import Trace

__all__ = ["gelma"]


def gelma(
    problem: Problem,
    taus: Any,
    *,
    max_iter: int = DEFAULT_MAX_ITER,
    tol: float = DEFAULT_TOL,
    references: References | Mapping[str, Any] | None = None,
    dt: float | None = None,
    scale: float | None = None,
) -> list[Trace]:
    """GeLMA [1]_ (eq. fd2bis2) for ``min ||x||_1 s.t. A x = y``, batched over taus.

    Parameters
    ----------
    problem : Problem
        Dense or LinearOperator A, real or complex.
    taus : array_like of shape (k,)
        Absolute tau values, ``tau = alpha ||A^* y||_inf``; run together as the k
        columns of an (n, k) iterate. Every tau > 0 has the BP solution as its limit.
    max_iter : int
        Iterations per column at most.
    tol : float
        Practical stop: both ``||x_k - x_{k-1}|| / ||x_k||`` and
        ``||z_k - z_{k-1}|| / ||z_k||`` at most tol (``tol = 0``: off). The multiplier
        is part of the test because for alpha >= 1 x stays exactly 0 for the first
        ``~(alpha - 1) / dt`` iterations while z accumulates the residual.
    references : References or dict, optional
        ``x_true`` (default: the problem's), ``x_bp``, ``x_lasso`` to measure against.
    dt : float, optional
        The scheme's Delta t on the scaled data; default 0.5. Must be below 1.
    scale : float, optional
        The scalar c multiplying A and y. Default: the c that puts
        ``dt ||cA||^2 (1 - dt/2)`` at 1.8 (see the module notes). ``scale=1`` is the
        paper's scheme on the raw data.

    Returns
    -------
    list of Trace
        One per tau, in order; ``objective`` in the history is ``||x||_1``.
        The history holds every iteration up to 5000, then 100 log-spaced ones per
        decade, the budgets of ``schema.BUDGETS`` and the returned iterate
        (:mod:`benchharness.algorithms.recording`).

    Notes
    -----
    With ``r_k = y - A x_k``, ``x_0 = 0``, ``z_0 = 0`` and on the scaled data:

    .. math::

        x_{k+1} = \\eta_{\\tau' \\Delta t}\\big(x_k + \\Delta t\\,(cA)^*(z_k + c r_k)\\big),
        \\qquad z_{k+1} = z_k + \\Delta t\\, c\\, r_k .

    The code runs the same iteration in the problem's units, without forming cA: with
    :math:`\\zeta = z / c` and :math:`\\mu = c^2 \\Delta t`,

    .. math::

        x_{k+1} = \\eta_{\\mu\\tau}\\big(x_k + \\mu A^*(\\zeta_k + r_k)\\big), \\qquad
        \\zeta_{k+1} = \\zeta_k + \\Delta t\\, r_k ,

    two products per iteration (:math:`A x_k` and :math:`A^*(\\zeta_k + r_k)`), each
    an (m or n) x k matrix product for the batch. The practical stop compares
    :math:`\\zeta`, which is z up to the constant c.

    References
    ----------
    .. [1] M. Moscoso, A. Novikov, G. Papanicolaou, L. Ryzhik, "A differential equations
       approach to l1-minimization with applications to array imaging", Inverse
       Problems 28 (2012), eq. (fd2bis2).
    """
    step = gelma_step(problem.norm, dt=dt, scale=scale)
    mu, h = step.primal_step, step.dt
    batch = TauBatch(problem, taus, algorithm="gelma", objective="l1", max_iter=max_iter,
                     tol=tol, references=references, info=step.as_info())
    y = problem.y[:, None]
    threshold = expand_thresholds(mu * batch.tau, problem.n)
    X = batch.zeros(problem.n)
    X_prev = X
    Z = batch.zeros(problem.m)
    AX = batch.zeros(problem.m)
    while True:
        R = y - AX
        extra = None
        if batch.iteration > 0 and batch.tol > 0:
            # ||z_k - z_{k-1}|| / ||z_k|| = dt ||r_{k-1}|| / ||z_k|| (0 / 0 -> 0)
            extra = h * batch.residual_norm / np.maximum(column_norms(Z), TINY)
        keep = batch.observe(X, R, X_prev, extra_change=extra, dual_shift=Z)
        if batch.done:
            break
        if keep is not None:
            X, Z, R, threshold = X[:, keep], Z[:, keep], R[:, keep], threshold[..., keep]
        G = batch.adjoint_y() if batch.iteration == 1 else problem.rmatvec(Z + R)
        G *= mu
        G += X
        X_prev = X
        X = soft_threshold_positive(G, threshold, out=G)  # G's buffer becomes x_{k+1}
        R *= h
        Z += R  # z_{k+1} = z_k + dt r_k (R is not needed any more)
        AX = problem.matvec(X)
    traces = batch.traces()
    for t in traces:
        t.info["tau_scaled"] = step.scale**2 * t.tau
    return traces


gelma.solves = "bp"  # type: ignore[attr-defined]
