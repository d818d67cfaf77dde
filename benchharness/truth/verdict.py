"""The verdict: two solver outcomes and a certificate become one ``Truth`` with a status.

The rules, in order (the first that applies decides):

1. the primary solver found nothing: ``timeout``, ``infeasible`` or ``solver_failed``
   after its own outcome (x None, objective inf);
2. both solvers found a point and ``solver_distance > agree_rtol``: ``disagreement``;
3. the certificate does not prove the point is the unique optimum: ``solved_unverified``;
4. the second solver found nothing (failed, timed out): ``solved_unverified`` -- one
   opinion, however well certified, is not a cross-validation;
5. the data had to be changed to be solved (y projected on the numerical range of A):
   ``solved_unverified``;
6. otherwise ``certified``.

``solver_distance = ||x1 - x2|| / max(||x1||, ||x2||, ||y|| / ||A||_2)``: relative to
the solutions, with ``||y|| / ||A||_2`` (the smallest norm any x with ``||A x|| = ||y||``
has) as a floor so that a zero LASSO solution gives a meaningful number.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Literal

import numpy as np

from .certificate import BPCertificate
from .kkt import LassoCertificate
from .outcome import SolveOutcome
from .result import Truth
from .settings import TruthSettings

__all__ = ["failure", "decide", "distance"]

_STATUS_OF_FAILURE = {"timeout": "timeout", "infeasible": "infeasible"}


def distance(x1: np.ndarray, x2: np.ndarray, scale: float) -> float:
    """``||x1 - x2|| / max(||x1||, ||x2||, scale)``."""
    den = max(float(np.linalg.norm(x1)), float(np.linalg.norm(x2)), scale, np.finfo(float).tiny)
    return float(np.linalg.norm(x1 - x2)) / den


def failure(
    kind: Literal["bp", "lasso"],
    status: str,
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
    kind: Literal["bp", "lasso"],
    *,
    primary: SolveOutcome,
    second: SolveOutcome,
    x_primary: np.ndarray | None,
    x_second: np.ndarray | None,
    x_refined: np.ndarray,
    certificate: BPCertificate | LassoCertificate | None,
    objective: Callable[[np.ndarray], float],
    settings: TruthSettings,
    scale: float,
    tau: float | None = None,
    caveat: str = "",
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
        status = _STATUS_OF_FAILURE.get(primary.status, "solver_failed")
        return failure(kind, status, primary.message or f"{primary.solver}: {primary.status}",
                       tau=tau, primary=primary, second=second, info=info)
    assert certificate is not None
    dist = float("nan")
    if x_second is not None:
        dist = distance(x_primary, x_second, scale)
        info["second_to_truth"] = distance(x_refined, x_second, scale)
    info["primary_to_truth"] = distance(x_refined, x_primary, scale)
    x = x_refined if certificate.passed else x_primary
    if x_second is not None and dist > settings.agree_rtol:
        status = "disagreement"
        msg = (f"{primary.solver} and {second.solver} differ by {dist:.2e} > "
               f"{settings.agree_rtol:g}; {certificate.describe()}")
    elif not certificate.certified:
        status, msg = "solved_unverified", certificate.describe()
    elif x_second is None:
        status = "solved_unverified"
        msg = (f"{certificate.describe()}; but the second solver {second.solver} gave no "
               f"answer ({second.status}: {second.message})")
    elif caveat:
        status, msg = "solved_unverified", f"{caveat}; {certificate.describe()}"
    else:
        status, msg = "certified", certificate.describe()
    return Truth(
        kind=kind, x=x, objective=objective(x),
        status=status, tau=tau, solver=primary.solver, solver_version=primary.version,
        seconds=primary.seconds, second_solver=second.solver,
        second_solver_version=second.version, second_seconds=second.seconds,
        solver_distance=dist, certificate={k: float(v) for k, v in certificate.residuals().items()},
        message=msg, info=info,
    )
