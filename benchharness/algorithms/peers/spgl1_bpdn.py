"""spgl1's basis pursuit denoising, ``spgl1.spg_bpdn``, on the problem's counted operator."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ...problem import Problem
from ...vocabulary import Objective
from ..batch import DEFAULT_MAX_ITER, DEFAULT_TOL
from ..method import own_stopping_rule
from ..per_tau import PeerColumn, PeerResult, check_sigma, run_each_tau
from ..references import References
from ..trace import Trace
from .availability import require
from .operator import peer_operator
from .spgl1_status import quiet, spgl1_status

__all__ = ["spgl1_bpdn"]


def spgl1_bpdn(
    problem: Problem,
    taus: Any,
    *,
    sigma: float,
    max_iter: int = DEFAULT_MAX_ITER,
    tol: float = DEFAULT_TOL,
    references: References | Mapping[str, Any] | None = None,
    bp_tol: float | None = None,
    opt_tol: float | None = None,
    ls_tol: float | None = None,
    dec_tol: float | None = None,
) -> list[Trace]:
    """spgl1's SPG for basis pursuit denoising (van den Berg and Friedlander 2008).

    **Objective**: ``min ||x||_1 s.t. ||A x - y||_2 <= sigma``, spgl1's own problem
    (``spg_bpdn``: Newton root-finding on the Pareto curve ``phi(t) = sigma``), judged
    against ``x_bpdn(sigma)``, the certified BPDN truth at the same bound. ``sigma`` is
    absolute (the runner passes the cell's sigma times the noise's expected norm); at
    ``sigma = 0`` it is ``spg_bp``'s basis pursuit, judged against ``x_bp``.

    **Tau**: does not enter: each tau solves the same problem again (give one alpha).

    **One iteration**: one spectral projected-gradient step on a LASSO subproblem
    ``min ||A x - y|| s.t. ||x||_1 <= t`` (its line search may add products); the radius
    t takes Newton steps towards ``phi(t) = sigma`` in between. ``iterations`` is
    ``info["niters"]``.

    **Stopping rule** (spgl1's): a root when ``| ||r|| - sigma | <= opt_tol *
    max(1, ||r||)``; the subproblem optimal when its relative duality gap is below
    ``opt_tol`` (absolute below ``f = ||r||^2 / 2 = 1``); or ``iter_lim = max_iter``
    iterations. Exit codes 1-4 and 9 are its claims of success (``converged``), 5 and 8
    ``max_iter``, 6 and 7 ``failed``; the message names the code.

    **Settings**: ``bp_tol``, ``opt_tol``, ``ls_tol``, ``dec_tol`` (None: spgl1's
    defaults 1e-6, 1e-4, 1e-6, 1e-4). The common ``tol`` does not apply (a
    ``ToleranceWarning`` says to set ``opt_tol``).

    **Products**: spgl1 gets the problem's counted operator and nothing else; every
    product it does is counted (the count equals its own ``nProdA + nProdAt``).
    """
    spgl1 = require("spgl1", "spgl1_bpdn")
    bound = check_sigma("spgl1_bpdn", sigma)
    own_stopping_rule("spgl1_bpdn", tol, "opt_tol", opt_tol)
    options = {k: v for k, v in (("bp_tol", bp_tol), ("opt_tol", opt_tol), ("ls_tol", ls_tol),
                                 ("dec_tol", dec_tol)) if v is not None}

    def solve(view: Problem, tau: float, column: PeerColumn) -> PeerResult:
        with quiet():
            x, _, _, info = spgl1.spg_bpdn(peer_operator(view), view.y, bound,
                                           iter_lim=max_iter, iscomplex=view.is_complex,
                                           verbosity=0, **options)
        status, message = spgl1_status(info["stat"])
        return PeerResult(np.asarray(x), int(info["niters"]), status, message,
                          {"spgl1_stat": int(info["stat"]), "spgl1_products":
                           int(info["nprodA"]) + int(info["nprodAt"]), "sigma": bound})

    return run_each_tau(problem, taus, algorithm="spgl1_bpdn", objective=Objective.BPDN,
                        max_iter=max_iter, tol=tol, references=references, solve=solve,
                        info=options)


spgl1_bpdn.solves = Objective.BPDN  # type: ignore[attr-defined]
