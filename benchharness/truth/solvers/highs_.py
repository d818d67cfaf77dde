"""HiGHS on the LP split of real BP: the second solver for real basis pursuit.

.. math::

    \\min_{u, v \\ge 0} \\; 1^T u + 1^T v \\quad \\text{s.t.} \\quad A u - A v = y,
    \\qquad x = u - v .

Simplex ends on a vertex, so its x is exact up to round-off (1e-12 measured), a
different algorithm from the interior-point primary -- which is the point of a second
opinion. Called through ``scipy.optimize.linprog(method="highs")`` (scipy's bundled
HiGHS), which prints nothing; ``highspy`` prints a banner on construction.
"""

from __future__ import annotations

import time

import numpy as np
import scipy
import scipy.sparse as sp
from scipy.optimize import linprog

from ...errors import SolverError
from ..settings import TruthSettings
from . import SolveOutcome, count_solve

__all__ = ["solve_bp", "NAME"]

NAME = "highs"

#: HiGHS refuses feasibility tolerances below this.
_MIN_TOL = 1e-10


def solve_bp(A: np.ndarray, y: np.ndarray, settings: TruthSettings) -> SolveOutcome:
    """Real BP by HiGHS; ``dual`` is the equality multiplier w with ``A^T w in d||x||_1``."""
    if np.iscomplexobj(A) or np.iscomplexobj(y):
        raise TypeError("HiGHS solves real LPs only; complex BP uses the clarabel backend")
    t0 = time.perf_counter()
    n = A.shape[1]
    Aeq = sp.hstack([sp.csc_matrix(A), -sp.csc_matrix(A)]).tocsc()
    tol = max(settings.tol, _MIN_TOL)
    options = {
        "primal_feasibility_tolerance": tol,
        "dual_feasibility_tolerance": tol,
        "time_limit": float(settings.time_limit),
        "presolve": True,
    }
    setup = time.perf_counter() - t0
    count_solve(NAME)
    try:
        res = linprog(np.ones(2 * n), A_eq=Aeq, b_eq=y, bounds=(0, None), method="highs",
                      options=options)
    except MemoryError as exc:
        return SolveOutcome(solver=NAME, version=f"scipy-{scipy.__version__}", status="failed",
                            seconds=time.perf_counter() - t0, setup_seconds=setup,
                            message=f"highs: {exc!r}")
    except (TypeError, ValueError) as exc:  # linprog refused its input: a bug, not a status
        raise SolverError(f"HiGHS (scipy.optimize.linprog) refused the LP: {exc}") from exc
    # linprog: 0 optimal, 1 iteration or time limit, 2 infeasible, 3 unbounded, 4 numerical
    message = f"highs: {res.message}"
    if res.status == 0:
        status = "optimal"
    elif res.status == 2:
        status = "infeasible"
    elif res.status == 1 and "time" in str(res.message).lower():
        status = "timeout"
    else:
        status = "failed"
    x = w = None
    if status == "optimal":
        z = np.asarray(res.x)
        x = z[:n] - z[n:]
        # linprog's marginals are d(objective)/d(b_eq) = w for min ||x||_1, A x = y.
        w = np.asarray(res.eqlin.marginals, dtype=float)
    return SolveOutcome(
        solver=NAME, version=f"scipy-{scipy.__version__}", status=status, x=x, dual=w,
        seconds=time.perf_counter() - t0, setup_seconds=setup,
        iterations=int(getattr(res, "nit", -1)), message=message,
    )
