"""Noisy BP truths against a dual program written here: weak duality proves them optimal.

On noisy data the BP solution is not the planted x, so nothing planted vouches for it.
The dual ``max Re(y^* w) s.t. ||A^* w||_inf <= 1`` is solved in the test (an LP by
HiGHS for real data, an SOCP by CVXPY for complex), without the truth module's
compression, working set, refinement or certificate; any feasible w bounds every
feasible x from below, so a truth that is feasible and as small as that bound is optimal.
"""

from __future__ import annotations

import cvxpy as cp
import numpy as np
import pytest
from scipy.optimize import linprog

import benchharness as bh

from .conftest import TOL


def _dual_real(A, y):
    """max y^T w s.t. -1 <= A^T w <= 1, as linprog's minimization of -y^T w."""
    m = A.shape[0]
    res = linprog(-y, A_ub=np.vstack([A.T, -A.T]), b_ub=np.ones(2 * A.shape[1]),
                  bounds=[(None, None)] * m, method="highs")
    assert res.status == 0, res.message
    return res.x


def _dual_complex(A, y):
    w = cp.Variable(A.shape[0], complex=True)
    prob = cp.Problem(cp.Maximize(cp.real(np.conj(y) @ w)), [cp.abs(A.conj().T @ w) <= 1])
    prob.solve(solver=cp.CLARABEL)
    assert prob.status == cp.OPTIMAL, prob.status
    return w.value


@pytest.mark.parametrize(("family", "seed", "cplx"), [("gaussian", 0, False),
                                                      ("bernoulli", 2, False),
                                                      ("gaussian", 1, True)])
def test_noisy_bp_truth_meets_the_dual_bound_written_here(family, seed, cplx):
    kw = {"complex": True} if cplx else {}
    p = bh.instances.make(family, seed=seed, m=30, n=90, k=5, beta=0.05, **kw)
    t = bh.truth.basis_pursuit(p, cache=False)
    assert t.status == "certified", t.message
    w = _dual_complex(p.A, p.y) if cplx else _dual_real(p.A, p.y)
    # the bound, made exactly dual feasible by scaling
    bound = float(np.vdot(p.y, w).real) / float(np.max(np.abs(p.A.conj().T @ w)))
    l1 = float(np.abs(t.x).sum())
    assert np.linalg.norm(p.A @ t.x - p.y) <= TOL["kkt"] * np.linalg.norm(p.y)
    assert bound <= l1 * (1 + 1e-12)  # weak duality, a sanity check of the program
    # the LP's vertex is exact to round-off (4e-15 measured); the SOCP's interior point to
    # its tolerance (3e-10 measured)
    assert l1 - bound <= (1e-8 if cplx else 1e-12) * l1
    assert t.objective == pytest.approx(l1, rel=TOL["ulp"])
    # not the planted signal: on noisy data the BP solution is a different point
    assert np.linalg.norm(t.x - p.x_true) > 1e-3 * np.linalg.norm(p.x_true)
