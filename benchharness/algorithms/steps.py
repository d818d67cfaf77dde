"""Step sizes: 1/L for ISTA and FISTA, and GeLMA's (dt, scale) rule for the coupled x-z system.

GeLMA's rule, in short (the derivation is in :func:`gelma_step`): with the data scaled
by a scalar ``c`` (``A -> cA``, ``y -> cy``, which leaves the BP solution unchanged) the
scheme is linearly stable on every support S exactly when

    dt < 1   and   dt * ||c A_S||^2 * (1 - dt/2) < 2.

The first condition does not scale with A; the second does. Since ``||A_S|| <= ||A||``,
``dt * ||cA||^2 * (1 - dt/2) <= 2 * margin`` (margin < 1) covers every support the
iteration can visit: :func:`gelma_step` is that conservative rule (GeLMA's
``step_rule="whole_matrix"``), ``dt = 0.5`` and the ``c`` that puts the scaled norm at
``margin = 0.9`` of that bound: ``||cA||^2 = 1.8 / (dt (1 - dt/2)) = 4.8``. GeLMA's
default sizes c on the support instead (:mod:`.support_step`).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

from ..errors import InvalidParameter
from ..problem import Problem

__all__ = [
    "GELMA_DT",
    "GELMA_MARGIN",
    "StepSizeWarning",
    "GelmaStep",
    "gelma_step",
    "gelma_stability",
    "lipschitz",
    "proximal_step",
]

#: GeLMA's default dt (the scheme's Delta t, applied to the rescaled data).
GELMA_DT = 0.5

#: The default scale puts ``dt ||cA||^2 (1 - dt/2) / 2`` at this fraction of its bound 1.
GELMA_MARGIN = 0.9


class StepSizeWarning(UserWarning):
    """A step size outside the region where the method is known to converge."""


def lipschitz(problem: Problem) -> float:
    """``L = ||A||_2^2``, the Lipschitz constant of the gradient of ``||A x - y||^2 / 2``."""
    return float(problem.norm) ** 2


def proximal_step(problem: Problem, step: float | None, *, limit: float, method: str) -> float:
    """The step of ISTA/FISTA: ``1/L`` by default; a given step is checked against ``limit/L``.

    ISTA converges for steps below ``2/L`` and FISTA's ``O(1/k^2)`` bound holds up to
    ``1/L``; a larger step gets a :class:`StepSizeWarning` (it may diverge, which the
    run then detects).
    """
    L = lipschitz(problem)
    if L == 0:
        raise InvalidParameter("A is zero: no step size is defined")
    if step is None:
        return 1.0 / L
    if isinstance(step, bool) or not isinstance(step, (int, float)) or not (
        math.isfinite(step) and step > 0
    ):
        raise InvalidParameter(f"step must be a positive number, got {step!r}")
    if step * L > limit:
        warnings.warn(
            f"{method} step {step:.3g} is {step * L:.3g}/L with L = ||A||^2 = {L:.3g}: above "
            f"{limit:g}/L the method is not guaranteed to converge",
            StepSizeWarning, stacklevel=3,
        )
    return float(step)


def gelma_stability(dt: float, scaled_norm: float) -> float:
    """``dt * ||cA||^2 * (1 - dt/2) / 2``: linearly stable on every support when ``< 1``
    (together with ``dt < 1``)."""
    return dt * scaled_norm**2 * (1.0 - dt / 2.0) / 2.0


@dataclass(frozen=True)
class GelmaStep:
    """GeLMA's step: ``dt`` on the data scaled by ``scale``.

    ``scale`` is c in ``A -> cA, y -> cy``; ``norm`` is ``||A||_2`` of the problem.
    In the problem's own units the scheme takes the x-step ``primal_step = c^2 dt``
    (threshold ``tau * primal_step``) and the multiplier step ``dt``.
    """

    dt: float
    scale: float
    norm: float

    @property
    def scaled_norm(self) -> float:
        """``||cA||_2``."""
        return self.scale * self.norm

    @property
    def primal_step(self) -> float:
        """``c^2 dt``: the x-step (and threshold factor) in the problem's units."""
        return self.scale**2 * self.dt

    @property
    def stability(self) -> float:
        """:func:`gelma_stability` of this step; below 1 (with dt < 1) is stable."""
        return gelma_stability(self.dt, self.scaled_norm)

    @property
    def stable(self) -> bool:
        return self.dt < 1.0 and self.stability < 1.0

    def as_info(self) -> dict[str, float]:
        return {"dt": self.dt, "scale": self.scale, "norm": self.norm,
                "scaled_norm": self.scaled_norm, "primal_step": self.primal_step,
                "stability": self.stability}


def _positive(name: str, v: object) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not (
        math.isfinite(v) and v > 0  # type: ignore[arg-type]
    ):
        raise InvalidParameter(f"{name} must be a positive number, got {v!r}")
    return float(v)  # type: ignore[arg-type]


def gelma_step(norm: float, *, dt: float | None = None, scale: float | None = None,
               margin: float = GELMA_MARGIN) -> GelmaStep:
    """GeLMA's ``(dt, scale)`` for a matrix of norm ``||A||_2 = norm``.

    Parameters
    ----------
    norm : float
        ``||A||_2`` (``Problem.norm``).
    dt : float, optional
        The scheme's Delta t; default :data:`GELMA_DT`.
    scale : float, optional
        The scalar c multiplying A and y. Default: the c with
        ``dt ||cA||^2 (1 - dt/2) = 2 margin``. ``scale=1`` runs the paper's scheme
        on the raw data.
    margin : float
        Fraction of the stability bound used by the default scale.

    Returns
    -------
    GelmaStep
        A :class:`StepSizeWarning` is issued when the step is outside the stable region.

    Notes
    -----
    Write the scheme [1]_ (eq. fd2bis2) on data scaled by c:

    .. math::

        x_{k+1} = \\eta_{\\tau' \\Delta t}(x_k + \\Delta t\\, (cA)^*(z_k + c y - cA x_k)),
        \\qquad z_{k+1} = z_k + \\Delta t\\, (c y - cA x_k),

    with :math:`\\tau' = \\alpha \\|(cA)^* (cy)\\|_\\infty = c^2 \\tau`. On a fixed support
    S the threshold only shifts x by a constant, so the errors
    :math:`e = x - \\bar x` (on S), :math:`w = z - \\bar z` follow the linear map
    :math:`e' = e + \\Delta t B^*(w - B e)`, :math:`w' = w - \\Delta t B e` with
    :math:`B = c A_S`. In the singular basis of B each singular value :math:`\\sigma`
    gives the 2 x 2 block :math:`M = [[1 - s, \\Delta t \\sigma], [-\\Delta t \\sigma, 1]]`,
    :math:`s = \\Delta t \\sigma^2`, with trace :math:`2 - s` and determinant
    :math:`1 - s(1 - \\Delta t)`. By the Jury criterion both eigenvalues lie inside
    the unit circle iff :math:`0 < s(1 - \\Delta t) < 2` and :math:`s (2 - \\Delta t) < 4`, i.e.

    .. math::

        \\Delta t < 1 \\quad\\text{and}\\quad
        \\Delta t\\, \\sigma_{\\max}(cA_S)^2 (1 - \\Delta t / 2) < 2.

    The first condition is absolute: at :math:`\\Delta t = 1` the determinant is 1 for
    every :math:`\\sigma` (the iteration stalls), above it the modes grow, whatever the
    scaling. The paper's :math:`\\Delta t < 1/\\|A\\|` is neither: on the raw
    array-imaging matrix (:math:`\\|A\\| \\approx 3 \\cdot 10^{-5}`) it allows
    :math:`\\Delta t \\approx 3 \\cdot 10^4` and diverges. For small :math:`\\sigma` the
    eigenvalues are complex with :math:`|\\lambda|^2 = 1 - \\Delta t \\sigma^2 (1 - \\Delta t)`,
    so the slowest modes gain from a large :math:`c\\|A\\|`; the bound over the whole A
    (:math:`\\|A_S\\| \\le \\|A\\|`) is what keeps every support, visited on the way,
    stable. The tests check the bound is sharp on an instance whose solution's support
    carries the top singular value.

    References
    ----------
    .. [1] M. Moscoso, A. Novikov, G. Papanicolaou, L. Ryzhik, "A differential equations
       approach to l1-minimization with applications to array imaging", Inverse
       Problems 28 (2012), eq. (fd2bis2) and the remark after it.
    """
    norm = _positive("||A||", norm)
    dt = GELMA_DT if dt is None else _positive("dt", dt)
    if scale is None:
        if dt >= 1.0:
            scale = 1.0 / norm
        else:
            scale = math.sqrt(2.0 * margin / (dt * (1.0 - dt / 2.0))) / norm
    else:
        scale = _positive("scale", scale)
    step = GelmaStep(dt=dt, scale=scale, norm=norm)
    if not step.stable:
        why = (f"dt = {dt:g} >= 1 (the multiplier step must be below 1 whatever the scaling)"
               if dt >= 1.0 else
               f"dt ||cA||^2 (1 - dt/2) = {2 * step.stability:.3g} >= 2 "
               f"(||cA|| = {step.scaled_norm:.3g})")
        warnings.warn(f"GeLMA step outside the stable region: {why}; the iteration may stall "
                      "or diverge", StepSizeWarning, stacklevel=3)
    return step
