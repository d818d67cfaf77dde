"""metrics: each column against values computed by hand on a 2 x 3 problem."""

import math

import numpy as np
import pandas as pd
import pytest

from benchharness.algorithms.trace import HISTORY_COLUMNS, Trace
from benchharness.metrics import (
    CellIdentity,
    CellTruths,
    ProblemFacts,
    RowContext,
    cell_history,
    cell_row,
    failed_row,
    own_objective,
    relative_error,
    relative_error_inf,
    support_counts,
)
from benchharness.problem import Problem
from benchharness.schema import NOT_COMPUTED, RESULT_COLUMNS
from benchharness.store import results_frame
from benchharness.truth.result import Truth
from benchharness.vocabulary import Objective

from .tolerances import TOL

# A = [[1, 0, 1], [0, 1, 1]], x_true = e_0, y = (1, 0); ||A^T y||_inf = 1, so tau = alpha.
A = np.array([[1.0, 0.0, 1.0], [0.0, 1.0, 1.0]])
X_TRUE = np.array([1.0, 0.0, 0.0])
X = np.array([0.9, 0.02, 0.005])  # the "final iterate"
CTX = RowContext(run="r", case="c", support_threshold=1e-2, solved_threshold=1e-4)


def _problem():
    return Problem(A, A @ X_TRUE, x_true=X_TRUE, meta={"family": "custom"})


def _cell(solves="bp", alpha=2.0, max_iter=300):
    return CellIdentity(cell_id="c0", family="custom", instance="custom[m=2]",
                        params='{"m":2,"n":3}', seed=0, beta=0.0,
                        algorithm="gelma" if solves == "bp" else "fista", settings="",
                        alpha=alpha, solves=Objective(solves), max_iter=max_iter)


def _truth(kind, x, tau=None, seconds=1.5, status="certified"):
    obj = math.inf if x is None else float(np.abs(x).sum())
    return Truth(kind=kind, x=x, objective=obj, status=status, tau=tau, seconds=seconds)


def _trace(x=X, iterations=300, status="max_iter", first=None, history_errors=None):
    its = np.array([100, 200, 300])
    errs = history_errors if history_errors is not None else [0.5, 0.3, 0.2]
    hist = pd.DataFrame({"iteration": its, "err_x_true": errs, "err_x_bp": errs,
                         "err_x_lasso": np.nan, "residual": 0.1, "objective": 1.0,
                         "support_size": 2})[list(HISTORY_COLUMNS)]
    return Trace(algorithm="gelma", x=x, iterations=iterations, status=status, tau=2.0,
                 alpha=2.0, history=hist, seconds=0.3,
                 first_reached=first if first is not None else {})


def test_relative_errors_by_hand():
    assert relative_error(X, X_TRUE) == pytest.approx(math.sqrt(0.01 + 0.0004 + 0.000025))
    assert relative_error_inf(X, X_TRUE) == pytest.approx(0.1)
    assert relative_error(X, 2 * X_TRUE) == pytest.approx(math.sqrt(1.21 + 0.0004 + 0.000025) / 2)
    # A zero reference (LASSO at alpha >= 1): the absolute norm.
    assert relative_error(X, np.zeros(3)) == pytest.approx(math.sqrt(0.81 + 0.0004 + 0.000025))
    assert relative_error_inf(X, np.zeros(3)) == pytest.approx(0.9)
    assert math.isnan(relative_error(X, None)) and math.isnan(relative_error_inf(X, None))


def test_support_counts_by_hand():
    # cut = 1e-2 * max|x_true| = 0.01: entries 0 (0.9) and 1 (0.02) are in supp(x).
    got = support_counts(X, X_TRUE, 1e-2)
    assert got == {"true_support": 1, "found": 1, "missed": 0, "ghosts": 1,
                   "exact_support": False}
    # The threshold is relative to max|x_true|: scaling x_true by 10 raises the cut to 0.1.
    got = support_counts(X, 10 * X_TRUE, 1e-2)
    assert (got["found"], got["ghosts"], got["exact_support"]) == (1, 0, True)
    # A missed entry: x_true has two nonzeros, x recovers only one.
    got = support_counts(np.array([1.0, 0.0, 0.0]), np.array([1.0, 0.0, -0.5]), 1e-2)
    assert (got["true_support"], got["found"], got["missed"], got["ghosts"]) == (2, 1, 1, 0)


def test_objectives_by_hand():
    p = _problem()
    # A x - y = (0.905 - 1, 0.025): squared norm 0.009025 + 0.000625 = 0.00965.
    assert own_objective(p, X, "bp", 2.0) == pytest.approx(0.925)
    assert own_objective(p, X, "lasso", 2.0) == pytest.approx(2.0 * 0.925 + 0.5 * 0.00965)
    # Complex entries count by modulus.
    z = np.array([3 + 4j, 0, 0])
    assert own_objective(p, z, "bp", 1.0) == pytest.approx(5.0)


def test_bp_method_row_by_hand():
    p = _problem()
    truths = CellTruths(bp=_truth("bp", X_TRUE.copy(), seconds=1.5))
    first = {"x_bp": {1e-2: 5, 1e-3: 9}, "x_true": {1e-2: 6}}
    row = cell_row(_cell(), p, truths, _trace(first=first), context=CTX, seconds_algorithm=0.6)
    assert list(row) == list(RESULT_COLUMNS)
    assert (row["m"], row["n"], row["is_complex"], row["tau"]) == (2, 3, False, 2.0)
    assert row["own_truth"] == "x_bp"
    assert (row["has_x_true"], row["has_x_bp"], row["has_x_lasso"]) == (True, True, False)
    err = math.sqrt(0.010425)
    assert row["err_x_true"] == pytest.approx(err)
    assert row["err_x_bp"] == pytest.approx(err) and row["err_own"] == pytest.approx(err)
    assert math.isnan(row["err_x_lasso"])
    assert row["err_own_inf"] == pytest.approx(0.1)
    assert row["residual"] == pytest.approx(math.sqrt(0.00965))  # ||y|| = 1
    assert row["l1_norm"] == pytest.approx(0.925) and row["objective"] == pytest.approx(0.925)
    assert row["objective_own_truth"] == pytest.approx(1.0)
    # No dual in the trace: w = y - A x = (0.095, -0.025), A^T w = (0.095, -0.025, 0.07),
    # so the bound is y^T w / 0.095 = 1 = ||x_bp||_1, and the gap (0.925 - 1) / 1.
    assert row["bp_lower_bound"] == pytest.approx(1.0, rel=TOL["hand"])
    assert row["bp_gap"] == pytest.approx(-0.075, rel=TOL["hand"])
    assert (row["true_support"], row["found"], row["missed"], row["ghosts"]) == (1, 1, 0, 1)
    assert row["exact_support"] is False
    assert row["iters_own_1e-02"] == 5 and row["iters_own_1e-03"] == 9
    assert math.isnan(row["iters_own_1e-04"]) and math.isnan(row["iters_own_1e-08"])
    assert row["iters_true_1e-02"] == 6 and math.isnan(row["iters_true_1e-03"])
    # Budgets: 100 from the history, 300 = max_iter is the final iterate, beyond it NaN.
    assert row["err_true_at_100"] == pytest.approx(0.5)
    assert row["err_true_at_300"] == pytest.approx(err)
    assert math.isnan(row["err_true_at_1000"]) and math.isnan(row["err_true_at_3000"])
    assert row["solved"] is False  # 0.1 is not below 1e-4
    assert (row["bp_status"], row["lasso_status"], row["truth_status"]) == (
        "certified", NOT_COMPUTED, "certified")
    assert row["seconds_truth"] == 1.5
    assert row["seconds_per_iter"] == pytest.approx(0.6 / 300)
    assert (row["iterations"], row["max_iter"], row["status"], row["error"]) == (
        300, 300, "max_iter", "")
    results_frame([row])  # conforms to the declared schema


def test_bp_bound_uses_the_traces_dual():
    from dataclasses import replace

    p = _problem()
    truths = CellTruths(bp=_truth("bp", X_TRUE.copy()))
    # w = (1, 0.5): A^T w = (1, 0.5, 1.5), y^T w = 1, bound 1 / 1.5 <= ||x_bp||_1 = 1
    trace = replace(_trace(), dual=np.array([1.0, 0.5]))
    row = cell_row(_cell(), p, truths, trace, context=CTX, seconds_algorithm=0.6)
    assert row["bp_lower_bound"] == pytest.approx(2 / 3, rel=TOL["hand"])
    assert row["bp_gap"] == pytest.approx((0.925 - 2 / 3) / (2 / 3), rel=TOL["hand"])
    # a dual with A^T w = 0 bounds nothing: NaN, not -inf
    row = cell_row(_cell(), p, truths, replace(_trace(), dual=np.zeros(2)), context=CTX,
                   seconds_algorithm=0.6)
    assert math.isnan(row["bp_lower_bound"]) and math.isnan(row["bp_gap"])


def test_lasso_method_row_uses_its_own_truth_and_time():
    p = _problem()
    x_lasso = np.array([0.5, 0.0, 0.0])
    truths = CellTruths(bp=_truth("bp", X_TRUE.copy(), seconds=1.5),
                        lasso=_truth("lasso", x_lasso, tau=0.5, seconds=0.25,
                                     status="solved_unverified"))
    row = cell_row(_cell("lasso", alpha=0.5), p, truths, _trace(x=x_lasso + 1e-6),
                   context=CTX, seconds_algorithm=0.3)
    assert row["own_truth"] == "x_lasso" and row["tau"] == 0.5
    assert row["err_own"] == pytest.approx(math.sqrt(3) * 1e-6 / 0.5)
    assert row["err_own_inf"] == pytest.approx(2e-6)
    assert row["err_x_bp"] == pytest.approx(relative_error(x_lasso + 1e-6, X_TRUE))
    assert row["solved"] is True  # err_own_inf 2e-6 < solved_threshold 1e-4
    assert row["truth_status"] == "solved_unverified" and row["lasso_status"] == row[
        "truth_status"]
    # LASSO objective at the truth: 0.5 * 0.5 + 0.5 * ||(0.5 - 1, 0)||^2 = 0.25 + 0.125
    assert row["objective_own_truth"] == pytest.approx(0.375)
    assert row["seconds_truth"] == pytest.approx(1.75)


def test_solved_threshold_is_strict_and_uses_the_max_norm():
    p = _problem()
    truths = CellTruths(bp=_truth("bp", X_TRUE.copy()))
    near = X_TRUE + np.array([5e-5, -5e-5, 0.0])
    row = cell_row(_cell(), p, truths, _trace(x=near), context=CTX, seconds_algorithm=0.1)
    assert row["err_own_inf"] == pytest.approx(5e-5) and row["solved"] is True
    ctx = RowContext(run="r", case="c", solved_threshold=5e-5)
    row = cell_row(_cell(), p, truths, _trace(x=X_TRUE + 6e-5), context=ctx,
                   seconds_algorithm=0.1)
    assert row["solved"] is False


def test_budgets_of_a_converged_and_a_diverged_run():
    p = _problem()
    truths = CellTruths(bp=_truth("bp", X_TRUE.copy()))
    cell = _cell(max_iter=3000)
    hist = [0.5, 0.3, 0.2]
    conv = cell_row(cell, p, truths, _trace(iterations=150, status="converged",
                                            history_errors=hist),
                    context=CTX, seconds_algorithm=0.1)
    final = math.sqrt(0.010425)
    assert conv["err_true_at_100"] == pytest.approx(0.5)
    for b in (300, 1000, 3000):  # stopped early: the iterate would not have moved
        assert conv[f"err_true_at_{b}"] == pytest.approx(final)
    div = cell_row(cell, p, truths, _trace(iterations=150, status="diverged",
                                           history_errors=hist),
                   context=CTX, seconds_algorithm=0.1)
    assert div["err_true_at_100"] == pytest.approx(0.5)
    assert all(math.isnan(div[f"err_true_at_{b}"]) for b in (300, 1000, 3000))


def test_nonfinite_iterate_is_infinitely_wrong_not_silently_nan():
    p = _problem()
    truths = CellTruths(bp=_truth("bp", X_TRUE.copy()))
    row = cell_row(_cell(), p, truths,
                   _trace(x=np.array([np.inf, 0, np.nan]), iterations=40, status="diverged"),
                   context=CTX, seconds_algorithm=0.1)
    assert row["err_x_true"] == math.inf and row["err_own"] == math.inf
    assert math.isnan(row["err_x_lasso"])  # no such reference: NaN, as everywhere
    assert row["residual"] == math.inf and row["solved"] is False
    assert row["found"] is pd.NA and row["status"] == "diverged"


def test_row_without_x_true_or_truth():
    p = Problem(A, A @ X_TRUE, meta={"family": "custom"})
    row = cell_row(_cell(), p, CellTruths(), _trace(first={"x_true": {1e-2: 3}}),
                   context=CTX, seconds_algorithm=0.1)
    assert row["has_x_true"] is False and row["has_x_bp"] is False
    assert math.isnan(row["err_x_true"]) and math.isnan(row["err_own"])
    assert row["true_support"] is pd.NA and row["exact_support"] is pd.NA
    assert math.isnan(row["iters_true_1e-02"]) and math.isnan(row["err_true_at_100"])
    assert row["bp_status"] == NOT_COMPUTED and row["solved"] is False
    assert math.isnan(row["seconds_truth"])
    results_frame([row])


def test_failed_row_keeps_identity_and_truths():
    facts = ProblemFacts(m=2, n=3, is_complex=False, tau_max=1.0, true_support=1)
    truths = CellTruths(bp=_truth("bp", X_TRUE.copy(), seconds=2.0))
    row = failed_row(_cell(alpha=20.0), facts, truths, context=CTX, status="timeout",
                     error="killed at the wall-clock limit of 5 s")
    assert list(row) == list(RESULT_COLUMNS)
    assert (row["tau"], row["status"], row["iterations"]) == (20.0, "timeout", 0)
    assert row["error"] == "killed at the wall-clock limit of 5 s"
    assert row["has_x_bp"] is True and row["bp_status"] == "certified"
    assert row["objective_own_truth"] == pytest.approx(1.0)
    assert math.isnan(row["err_own"]) and math.isnan(row["iters_own_1e-02"])
    assert row["solved"] is False and row["found"] is pd.NA
    assert row["seconds_truth"] == 2.0
    results_frame([row])


def test_history_adds_the_own_truth_column():
    h = cell_history(_cell("lasso"), _trace())
    assert list(h.columns) == ["iteration", "err_x_true", "err_x_bp", "err_x_lasso",
                               "err_x_bpdn", "err_own", "residual", "objective", "support_size"]
    assert h["err_x_bpdn"].isna().all()  # no BPDN reference in the trace
    assert h["err_own"].isna().all()  # a LASSO method's own column is err_x_lasso (NaN here)
    h = cell_history(_cell("bp"), _trace())
    assert list(h["err_own"]) == [0.5, 0.3, 0.2]
    assert h["iteration"].dtype == "int64"


def test_products_and_products_to_eps_by_hand():
    """300 iterations, 750 products: 2.5 per iteration, so eps 1e-2 reached at iteration 5
    costs round(12.5) = 12 products (half to even), 1e-3 at 9 costs round(22.5) = 22."""
    from dataclasses import replace

    p = _problem()
    truths = CellTruths(bp=_truth("bp", X_TRUE.copy()))
    trace = replace(_trace(first={"x_bp": {1e-2: 5, 1e-3: 9}}), products=750)
    row = cell_row(_cell(), p, truths, trace, context=CTX, seconds_algorithm=0.6)
    assert row["products"] == 750
    assert (row["products_own_1e-02"], row["products_own_1e-03"]) == (12.0, 22.0)
    assert math.isnan(row["products_own_1e-04"])
    facts = ProblemFacts(m=2, n=3, is_complex=False, tau_max=1.0, true_support=1)
    failed = failed_row(_cell(), facts, truths, context=CTX, status="failed", error="x")
    assert failed["products"] is pd.NA and math.isnan(failed["products_own_1e-02"])
    results_frame([row, failed])


def test_solved_is_decided_on_both_sides_of_its_threshold():
    """``solved`` is ``err_own_inf < solved_threshold``: at the threshold itself it is not."""
    p = _problem()
    truths = CellTruths(bp=_truth("bp", X_TRUE.copy()))
    x = X_TRUE + np.array([3e-5, 0.0, -1e-5])
    err = cell_row(_cell(), p, truths, _trace(x=x), context=CTX,
                   seconds_algorithm=0.1)["err_own_inf"]
    assert err == pytest.approx(3e-5, rel=1e-9)
    for threshold, solved in ((err, False), (math.nextafter(err, math.inf), True),
                              (math.nextafter(err, 0.0), False)):
        ctx = RowContext(run="r", case="c", solved_threshold=threshold)
        row = cell_row(_cell(), p, truths, _trace(x=x), context=ctx, seconds_algorithm=0.1)
        assert row["solved"] is solved, threshold
        assert row["solved_threshold"] == threshold


def test_a_noisy_cell_is_judged_against_x_bpdn_at_its_sigma():
    from dataclasses import replace

    p = _problem()
    x_bpdn = np.array([0.8, 0.0, 0.0])
    truths = CellTruths(bp=_truth("bp", X_TRUE.copy(), seconds=1.5),
                        bpdn=_truth("bpdn", x_bpdn, seconds=0.25))
    cell = replace(_cell(), beta=0.05, sigma=1.0)
    row = cell_row(cell, p, truths, _trace(), context=CTX, seconds_algorithm=0.6)
    # ||(0.1, 0.02, 0.005)|| / 0.8, by hand
    assert row["err_x_bpdn"] == pytest.approx(math.sqrt(0.01 + 0.0004 + 0.000025) / 0.8,
                                              rel=1e-12)
    assert row["sigma"] == 1.0 and row["has_x_bpdn"] and row["bpdn_status"] == "certified"
    assert row["seconds_truth"] == pytest.approx(1.75)
    assert row["err_own"] == row["err_x_bp"]  # BPDN is nobody's own truth here
    # a noise-free cell: no sigma, no BPDN columns
    clean = cell_row(_cell(), p, CellTruths(bp=truths.bp), _trace(), context=CTX,
                     seconds_algorithm=0.6)
    assert math.isnan(clean["sigma"]) and math.isnan(clean["err_x_bpdn"])
    assert not clean["has_x_bpdn"] and clean["bpdn_status"] == NOT_COMPUTED
    failed = failed_row(cell, ProblemFacts.of(p), truths, context=CTX, status="failed",
                        error="boom")
    assert math.isnan(failed["err_x_bpdn"]) and failed["bpdn_status"] == "certified"
    assert set(row) == set(clean) == set(failed) == set(RESULT_COLUMNS)
