"""The verdict: two solver outcomes and a certificate become one ``Truth`` with a status.

The rules, in order (the first that applies decides):

1. the primary solver found nothing: ``timeout``, ``infeasible`` or ``solver_failed``
   after its own outcome (x None, objective inf);
2. the second solver found a point and it is farther than ``agree_rtol`` from the
   truth's x (the certified refinement, or the primary's x when the certificate
   failed): ``disagreement``;
3. the certificate does not prove the point is the unique optimum: ``solved_unverified``;
4. the second solver found nothing (failed, timed out): ``solved_unverified`` -- one
   opinion, however well certified, is not a cross-validation;
5. otherwise ``certified``.

Rule 2 compares the second solver with the *truth*, not with the primary's raw
output: an interior-point x can be 1e-5 off on a degenerate instance (LASSO at
``tau = ||A^* y||_inf``) while the refined x is proven optimal to 1e-15; then the
question is whether the independent solver confirms the proven x. The raw distance
between the two solvers is still recorded as ``Truth.solver_distance``, and
``info`` has ``primary_to_truth`` and ``second_to_truth``.

Distances are ``||x1 - x2|| / max(||x1||, ||x2||, ||y|| / ||A||_2)``: relative to the
solutions, with ``||y|| / ||A||_2`` (the smallest norm any x with ``||A x|| = ||y||``
has) as a floor so that a zero LASSO solution gives a meaningful number.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Literal

import numpy as np

from .bp_certificate import BPCertificate
from .bpdn_certificate import BPDNCertificate
from .lasso_certificate import LassoCertificate
from .result import Truth, TruthStatus
from .settings import TruthSettings
from .solvers import SolveOutcome

__all__ = ["failure", "decide", "distance"]

_STATUS_OF_FAILURE = {"timeout": TruthStatus.TIMEOUT, "infeasible": TruthStatus.INFEASIBLE}


def distance(x1: np.ndarray, x2: np.ndarray, scale: float) -> float:
    """``||x1 - x2|| / max(||x1||, ||x2||, scale)``."""
    den = max(float(np.linalg.norm(x1)), float(np.linalg.norm(x2)), scale, np.finfo(float).tiny)
    return float(np.linalg.norm(x1 - x2)) / den


def failure(
    kind: Literal["bp", "lasso", "bpdn"],
    status: TruthStatus,
    message: str,
    *,
    tau: float | None = None,
    primary: SolveOutcome | None = None,
    second: SolveOutcome | None = None,
    info: dict[str, Any] | None = None,
) -> Truth:
    """A Truth without a solution (x None, objective inf)."""
    return Truth(
        kind=kind, x=None, objective=float("inf"), status=status, tau=tau,
        solver=primary.solver if primary else "", solver_version=primary.version if primary else "",
        seconds=primary.seconds if primary else float("nan"),
        second_solver=second.solver if second else "",
        second_solver_version=second.version if second else "",
        second_seconds=second.seconds if second else float("nan"),
        message=message, info=dict(info or {}),
    )


def decide(
    kind: Literal["bp", "lasso", "bpdn"],
    *,
    primary: SolveOutcome,
    second: SolveOutcome,
    x_primary: np.ndarray | None,
    x_second: np.ndarray | None,
    x_refined: np.ndarray,
    certificate: BPCertificate | LassoCertificate | BPDNCertificate | None,
    objective: Callable[[np.ndarray], float],
    settings: TruthSettings,
    scale: float,
    tau: float | None = None,
    info: dict[str, Any] | None = None,
) -> Truth:
    """Apply the rules of the module docstring.

    ``x_refined`` is the certificate's x; it is returned when the certificate passed,
    else the primary's own x is. ``objective`` evaluates the returned x.
    """
    info = dict(info or {})
    info["primary_status"] = primary.status
    info["second_status"] = second.status
    if x_primary is None:
        status = _STATUS_OF_FAILURE.get(primary.status, TruthStatus.SOLVER_FAILED)
        return failure(kind, status, primary.message or f"{primary.solver}: {primary.status}",
                       tau=tau, primary=primary, second=second, info=info)
    assert certificate is not None
    x = x_refined if certificate.passed else x_primary
    dist = confirm = float("nan")
    if x_second is not None:
        dist = distance(x_primary, x_second, scale)
        confirm = distance(x, x_second, scale)
        info["second_to_truth"] = confirm
    info["primary_to_truth"] = distance(x, x_primary, scale)
    if x_second is not None and not confirm <= settings.agree_rtol:
        status = TruthStatus.DISAGREEMENT
        msg = (f"{second.solver} is {confirm:.2e} > {settings.agree_rtol:g} from the truth "
               f"(raw {primary.solver} vs {second.solver}: {dist:.2e}); "
               f"{certificate.describe()}")
    elif not certificate.certified:
        status, msg = TruthStatus.SOLVED_UNVERIFIED, certificate.describe()
    elif x_second is None:
        status = TruthStatus.SOLVED_UNVERIFIED
        msg = (f"{certificate.describe()}; but the second solver {second.solver} gave no "
               f"answer ({second.status}: {second.message})")
    else:
        status, msg = TruthStatus.CERTIFIED, certificate.describe()
    return Truth(
        kind=kind, x=x, objective=objective(x),
        status=status, tau=tau, solver=primary.solver, solver_version=primary.version,
        seconds=primary.seconds, second_solver=second.solver,
        second_solver_version=second.version, second_seconds=second.seconds,
        solver_distance=dist, certificate={k: float(v) for k, v in certificate.residuals().items()},
        message=msg, info=info,
    )
