"""The optimality certificates do not trust any solver: they accept exact optima, reject
near-optima, and their bounds are valid for any input."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from scipy.sparse.linalg import aslinearoperator

import benchharness as bh
from benchharness.truth.conditioning import condition
from benchharness.truth.refine import refine_lasso
from benchharness.truth.solvers import cvxpy_

from .conftest import TOL, full_bp_program, rel


def _certified(seed=0, complex_=False, **kw):
    params = dict(m=30, n=90, k=5) | kw
    return bh.instances.make("certified", seed=seed, complex=complex_, **params)


# -- BP: check_bp ---------------------------------------------------------------------------
@pytest.mark.parametrize("complex_", [False, True])
def test_planted_solution_is_certified_with_the_least_squares_dual(complex_):
    p = _certified(seed=1, complex_=complex_, k=3)
    assert p.meta["certificate_method"] == "min_norm"
    c = bh.truth.check_bp(p.A, p.y, p.x_true)
    assert c.certified and c.method == "least_squares"
    assert c.primal_residual <= TOL["kkt"] and c.duality_gap <= TOL["kkt"]
    assert c.sign_residual <= TOL["kkt"] and c.dual_infeasibility <= TOL["kkt"]


@pytest.mark.parametrize("complex_", [False, True])
def test_perturbed_solution_is_rejected(complex_):
    p = _certified(seed=2, complex_=complex_, k=3)
    rng = np.random.default_rng(0)
    x = p.x_true + 1e-4 * np.linalg.norm(p.x_true) * rng.standard_normal(p.n) / np.sqrt(p.n)
    c = bh.truth.check_bp(p.A, p.y, x)
    assert not c.passed and not c.certified
    assert c.primal_residual > TOL["cert"]


@pytest.mark.parametrize("complex_", [False, True])
def test_least_norm_solution_is_feasible_but_rejected(complex_):
    p = _certified(seed=3, complex_=complex_, k=3)
    x = np.linalg.pinv(p.A) @ p.y  # A^+ y: feasible, dense, not the l1 minimizer
    c = bh.truth.check_bp(p.A, p.y, x)
    assert c.primal_residual <= TOL["kkt"]  # rejected for optimality, not feasibility
    assert not c.passed
    assert max(c.sign_residual, c.duality_gap, c.dual_infeasibility) > TOL["cert"]


def test_feasible_nullspace_perturbation_is_rejected_even_with_the_true_dual():
    p = _certified(seed=4, k=3)
    w = np.asarray(p.meta["certificate_w"])
    N = scipy.linalg.null_space(p.A)
    x = p.x_true + 1e-3 * N @ np.random.default_rng(1).standard_normal(N.shape[1])
    c = bh.truth.check_bp(p.A, p.y, x, w=w, support=np.flatnonzero(p.x_true))
    assert c.primal_residual <= TOL["kkt"]
    assert not c.passed and c.duality_gap > TOL["cert"]
    # ... while the planted x with the same w passes
    assert bh.truth.check_bp(p.A, p.y, p.x_true, w=w).certified


# -- BP: the certified lower bound ------------------------------------------------------------
@pytest.mark.parametrize("complex_", [False, True])
def test_lower_bound_holds_for_any_w_and_is_tight_at_the_certificate(complex_):
    p = _certified(seed=5, complex_=complex_)
    opt = np.abs(p.x_true).sum()
    rng = np.random.default_rng(2)
    for _ in range(200):
        w = rng.standard_normal(p.m) + (1j * rng.standard_normal(p.m) if complex_ else 0)
        assert bh.truth.lower_bound(p.A, p.y, w) <= opt * (1 + 1e-14)
        # also for iterates' residuals, the typical w a report would use
        r = p.y - p.A @ (p.x_true + 0.1 * rng.standard_normal(p.n))
        assert bh.truth.lower_bound(p.A, p.y, r) <= opt * (1 + 1e-14)
    w = np.asarray(p.meta["certificate_w"])
    assert bh.truth.lower_bound(p.A, p.y, w) == pytest.approx(opt, rel=TOL["kkt"])


def test_lower_bound_and_check_accept_a_linear_operator():
    p = _certified(seed=6, k=3)
    op = aslinearoperator(p.A)
    w = np.asarray(p.meta["certificate_w"])
    assert bh.truth.lower_bound(op, p.y, w) == bh.truth.lower_bound(p.A, p.y, w)
    assert bh.truth.check_bp(op, p.y, p.x_true, w=w).certified


# -- BP: the heuristic optimality check --------------------------------------------------------
@pytest.mark.parametrize("complex_", [False, True])
def test_hoc_falls_back_to_the_lp_certificate_when_least_squares_fails(complex_):
    # k = 6 of m = 20: the minimum-norm certificate exceeds 1 off the support (1.2-1.6)
    p = bh.instances.make("certified", seed=0, m=20, n=60, k=6, complex=complex_,
                          min_margin=0.01)
    assert bh.truth.check_bp(p.A, p.y, p.x_true).off_support_max > 1
    x_hat, c = bh.truth.heuristic_optimality_check(p.A, p.y, p.x_true, duals=())
    assert c.certified and c.method == "lp"
    assert c.off_support_max == pytest.approx(1 - p.meta["certificate_margin"], abs=1e-6)
    assert rel(x_hat, p.x_true) <= TOL["planted"]


def test_hoc_refines_an_interior_point_x_to_round_off_at_high_dynamic_range():
    p = _certified(seed=7, dynamic_range="high", k=6)
    mags = np.abs(p.x_true[p.x_true != 0])
    assert mags.max() / mags.min() > 1e2
    cond = condition(p.A, p.y, compress=True)
    prob, x, eq = full_bp_program(cond.A, cond.y)
    assert cvxpy_.run(prob, bh.truth.TruthSettings()).status == "optimal"
    x_raw = cond.x_out(x.value)
    x_hat, c = bh.truth.heuristic_optimality_check(
        p.A, p.y, x_raw, duals=[cond.w_out(-np.asarray(eq.dual_value))])
    assert c.certified
    assert np.array_equal(c.support, np.flatnonzero(p.x_true))
    assert rel(x_hat, p.x_true) <= 1e-13 < rel(x_raw, p.x_true)


def test_lp_certificate_matches_the_planted_margin():
    p = bh.instances.make("certified", seed=1, m=20, n=60, k=6, min_margin=0.01)
    S = np.flatnonzero(p.x_true)
    w = bh.truth.lp_certificate(p.A, S, np.sign(p.x_true[S]))
    off = np.abs(np.delete(p.A.T @ w, S)).max()
    assert off == pytest.approx(1 - p.meta["certificate_margin"], abs=1e-6)
    assert np.abs(p.A[:, S].T @ w - np.sign(p.x_true[S])).max() <= 1e-8


# -- LASSO --------------------------------------------------------------------------------------
@pytest.mark.parametrize("complex_", [False, True])
def test_check_lasso_accepts_the_planted_minimizer_and_rejects_a_perturbation(complex_):
    p = bh.instances.make("certified_lasso", seed=0, m=30, n=90, k=5, lam=0.2,
                          complex=complex_)
    lam = p.meta["lam"]
    c = bh.truth.check_lasso(p.A, p.y, p.x_true, lam)
    assert c.certified and c.kkt_residual <= TOL["kkt"] and c.duality_gap <= TOL["kkt"]
    x = p.x_true.copy()
    x[np.flatnonzero(x)[0]] *= 1 + 1e-4
    bad = bh.truth.check_lasso(p.A, p.y, x, lam)
    assert not bad.passed and bad.kkt_residual > TOL["cert"]


@pytest.mark.parametrize("complex_", [False, True])
def test_lasso_gap_bounds_the_suboptimality_of_any_x(complex_):
    p = bh.instances.make("certified_lasso", seed=1, m=25, n=75, k=4, lam=0.1,
                          complex=complex_)
    lam = p.meta["lam"]
    best = bh.truth.lasso_objective(p.A, p.y, p.x_true, lam)
    assert bh.truth.lasso_duality_gap(p.A, p.y, p.x_true, lam) <= TOL["kkt"]
    rng = np.random.default_rng(3)
    for scale in (1e-6, 1e-3, 1e-1, 1.0):
        for _ in range(20):
            d = rng.standard_normal(p.n) + (1j * rng.standard_normal(p.n) if complex_ else 0)
            x = p.x_true + scale * d
            P = bh.truth.lasso_objective(p.A, p.y, x, lam)
            gap = bh.truth.lasso_duality_gap(p.A, p.y, x, lam)
            assert 0 <= P - best <= gap * P * (1 + 1e-12) + 1e-14 * P


def test_complex_lasso_newton_refinement_converges_from_a_perturbed_start():
    p = bh.instances.make("certified_lasso", seed=2, m=25, n=75, k=5, lam=0.3, complex=True)
    S = np.asarray(p.meta["support"])
    rng = np.random.default_rng(4)
    x0 = p.x_true.copy()
    x0[S] *= 1 + 1e-3 * (rng.standard_normal(S.size) + 1j * rng.standard_normal(S.size))
    x = refine_lasso(p.A, p.y, p.meta["lam"], S, x0)
    assert x is not None and rel(x, p.x_true) <= 1e-13


# -- check_bp on both sides of each of its lines, on 2 x 3 data by hand ----------------------
# A = [e_0, e_1, c], y = (1, h), x = e_0, w = (1, 0) + v: A^T w = (w_0, w_1, c^T w). With
# h = 0 and v = 0 every optimality residual is 0; each row below moves one quantity to just
# inside (x 1/2) or just outside (x 2) the tolerance.
_TOL = 1e-6
_E0 = np.array([1.0, 0.0, 0.0])


def _bp(c=(0.5, 0.0), h=0.0, v=(0.0, 0.0)):
    A = np.column_stack([[1.0, 0.0], [0.0, 1.0], c])
    y = np.array([1.0, h])
    w = np.array([1.0, 0.0]) + np.array(v)
    return bh.truth.check_bp(A, y, _E0, w=w, tol=_TOL)


BP_LINES = [
    # (data, passed, unique, the residual that decides and its value)
    (dict(), True, True, "dual_infeasibility", 0.0),
    (dict(h=0.5 * _TOL), True, True, "primal_residual", 0.5 * _TOL / np.hypot(1, 0.5 * _TOL)),
    (dict(h=2 * _TOL), False, True, "primal_residual", 2 * _TOL / np.hypot(1, 2 * _TOL)),
    # the off-support column at |a_2^T w| = 1 + d: optimal (to tol) but never unique
    (dict(c=(1 + 0.5 * _TOL, 0.0)), True, False, "dual_infeasibility", 0.5 * _TOL),
    (dict(c=(1 + 2 * _TOL, 0.0)), False, False, "dual_infeasibility", 2 * _TOL),
    # exactly tight off the support (a copy of a_0): optimal, another solution exists
    (dict(c=(1.0, 0.0)), True, False, "off_support_max", 1.0),
    (dict(c=(1 - 1e-6, 0.0)), True, True, "off_support_max", 1 - 1e-6),
    # w_0 = 1 + d: the sign condition and the gap both move by d
    (dict(v=(0.5 * _TOL, 0.0)), True, True, "sign_residual", 0.5 * _TOL),
    (dict(v=(2 * _TOL, 0.0)), False, True, "sign_residual", 2 * _TOL),
    (dict(v=(-2 * _TOL, 0.0)), False, True, "duality_gap", 2 * _TOL),
    # w_1 = 1 + d: A^T w exceeds 1 on the free column e_1 only
    (dict(v=(0.0, 1 + 0.5 * _TOL)), True, False, "dual_infeasibility", 0.5 * _TOL),
    (dict(v=(0.0, 1 + 2 * _TOL)), False, False, "dual_infeasibility", 2 * _TOL),
]


@pytest.mark.parametrize(("data", "passed", "unique", "name", "value"), BP_LINES)
def test_check_bp_on_both_sides_of_each_line(data, passed, unique, name, value):
    c = _bp(**data)
    assert c.residuals()[name] == pytest.approx(value, rel=1e-6, abs=1e-15)
    assert (c.passed, c.unique, c.certified) == (passed, unique, passed and unique)
    assert (c.violation <= 1.0) is passed


def test_check_bp_with_a_non_injective_support_is_optimal_but_not_unique():
    """S = {0, 2} with a_2 = a_0: A_S is not injective, whatever the margin off S."""
    A = np.column_stack([[1.0, 0.0], [0.0, 1.0], [1.0, 0.0]])
    x = np.array([0.5, 0.0, 0.5])
    c = bh.truth.check_bp(A, np.array([1.0, 0.0]), x, w=np.array([1.0, 0.0]), tol=_TOL)
    assert c.passed and c.off_support_max == 0.0 and not c.unique


def test_lower_bound_by_hand():
    """Re(y^* w) / ||A^* w||_inf: for A = I_2 padded with (1, 1), y = (1, 2), w = (1, 1):
    3 / 2; the BP value there is ||x_bp||_1 = 2 (x = 1 on the padded column and 1 on e_1)."""
    A = np.column_stack([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    y = np.array([1.0, 2.0])
    assert bh.truth.lower_bound(A, y, np.array([1.0, 1.0])) == 1.5
    assert bh.truth.lower_bound(A, y, np.array([0.0, 1.0])) == 2.0  # tight: the dual optimum
    c = bh.truth.check_bp(A, y, np.array([0.0, 1.0, 1.0]), w=np.array([0.0, 1.0]), tol=_TOL)
    assert c.passed and c.lower_bound == 2.0
