"""Linearized Bregman: its limit is the regularized problem's solution, x_bp once tau is
large enough (exact regularization); batched columns are separate runs."""

from __future__ import annotations

import cvxpy as cp
import numpy as np
import pytest

import benchharness as bh
from benchharness.errors import InvalidParameter


def rel(x, ref):
    return float(np.linalg.norm(x - ref) / np.linalg.norm(ref))


@pytest.fixture(scope="module")
def certified():
    return bh.instances.make("certified", seed=0, m=60, n=200, k=6)


@pytest.mark.parametrize("complex_", [False, True])
def test_large_alpha_reaches_x_bp(complex_):
    p = bh.instances.make("certified", seed=0, m=60, n=200, k=6, complex=complex_)
    ts = bh.solve(p, "linearized_bregman", alpha=[20, 200], max_iter=20000, tol=1e-13,
                  step=1.9)
    for t in ts:
        assert t.status == "converged" and rel(t.x, p.x_true) < 1e-8


def test_small_alpha_converges_to_the_regularized_problem_not_to_bp(certified):
    """At alpha = 0.5 the limit is argmin tau||x||_1 + ||A||^2/2 ||x||^2 s.t. Ax = y, found
    here independently by CVXPY (Clarabel), and it is not x_bp."""
    p = certified
    tau = float(p.tau(0.5))
    L = p.norm**2
    x = cp.Variable(p.n)
    cp.Problem(cp.Minimize(tau * cp.norm1(x) + L / 2 * cp.sum_squares(x)),
               [p.A @ x == p.y]).solve(solver=cp.CLARABEL, tol_gap_abs=1e-12,
                                       tol_gap_rel=1e-12, tol_feas=1e-12)
    t = bh.solve(p, "linearized_bregman", alpha=0.5, max_iter=20000, tol=1e-13, step=1.9)
    assert rel(t.x, x.value) < 1e-6
    assert rel(t.x, p.x_true) > 0.1


def test_batch_equals_separate_runs_and_two_products_per_iteration(certified):
    alphas = [2, 20]
    both = bh.solve(certified, "linearized_bregman", alpha=alphas, max_iter=400)
    for a, t in zip(alphas, both, strict=True):
        one = bh.solve(certified, "linearized_bregman", alpha=a, max_iter=400)
        np.testing.assert_allclose(t.x, one.x, rtol=0, atol=1e-12)
        assert t.iterations == one.iterations
        assert t.products == one.products == 2 * t.iterations


def test_x_stays_zero_while_w_grows_without_stopping_early(certified):
    """For alpha > 1, x_1 = 0: a stop on x alone would end at iteration 1."""
    t = bh.solve(certified, "linearized_bregman", alpha=20, max_iter=20000, tol=1e-10)
    assert t.iterations > 50


@pytest.mark.parametrize("step", [0.0, 2.0, -1.0, True])
def test_step_outside_the_stable_range_is_refused(certified, step):
    with pytest.raises(InvalidParameter, match="step"):
        bh.solve(certified, "linearized_bregman", alpha=20, step=step)


@pytest.mark.parametrize("complex_", [False, True])
def test_the_dual_is_the_multiplier_of_the_returned_iterate(complex_):
    """``Trace.dual`` is w_k with x_k = delta eta_tau(A^* w_k) (v = A^* w by linearity),
    recomputed here from the returned x and dual alone."""
    p = bh.instances.make("certified", seed=1, m=40, n=120, k=4, complex=complex_)
    for t in bh.solve(p, "linearized_bregman", alpha=[2, 20], max_iter=300, tol=0):
        v = p.rmatvec(t.dual)
        mod = np.abs(v)
        shrunk = np.where(mod > t.tau, (1 - t.tau / np.maximum(mod, 1e-300)) * v, 0)
        x = shrunk / p.norm**2
        assert np.linalg.norm(t.x - x) <= 1e-10 * np.linalg.norm(t.x)
