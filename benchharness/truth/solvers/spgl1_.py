"""SPGL1's root finding on the Pareto curve: the BPDN second solver.

``min ||x||_1 s.t. ||A x - y||_2 <= sigma`` is LASSO-constrained ``min ||A x - y||
s.t. ||x||_1 <= t`` at the t where the Pareto curve ``phi(t)`` meets sigma; SPGL1
finds that t by Newton's method on phi, each phi(t) by spectral projected gradient
(van den Berg and Friedlander, SIAM J. Sci. Comput. 31(2), 2008). No interior point,
no cone, no working set: it runs on all n columns with products only, so it shares
nothing with the primary but the data. Measured on a noisy 200 x 800 Gaussian (scaled
to ``||A|| = ||y|| = 1``): 40 iterations, 5e-8 from Clarabel's x, ``||r||`` equal to
sigma to 3e-13 (real); complex 44 iterations, 3e-8.
"""

from __future__ import annotations

import contextlib
import io
import time
import warnings

import numpy as np

from ...linalg import Matrix
from ..settings import TruthSettings
from . import SolveOutcome, count_solve, version_of

__all__ = ["NAME", "solve_bpdn"]

NAME = "spgl1"

#: SPGL1 exit codes (``info['stat']``) that carry a solution of BPDN at sigma.
_FOUND = {1: "optimal", 2: "optimal", 4: "optimal"}

#: Iterations allowed (SPGL1's default is 10 n, far more than it needs scaled).
_ITER_LIMIT = 20_000


def solve_bpdn(A: Matrix, y: np.ndarray, sigma: float, settings: TruthSettings) -> SolveOutcome:
    """SPGL1 on ``min ||x||_1 s.t. ||A x - y|| <= sigma`` (scaled data, ``||A|| ~ 1``).

    Its tolerances are the truth's ``tol`` or 1e-12, the tighter (a first-order x is
    about the square root of its relative gap from the optimum);
    exits other than "root found", "BP solution found" and "optimal" give ``failed``
    with SPGL1's message.
    """
    count_solve(NAME)
    t0 = time.perf_counter()
    try:
        import spgl1
    except ImportError as exc:
        return SolveOutcome(solver=NAME, version="", status="failed",
                            message=f"{NAME}: not installed ({exc}); pip install spgl1")
    tol = min(float(settings.tol), 1e-12)
    cplx = bool(np.iscomplexobj(y) or np.issubdtype(A.dtype, np.complexfloating))
    try:
        with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()):
            warnings.simplefilter("ignore")
            x, _, _, info = spgl1.spgl1(A, y, sigma=float(sigma), opt_tol=tol, bp_tol=tol,
                                        ls_tol=tol, dec_tol=tol, iter_lim=_ITER_LIMIT,
                                        iscomplex=cplx, verbosity=0)
    except Exception as exc:  # noqa: BLE001 - a vendor failure is a status, not a crash
        return SolveOutcome(solver=NAME, version=version_of("spgl1"), status="failed",
                            seconds=time.perf_counter() - t0, message=f"{NAME}: {exc}")
    stat = int(info.get("stat", -1))
    status = _FOUND.get(stat, "failed")
    wall = time.perf_counter() - t0
    if time.perf_counter() - t0 > settings.time_limit:
        status = "timeout"
    return SolveOutcome(solver=NAME, version=version_of("spgl1"), status=status,
                        x=np.asarray(x) if status == "optimal" else None, seconds=wall,
                        setup_seconds=0.0, iterations=int(info.get("niters", -1)),
                        message=f"{NAME}: exit {stat} after {info.get('niters')} iterations")
