"""GeLMA, the generalized Lagrange multiplier algorithm: exact basis pursuit for every tau > 0.

Step rule
---------
GeLMA iterates on the data scaled by a scalar ``c`` (``A -> cA``, ``y -> cy``): the BP
solution does not change, and neither does ``alpha`` (``tau' = alpha ||(cA)^* cy||_inf
= c^2 tau``). It is linearly stable on every support S exactly when

    dt < 1   and   dt * ||c A_S||_2^2 * (1 - dt/2) < 2

(derivation: :func:`.steps.gelma_step`). The paper's ``dt < 1/||A||`` is not scale
invariant: on the raw array-imaging matrix (``||A||_2 ~ 3e-5``) it allows ``dt ~ 3e4``
and diverges, while ``dt = 1`` stalls and ``dt > 1`` diverges at every scale.

The default (``step_rule="support"``, :mod:`.support_step`) sizes c for the support the
iterate lives on, ``||A_E||`` instead of ``||A||`` (fewer iterations: docs/algorithms.md
has the ratios; on the imaging matrix ``||A||^2 ~ 43 ||A_S||^2``), picks dt by alpha and
backs off when a mode grows.
``step_rule="whole_matrix"`` keeps the conservative rule of earlier versions, ``dt =
0.5`` and ``dt ||cA||^2 (1 - dt/2) = 1.8``, stable on every support because ``||A_S||
<= ||A||``; ``scale=`` fixes c. Column normalization would change the problem (a
weighted l1 in physical units) and is never done here.

``tau`` and ``alpha`` keep their meaning in the problem's units: ``Trace.tau`` is
``alpha ||A^* y||_inf`` of the problem, ``Trace.alpha = tau / ||A^* y||_inf``;
``Trace.info`` records the rule and what it did (see :func:`gelma`).

Measured (``tests/algorithms/test_support_step.py``, ``test_steps.py``,
``benchmarks/bench_gelma_step.py``): the default reaches the BP solution to 1e-6 for
alpha in {0.5, 2, 20, 200} on Gaussian, certified complex, partial-DCT and the paper's
array-imaging instance, within 1.31x of the best fixed step of a hand-tuned grid, and
gives the same iterates on A and y scaled by 1e-5 and 1e5. The bound is sharp: on an
instance whose solution's support carries ``||A||``, a scale at 0.95 of it converges and
one at 1.05 does not (the growing mode, clipped by the threshold, oscillates far from the
solution); ``dt = 1`` stalls at every scale.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InvalidParameter
from ..problem import Problem
from ..vocabulary import Objective
from .batch import DEFAULT_MAX_ITER, DEFAULT_TOL, LiveState, TauBatch
from .column_state import ColumnState
from .fused import threshold_step
from .norms import TINY, column_norms
from .prox import expand_thresholds
from .references import References
from .steps import GELMA_MARGIN, GelmaStep, _positive, gelma_step
from .support_step import SETTINGS, SupportStep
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
    step_rule: str | None = None,
    margin: float | None = None,
) -> list[Trace]:
    """GeLMA [1]_ (eq. fd2bis2) for ``min ||x||_1 s.t. A x = y``, batched over taus.

    Parameters
    ----------
    problem, taus, max_iter, references
        The common signature (:mod:`.registry`; a dense or operator A, real or complex;
        the k taus, ``tau = alpha ||A^* y||_inf``, run as the columns of an (n, k)
        iterate). Every tau > 0 has the BP solution as its limit.
    tol : float
        Practical stop: both ``||x_k - x_{k-1}|| / ||x_k||`` and
        ``||z_k - z_{k-1}|| / ||z_k||`` at most tol (``tol = 0``: off). The multiplier
        is part of the test because for alpha >= 1 x stays exactly 0 for the first
        ``~(alpha - 1) / dt`` iterations while z accumulates the residual.
    dt : float, optional
        The scheme's Delta t; must be below 1. Default: by alpha under the support
        rule (:func:`.support_step.default_dt`: 0.5 up to alpha = 2, at most 0.9),
        0.5 under the others.
    scale : float, optional
        The scalar c multiplying A and y, fixed for the whole run (``scale=1`` is the
        paper's scheme on the raw data). Giving it selects ``step_rule="fixed"``.
    step_rule : {"support", "whole_matrix", "fixed"}, optional
        How c is chosen. ``"support"`` (the default unless ``scale`` is given): sized
        for the support the iterate lives on and re-sized as it changes, with a
        back-off (:mod:`.support_step`). ``"whole_matrix"``: the conservative fixed c
        with ``dt ||cA||^2 (1 - dt/2) = 2 margin``, stable on every support.
        ``"fixed"``: the given ``scale``.
    margin : float, optional
        Fraction of the stability bound the rule aims at: default 0.8 for ``support``
        (on the exact ``||A_E||``), 0.9 for ``whole_matrix`` (on ``||A||``). Above 1
        the support rule is unstable by design and its back-off has to engage.

    Returns
    -------
    list of Trace
        One per tau, in order; ``objective`` in the history is ``||x||_1``.
        ``info`` says what the step rule did: ``step_rule``, ``dt``, ``scale`` (c at the
        end), ``scaled_norm``, ``primal_step`` (``c^2 dt``), ``stability``,
        ``tau_scaled``; the support rule adds ``support_norm`` (``||A_E||``),
        ``scale_min``/``scale_max`` (the range of c used), ``estimates`` (norms of
        ``A_E`` computed), ``backoffs``, ``backoff_iterations`` (iterations undone
        by them) and ``margin_final``.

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
    an (m or n) x k matrix product for the batch. Its fixed points do not depend on
    :math:`\\mu` or :math:`\\Delta t`, which is what lets the support rule change c
    (per column) without touching :math:`\\zeta`. The practical stop compares
    :math:`\\zeta`, which is z up to the constant c.

    References
    ----------
    .. [1] M. Moscoso, A. Novikov, G. Papanicolaou, L. Ryzhik, "A differential equations
       approach to l1-minimization with applications to array imaging", Inverse
       Problems 28 (2012), eq. (fd2bis2).
    """
    rule = _rule(step_rule, scale)
    ctl: SupportStep | _FixedStep
    if rule == "support":
        if dt is not None:
            gelma_step(problem.norm, dt=dt)  # checks dt (and warns at dt >= 1)
        batch = TauBatch(problem, taus, algorithm="gelma", objective="l1", max_iter=max_iter,
                         tol=tol, references=references)
        tau_max = problem.tau_max
        alphas = batch.taus / tau_max if tau_max > 0 else np.ones(batch.k)
        ctl = SupportStep(batch.problem, batch.taus, alphas, dt=dt,
                          margin=SETTINGS.margin if margin is None else _positive("margin", margin))
    else:
        if rule == "fixed" and scale is None:
            raise InvalidParameter("step_rule='fixed' needs a scale (c multiplying A and y)")
        step = gelma_step(problem.norm, dt=dt, scale=scale if rule == "fixed" else None,
                          margin=GELMA_MARGIN if margin is None else margin)
        batch = TauBatch(problem, taus, algorithm="gelma", objective="l1", max_iter=max_iter,
                         tol=tol, references=references,
                         info={"step_rule": rule, **step.as_info()})
        ctl = _FixedStep(step, batch.taus, problem.n)
    y_norm = batch.y_norm if batch.y_norm > 0 else 1.0

    def z_change(s: LiveState) -> np.ndarray:
        # ||z_k - z_{k-1}|| / ||z_k|| = dt ||r_{k-1}|| / ||z_k|| (0 / 0 -> 0)
        return ctl.dt * batch.residual_norm / np.maximum(column_norms(s.Z), TINY)

    s = batch.live(X=batch.zeros(problem.n), Z=batch.zeros(problem.m), rule=ctl.state)
    for R in batch.steps(s, dual="Z", extra_change=z_change, held=ctl.held):
        ctl.prepare(batch.iteration - 1, batch.residual_norm / y_norm, s, R)
        W = s.Z + R
        G = batch.adjoint(W)  # A^*(zeta + r)
        ctl.look_ahead(G, W)
        s.X = threshold_step(s.X, ctl.mu, G, ctl.threshold)  # in G
        R *= ctl.dt
        s.Z += R  # zeta + dt r
    return batch.traces(extra_info=lambda j: ctl.info(j, float(batch.taus[j])))


@dataclass(eq=False)
class _FixedState(ColumnState):
    threshold: np.ndarray  #: ``mu tau`` of the live columns


class _FixedStep:
    """A step fixed for the whole run (``whole_matrix`` and ``fixed``), with the support
    rule's interface (:class:`.support_step.SupportStep`): nothing to watch or grow."""

    def __init__(self, step: GelmaStep, taus: np.ndarray, n: int) -> None:
        self.mu, self.dt, self.scale = step.primal_step, step.dt, step.scale
        self.state = _FixedState(threshold=expand_thresholds(self.mu * taus, n))

    @property
    def threshold(self) -> np.ndarray:
        return self.state.threshold

    def prepare(self, iteration: int, rel_residual: np.ndarray, s: LiveState,
                R: np.ndarray) -> None:
        pass

    def look_ahead(self, G: np.ndarray, W: np.ndarray) -> None:
        pass

    held = None  #: the iterate's rows are not tracked

    def info(self, col: int, tau: float) -> dict[str, Any]:
        return {"tau_scaled": self.scale**2 * tau}


STEP_RULES = ("support", "whole_matrix", "fixed")


def _rule(step_rule: str | None, scale: float | None) -> str:
    if step_rule is None:
        return "support" if scale is None else "fixed"
    if step_rule not in STEP_RULES:
        raise InvalidParameter(f"step_rule must be one of {', '.join(STEP_RULES)}, "
                               f"got {step_rule!r}")
    if scale is not None and step_rule != "fixed":
        raise InvalidParameter(f"scale fixes the step; it cannot go with "
                               f"step_rule={step_rule!r} (use step_rule='fixed')")
    return step_rule


gelma.solves = Objective.BP  # type: ignore[attr-defined]
