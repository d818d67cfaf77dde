"""The optimality certificates do not trust any solver: they accept exact optima, reject
near-optima, and their bounds are valid for any input."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from scipy.sparse.linalg import aslinearoperator

import benchharness as bh
from benchharness.truth.bp_certificate import least_squares_dual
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


# -- check_bp's edges: zero data, zero x, scales other than 1, given supports ---------------
def test_zero_x_for_zero_data_is_the_certified_solution():
    """y = 0: x = 0 is the unique BP solution; with no support the least-squares w is 0,
    every residual is 0 and the lower bound is 0 (the data has norm 0, not -inf)."""
    A = np.column_stack([[1.0, 0.0], [0.0, 1.0], [0.5, 0.0]])
    c = bh.truth.check_bp(A, np.zeros(2), np.zeros(3), tol=_TOL)
    assert c.support.size == 0 and c.method == "least_squares"
    assert np.array_equal(c.w, np.zeros(2))
    assert c.residuals() == dict(primal_residual=0.0, dual_infeasibility=0.0, sign_residual=0.0,
                                 duality_gap=0.0, lower_bound=0.0, off_support_max=0.0,
                                 support_size=0.0)
    assert c.certified
    # a nonzero x for y = 0: the residual is absolute, ||A e_0|| = 1 (not relative to 0)
    c = bh.truth.check_bp(A, np.zeros(2), _E0, w=np.zeros(2), tol=_TOL)
    assert c.primal_residual == 1.0 and not c.passed


@pytest.mark.parametrize("scale", [0.5, 2.0])
def test_zero_x_for_nonzero_data(scale):
    """x = 0, y = (s, 0): the primal residual is ||y|| / ||y|| = 1 at any scale s; without
    a w the lower bound says nothing (-inf); with w = (1/2, 0) the gap is |0 - s/2| / 1
    (||x||_1 = 0 divides by 1) and the bound Re(y^* w) / ||A^T w||_inf = (s/2) / (1/2)."""
    A = np.column_stack([[1.0, 0.0], [0.0, 1.0], [0.5, 0.0]])
    y = np.array([scale, 0.0])
    c = bh.truth.check_bp(A, y, np.zeros(3), tol=_TOL)
    assert (c.primal_residual, c.lower_bound, c.duality_gap) == (1.0, float("-inf"), 0.0)
    c = bh.truth.check_bp(A, y, np.zeros(3), w=np.array([0.5, 0.0]), tol=_TOL)
    assert c.duality_gap == scale / 2 and c.lower_bound == scale
    assert c.method == "given" and np.array_equal(c.w, [0.5, 0.0])


@pytest.mark.parametrize("scale", [0.5, 2.0])
def test_residuals_are_relative_to_the_size_of_x_and_y(scale):
    """x = s e_0, y = (s, h s), w = (1 - d, 0): the primal residual is h (relative to
    ||y|| ~ s), the gap is d (relative to ||x||_1 = s), the bound s (1 - d) / (1 - d) = s."""
    A = np.column_stack([[1.0, 0.0], [0.0, 1.0], [0.5, 0.0]])
    h, d = 1e-3, 0.5
    c = bh.truth.check_bp(A, np.array([scale, h * scale]), scale * _E0, w=np.array([1 - d, 0.0]))
    assert c.primal_residual == pytest.approx(h / np.hypot(1, h), rel=1e-12)
    assert c.duality_gap == pytest.approx(d, rel=1e-12)
    assert c.lower_bound == pytest.approx(scale, rel=1e-12)
    assert c.sign_residual == pytest.approx(d, rel=1e-12)


def test_the_default_support_is_the_entries_above_1e_12_of_the_largest():
    """x = (2, 2e-12, 1e-12): 2e-12 is exactly 1e-12 of the largest, not above it."""
    A = np.column_stack([[1.0, 0.0], [0.0, 1.0], [0.5, 0.5]])
    x = np.array([2.0, 2e-12, 1e-12])
    c = bh.truth.check_bp(A, A @ x, x, tol=_TOL)
    assert c.support.tolist() == [0]


@pytest.mark.parametrize("support", [[], [0], np.array([0])])
def test_a_support_may_be_given_as_a_list(support):
    c = bh.truth.check_bp(np.eye(2, 3) + 0.5 * np.eye(2, 3, 2), np.array([1.0, 0.0]), _E0,
                          w=np.array([1.0, 0.0]), support=support, tol=_TOL)
    assert c.support.dtype.kind == "i" and c.support.tolist() == list(support)


def test_a_support_of_every_column_has_nothing_off_it():
    """A = I_2, x = y = (1, -2), w = (1, -1): nothing off the support, so the solution is
    unique (A_S = I injective) with off_support_max 0."""
    y = np.array([1.0, -2.0])
    c = bh.truth.check_bp(np.eye(2), y, y, w=np.array([1.0, -1.0]), tol=_TOL)
    assert c.off_support_max == 0.0 and c.certified and c.lower_bound == 3.0


def test_a_complex_phase_error_fails_the_sign_condition_though_the_gap_is_second_order():
    """w_0 = exp(i t): |A^T w| stays 1 and the gap is 1 - cos t ~ t^2 / 2 = 2e-12, far
    below tol, but sign_residual |exp(i t) - 1| ~ t = 2e-6 is above it: not optimal."""
    t = 2 * _TOL
    c = _bp(v=(np.exp(1j * t) - 1.0, 0.0))
    assert c.duality_gap == pytest.approx(1 - np.cos(t), rel=1e-3)
    assert c.sign_residual == pytest.approx(2 * np.sin(t / 2), rel=1e-9)
    assert c.dual_infeasibility <= 1e-15 and c.primal_residual == 0.0
    assert not c.passed
    assert _bp(v=(np.exp(0.5j * _TOL) - 1.0, 0.0)).passed


def test_passing_at_exactly_the_tolerance_and_not_one_ulp_below():
    first = _bp(h=2 * _TOL)
    value = first.primal_residual
    A = np.column_stack([[1.0, 0.0], [0.0, 1.0], [0.5, 0.0]])
    y, w = np.array([1.0, 2 * _TOL]), np.array([1.0, 0.0])
    assert bh.truth.check_bp(A, y, _E0, w=w, tol=value).passed
    assert not bh.truth.check_bp(A, y, _E0, w=w, tol=float(np.nextafter(value, 0))).passed


def test_uniqueness_at_exactly_its_margin_and_one_ulp_above():
    from benchharness.truth.settings import UNIQUE_MARGIN

    line = 1.0 - UNIQUE_MARGIN
    assert _bp(c=(line, 0.0)).off_support_max == line and _bp(c=(line, 0.0)).unique
    assert not _bp(c=(float(np.nextafter(line, 2.0)), 0.0)).unique


def test_the_least_squares_w_satisfies_the_sign_condition_and_is_returned():
    p = _certified(seed=1)
    c = bh.truth.check_bp(p.A, p.y, p.x_true)
    S = np.flatnonzero(p.x_true)
    np.testing.assert_allclose(p.A[:, S].T @ c.w, np.sign(p.x_true[S]), atol=1e-12)
    # and it is the least-norm such w: in the range of A_S
    P = p.A[:, S] @ np.linalg.pinv(p.A[:, S])
    np.testing.assert_allclose(P @ c.w, c.w, atol=1e-12)


def test_least_squares_dual_of_a_wide_support_is_the_least_squares_solution():
    """|S| > m: A_S^* w = s has no exact solution; the w returned is numpy's least squares."""
    rng = np.random.default_rng(5)
    AS, s = rng.standard_normal((3, 5)), np.sign(rng.standard_normal(5))
    w = least_squares_dual(AS, s)
    np.testing.assert_allclose(w, np.linalg.pinv(AS.T) @ s, rtol=1e-12)


def test_describe_and_residuals_name_what_holds():
    certified, optimal, failed = _bp(), _bp(c=(1.0, 0.0)), _bp(h=2 * _TOL)
    assert certified.describe().startswith("certified unique optimum (w from given): primal ")
    assert optimal.describe().startswith("optimal, uniqueness not certified (w from given)")
    assert failed.describe().startswith("not certified (w from given): primal ")
    assert set(certified.residuals()) == {"primal_residual", "dual_infeasibility",
                                          "sign_residual", "duality_gap", "lower_bound",
                                          "off_support_max", "support_size"}
    assert certified.residuals()["lower_bound"] == certified.lower_bound == 1.0
    assert certified.residuals()["support_size"] == 1.0


def test_the_better_certificate_is_certified_then_passed_then_more_exact():
    """The HOC keeps the first of equals and otherwise ranks: certified > passed >
    failed, then the smaller primal residual among passing ones, the smaller violation
    among failing ones."""
    from benchharness.truth.bp_certificate import _better

    certified, optimal = _bp(), _bp(c=(1.0, 0.0))
    worse_passing = _bp(h=0.5 * _TOL)  # certified too, with a primal residual
    failed, failed_more = _bp(h=2 * _TOL), _bp(h=4 * _TOL)
    assert _better(None, failed)
    assert _better(failed, worse_passing) and _better(optimal, worse_passing)
    assert not _better(worse_passing, optimal) and not _better(certified, failed)
    assert _better(worse_passing, certified) and not _better(certified, worse_passing)
    assert _better(failed_more, failed) and not _better(failed, failed_more)
    assert not _better(certified, _bp()) and not _better(failed, _bp(h=2 * _TOL))


# -- the HOC on supports of the sizes noisy data give, against CVXPY's own optimum -----------
def _real_a_complex_y():
    """A real A with complex y (x complex): the HOC must treat the data as complex."""
    rng = np.random.default_rng(6)
    A = rng.standard_normal((10, 30))
    y = A[:, :3] @ (rng.standard_normal(3) + 1j * rng.standard_normal(3))
    return bh.Problem(A, y + 0.2 * np.linalg.norm(y) / np.sqrt(10) * (
        rng.standard_normal(10) + 1j * rng.standard_normal(10)) / np.sqrt(2))


_HOC_DATA = {
    "noisy real": lambda: bh.instances.make("gaussian", seed=1, m=10, n=30, k=3, beta=0.2),
    "noisy complex": lambda: bh.instances.make("gaussian", seed=1, m=10, n=30, k=3, beta=0.2,
                                               complex=True),
    "real A, complex y": _real_a_complex_y,
    "one-sparse": lambda: _certified(seed=2, m=10, n=30, k=1),
}


@pytest.mark.parametrize("data", list(_HOC_DATA))
def test_hoc_certifies_noisy_and_one_sparse_bp_solutions_at_cvxpys_optimum(data):
    """Noisy real data: |S| = m (A_S square); noisy complex data, also with a real A:
    m < |S| < 2m (A_S not injective, only the Newton system with the solver's dual
    determines x); a 1-sparse planted x. Each is certified by the HOC at the value
    CVXPY + Clarabel reach."""
    import cvxpy as cp

    from benchharness.truth.settings import TruthSettings

    p = _HOC_DATA[data]()
    cplx = bool(np.iscomplexobj(p.y))
    prob, x, eq = full_bp_program(p.A, p.y)
    prob.solve(solver=cp.CLARABEL, **TruthSettings.for_data(is_complex=cplx).clarabel_options())
    w = -np.asarray(eq.dual_value).ravel()
    x_hat, c = bh.truth.heuristic_optimality_check(p.A, p.y, np.asarray(x.value), duals=[w],
                                                  use_lp=False)
    size = np.count_nonzero(x_hat)
    assert {"noisy real": size == 10, "one-sparse": size == 1}.get(data, 10 < size < 20)
    assert c.certified and c.method == "solver_dual"  # its dual, made exact on S, wins
    assert np.iscomplexobj(x_hat) is cplx
    assert np.abs(x_hat).sum() == pytest.approx(prob.value, rel=1e-7)
    assert rel(p.A @ x_hat, p.y) <= 1e-12


def test_lp_certificate_is_invariant_to_the_scale_of_a():
    """The program runs on A scaled to unit largest column norm and maps w back: for 3 A
    the w is that of A divided by 3, and satisfies (3 A_S)^T w = sign(x_S) exactly."""
    p = _certified(seed=3)
    S = np.flatnonzero(p.x_true)
    s = np.sign(p.x_true[S])
    w1 = bh.truth.lp_certificate(p.A, S, s)
    w3 = bh.truth.lp_certificate(3.0 * p.A, S, s)
    np.testing.assert_allclose((3.0 * p.A[:, S]).T @ w3, s, atol=1e-9)
    off = np.setdiff1d(np.arange(p.n), S)
    assert np.max(np.abs(3.0 * p.A[:, off].T @ w3)) == pytest.approx(
        np.max(np.abs(p.A[:, off].T @ w1)), rel=1e-6)


def test_lp_certificate_with_one_column_off_the_support():
    """A = [e_0, e_1, c], S = {0, 1}: A_S^T w = (1, -1) fixes w = (1, -1), whose margin
    on the one column off S is |c_0 - c_1|."""
    A = np.column_stack([[1.0, 0.0], [0.0, 1.0], [0.3, 0.2]])
    w = bh.truth.lp_certificate(A, np.array([0, 1]), np.array([1.0, -1.0]))
    np.testing.assert_allclose(w, [1.0, -1.0], atol=1e-9)
    assert abs(A[:, 2] @ w) == pytest.approx(0.1, rel=1e-8)


@pytest.mark.parametrize("complex_", [False, True])
def test_hoc_without_duals_or_lp_certifies_with_the_least_squares_dual(complex_):
    """No solver dual and no LP: the HOC's own least-norm w (one QR of A_S) must be the
    Fuchs certificate A_S (A_S^* A_S)^{-1} s, computed here by a pseudo-inverse."""
    p = _certified(seed=1, complex_=complex_, k=3)
    assert p.meta["certificate_method"] == "min_norm"  # the planted w is that one
    x_hat, c = bh.truth.heuristic_optimality_check(p.A, p.y, p.x_true, duals=(), use_lp=False)
    S = np.flatnonzero(p.x_true)
    assert c.certified and c.method == "least_squares" and rel(x_hat, p.x_true) <= 1e-12
    s = p.x_true[S] / np.abs(p.x_true[S])
    np.testing.assert_allclose(c.w, np.linalg.pinv(p.A[:, S].conj().T) @ s, atol=1e-10)


def test_lp_certificate_on_a_rank_deficient_matrix_searches_the_range_basis():
    """A of rank 6 in R^{8 x 30}: w is sought in range(U_r) (``basis``). Its margin
    max |A_off^T w| is the optimum of the same LP written here with scipy's linprog over
    w = U_r v, and the equality A_S^T w = s holds; without the basis the program is
    posed over all of R^8, where A^T w cannot see the null directions."""
    from scipy.optimize import linprog

    rng = np.random.default_rng(5)
    m, n, r = 8, 30, 6
    A = rng.standard_normal((m, r)) @ rng.standard_normal((r, n))
    U = np.linalg.svd(A)[0][:, :r]
    S = np.array([2, 11, 17])
    s = np.array([1.0, -1.0, 1.0])
    w = bh.truth.lp_certificate(A, S, s, basis=U)
    assert w is not None and w.shape == (m,)
    np.testing.assert_allclose(A[:, S].T @ w, s, atol=1e-8)
    # w lies in the range of U: no component along the left null space of A
    assert np.linalg.norm(w - U @ (U.T @ w)) <= 1e-10 * np.linalg.norm(w)
    off = np.setdiff1d(np.arange(n), S)
    B = U.T @ A  # (r, n): variables v (r) and t, minimize t
    c = np.r_[np.zeros(r), 1.0]
    rows = np.vstack([np.c_[B[:, off].T, -np.ones(off.size)],
                      np.c_[-B[:, off].T, -np.ones(off.size)]])
    lp = linprog(c, A_ub=rows, b_ub=np.zeros(2 * off.size),
                 A_eq=np.c_[B[:, S].T, np.zeros(S.size)], b_eq=s,
                 bounds=[(None, None)] * r + [(0, None)], method="highs")
    assert lp.status == 0
    assert np.max(np.abs(A[:, off].T @ w)) == pytest.approx(lp.fun, rel=1e-6, abs=1e-9)


@pytest.mark.parametrize(("t", "unique"), [(1e-6, True), (1e-9, True), (1e-10, False),
                                           (1e-12, False)])
def test_uniqueness_needs_a_numerically_injective_support_on_both_sides_of_its_line(t, unique):
    """A = [e_0, (cos t, sin t), (0.1, 0)], x = (1, -1, 0): A_S is injective for every
    t > 0 and x the unique BP solution, but the certificate proves it only while cond(A_S)
    ~ 2/t stays below 1e10 (its triangular reciprocal condition above 1e-10): t = 1e-9
    (rcond 5e-10) is certified, t = 1e-10 (5e-11) optimal but not proven unique."""
    A = np.column_stack([[1.0, 0.0], [np.cos(t), np.sin(t)], [0.1, 0.0]])
    x = np.array([1.0, -1.0, 0.0])
    w = np.array([1.0, -(1 + np.cos(t)) / np.sin(t)])  # A_S^T w = (1, -1)
    cert = bh.truth.check_bp(A, A @ x, x, w=w)
    assert cert.passed and cert.off_support_max == pytest.approx(0.1)
    assert cert.unique is unique
    _, hoc = bh.truth.heuristic_optimality_check(A, A @ x, x, duals=[w], use_lp=False)
    assert hoc.certified is unique
