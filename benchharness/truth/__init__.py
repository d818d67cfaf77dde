"""Ground truth beyond doubt: exact BP, LASSO(tau) and BPDN(sigma), a second solver, a
certificate, a cache.

>>> import benchharness as bh
>>> p = bh.instances.make("gaussian", seed=0, m=20, n=60, k=3)
>>> t = bh.truth.basis_pursuit(p)             # Truth(kind='bp', status='certified', ...)
>>> ts = bh.truth.lasso(p, p.tau([0.1, 0.5]))  # one Truth per tau
>>> tb = bh.truth.bpdn(p, 0.1)                 # Truth(kind='bpdn', ...)

Only a ``certified`` truth is a reference without caveat: the primary (CVXPY +
Clarabel) and a second solver agree and an optimality certificate, computed in numpy
from the original data, proves that x is the unique optimum. Every other status
(``TRUTH_STATUSES``) travels with the rows that use it.

BP and LASSO are solved by one restricted-solve loop (:mod:`.restricted`) on a working
set of columns, proven optimal on all of them by a pricing rule per problem
(:mod:`.column_generation`, :mod:`.working_set`; the LARS homotopy, :mod:`.solvers.lars_`,
is the second BP solver for real data).
Operators beyond ``DENSE_LIMIT`` keep their products: BP and LASSO truths are then
built from their columns and certified with adjoints on all n columns.
"""

from __future__ import annotations

from .bp_certificate import check_bp, heuristic_optimality_check, lower_bound
from .bp_margin import lp_certificate
from .bp_truth import basis_pursuit
from .bpdn_truth import bpdn
from .cache import CACHE_ENV, TruthCache, resolve_cache
from .lasso_certificate import check_lasso, lasso_duality_gap, lasso_objective
from .lasso_program import LassoProgram
from .lasso_truth import lasso
from .result import TRUTH_STATUSES, Truth
from .settings import DENSE_LIMIT, TruthSettings
from .solvers import solve_counts

# What README.md and docs/ name as ``bh.truth.X``; everything else is reached through
# its module (``benchharness.truth.bp_certificate``, ``.settings``, ``.solvers``, ...).
__all__ = [
    "basis_pursuit",
    "lasso",
    "bpdn",
    "lower_bound",
    "Truth",
    "TRUTH_STATUSES",
    "TruthSettings",
    "TruthCache",
    "resolve_cache",
    "CACHE_ENV",
    "DENSE_LIMIT",
    "check_bp",
    "heuristic_optimality_check",
    "lp_certificate",
    "check_lasso",
    "lasso_duality_gap",
    "lasso_objective",
    "LassoProgram",
    "solve_counts",
]
