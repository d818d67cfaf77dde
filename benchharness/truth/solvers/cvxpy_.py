"""The primary solver: CVXPY with Clarabel, and the mapping of CVXPY's statuses.

The formulations themselves live with their problem (:mod:`.bp_truth`, :mod:`.lasso_truth`); this
module only runs a ``cvxpy.Problem`` with the truth settings and turns what CVXPY
says into a :class:`~.SolveOutcome` status. CVXPY's ``CLARABEL.STATUS_MAP``
already folds Clarabel's 'AlmostSolved' into ``optimal_inaccurate`` and both
'MaxIterations' and 'MaxTime' into ``user_limit``; the iteration count tells the two
apart.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass

import cvxpy as cp

from ..settings import TruthSettings
from . import count_solve, version_of

__all__ = ["NAME", "CvxpyRun", "run", "version"]

NAME = "cvxpy-clarabel"

_STATUS = {
    cp.OPTIMAL: "optimal",
    cp.OPTIMAL_INACCURATE: "inaccurate",
    cp.INFEASIBLE: "infeasible",
    cp.INFEASIBLE_INACCURATE: "infeasible",
    cp.UNBOUNDED: "failed",
    cp.UNBOUNDED_INACCURATE: "failed",
    cp.SOLVER_ERROR: "failed",
}


def version() -> str:
    return f"cvxpy-{version_of('cvxpy')}+clarabel-{version_of('clarabel')}"


@dataclass(frozen=True)
class CvxpyRun:
    """How one ``Problem.solve`` went: canonical status, timings, iterations, message."""

    status: str
    seconds: float
    compile_seconds: float
    solve_seconds: float
    iterations: int
    message: str


def run(prob: cp.Problem, settings: TruthSettings) -> CvxpyRun:
    """Solve ``prob`` with Clarabel at the truth tolerances; never raises for a failed solve."""
    opts = settings.clarabel_options()
    count_solve(NAME)
    t0 = time.perf_counter()
    try:
        with warnings.catch_warnings():
            # 'Solution may be inaccurate': the status says so, and the certificate decides.
            warnings.simplefilter("ignore", UserWarning)
            prob.solve(solver=cp.CLARABEL, **opts)
    except cp.error.SolverError as exc:
        wall = time.perf_counter() - t0
        return CvxpyRun("failed", wall, float("nan"), float("nan"), -1,
                        f"{NAME}: {exc}".strip())
    wall = time.perf_counter() - t0
    stats = prob.solver_stats
    iters = int(stats.num_iters) if stats is not None and stats.num_iters is not None else -1
    solve_s = float(stats.solve_time) if stats is not None and stats.solve_time else float("nan")
    compile_s = float(getattr(prob, "compilation_time", None) or float("nan"))
    status = prob.status
    if status == cp.USER_LIMIT:
        canon = "failed" if iters >= opts["max_iter"] else "timeout"
        msg = (f"{NAME}: iteration limit {opts['max_iter']} reached" if canon == "failed"
               else f"{NAME}: time limit {opts['time_limit']:g} s reached")
        return CvxpyRun(canon, wall, compile_s, solve_s, iters, msg)
    return CvxpyRun(_STATUS.get(status, "failed"), wall, compile_s, solve_s, iters,
                    f"{NAME}: {status}")
