"""The seed paper's section 3 claims, solved again on our array-imaging model (docs/moscoso2012.md).

Settings: the paper's geometry (100 transducers, L = 120, 41 x 41 grid) at h = 1 wavelength,
raw (unnormalized) columns, GeLMA's default step (the support rule,
benchharness.algorithms.support_step). The numbers asserted are the ones measured there;
where the paper's claim fails, the test asserts what is true.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import benchharness as bh

from ..tolerances import TOL, rel

PAPER_BUDGET = 300


def _problem(preset: str, **params):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the recorded rank-deficiency warning
        return bh.instances.make("array_imaging", seed=0, beta=0.0, preset=preset, **params)


def _support(x, x_true, threshold: float = 0.1) -> tuple[int, int]:
    """(missed, ghosts) at threshold * max x_true."""
    on = np.abs(x) > threshold * np.max(np.abs(x_true))
    true = x_true != 0
    return int(np.sum(true & ~on)), int(np.sum(on & ~true))


@pytest.fixture(scope="module")
def four():
    return _problem("fig1_four")


@pytest.fixture(scope="module")
def fig3_traces(four):
    """GeLMA alpha = 2, 5, 10, 20 (Fig. 3) and 100, 200 (Fig. 4) on Fig. 3's setting,
    2300 iterations, no practical stop: one batched call."""
    traces = bh.solve(four, "gelma", alpha=[2, 5, 10, 20, 100, 200], max_iter=2300, tol=0,
                      references={"x_bp": four.x_true})
    return {t.alpha: t for t in traces}


# -- Figs. 1-2: the planted configuration is the exact BP solution, and GeLMA gets there ----
# iterations GeLMA alpha = 20 needs to reach 1e-6 of x_bp (measured 411, 3312, 1026), with
# a margin of about 25 %
ITERS_TO_1E6 = {"fig1_three": 520, "fig1_six": 4200, "fig1_four": 1300}
# relative error at the paper's 300 iterations (measured 2.7e-5, 0.22, 6.1e-3)
AT_300 = {"fig1_three": (0, 1e-4), "fig1_six": (0.1, 0.5), "fig1_four": (0, 1e-2)}


@pytest.mark.parametrize("preset", [
    pytest.param("fig1_three", marks=pytest.mark.slow),
    pytest.param("fig1_six", marks=pytest.mark.slow),
    pytest.param("fig1_four", marks=pytest.mark.slow),
])
def test_planted_configuration_is_the_certified_bp_solution(preset):
    p = _problem(preset)
    t = bh.truth.basis_pursuit(p)
    assert t.status == "certified"
    assert rel(t.x, p.x_true) <= TOL["planted"]


def _check_alpha20(p, tr, budget, preset):
    reached = tr.first_reached["x_bp"]
    # exact recovery to 1e-6 within the stated budget, support and reflectivities
    assert reached[1e-6] <= budget
    assert rel(tr.x, p.x_true) <= 1e-6
    assert _support(tr.x, p.x_true) == (0, 0)
    # at the paper's 300 iterations: three and four scatterers are there (the paper's
    # claim holds), six are still 20 % away
    hist = tr.history
    at300 = float(hist.loc[hist["iteration"] <= PAPER_BUDGET, "err_x_bp"].iloc[-1])
    low, high = AT_300[preset]
    assert low < at300 <= high


@pytest.mark.parametrize("preset", [
    "fig1_three",
    pytest.param("fig1_six", marks=pytest.mark.slow),
])
def test_gelma_alpha20_recovers_support_and_reflectivities(preset):
    p = _problem(preset)
    budget = ITERS_TO_1E6[preset]
    (tr,) = bh.solve(p, "gelma", alpha=[20], max_iter=budget, tol=0,
                     references={"x_bp": p.x_true})
    _check_alpha20(p, tr, budget, preset)


def test_gelma_alpha20_recovers_fig1_four(four, fig3_traces):
    _check_alpha20(four, fig3_traces[20.0], ITERS_TO_1E6["fig1_four"], "fig1_four")


# -- Fig. 3 (left): "the larger tau, the faster" does not hold at the default step ----------
def test_smaller_alpha_is_faster_at_the_default_step(fig3_traces):
    it = {a: fig3_traces[a].first_reached["x_bp"][1e-6] for a in (2.0, 5.0, 10.0, 20.0)}
    # the paper: "the larger the value of tau, the faster the convergence" (2 < 5 < 10 < 20).
    # Each alpha at the support rule's step (dt by alpha), the order is the reverse
    # (measured 177, 269, 532, 1026): the multiplier must travel ~alpha / dt.
    assert it[2.0] < it[5.0] < it[10.0] < it[20.0]
    # every alpha reaches the exact solution ("for all the values of tau")
    for a in (2.0, 5.0, 10.0, 20.0):
        assert fig3_traces[a].first_reached["x_bp"][1e-6] <= 2300


def test_very_large_alpha_is_much_slower(fig3_traces):
    """alpha = 100 reaches 1e-2 only after 1000 iterations (measured 1321) and alpha = 200
    not within 2300."""
    assert fig3_traces[100.0].first_reached["x_bp"][1e-2] > 1000
    assert 1e-2 not in fig3_traces[200.0].first_reached.get("x_bp", {})


# -- Fig. 3 (right): FISTA at alpha = 0.01 -----------------------------------------------
def test_fista_is_far_from_bp_where_gelma_has_converged(four, fig3_traces):
    budget = fig3_traces[20.0].first_reached["x_bp"][1e-6]
    (f,) = bh.solve(four, "fista", alpha=[0.01], max_iter=budget, tol=0,
                    references={"x_bp": four.x_true})
    assert f.status in ("max_iter", "converged")
    assert rel(f.x, four.x_true) > 1e-2  # measurably away from the exact BP solution


def test_ista_fista_give_zero_for_alpha_at_least_one(four):
    """The paper: for tau >= ||A^T b||_inf ISTA/FISTA converge to rho = 0."""
    for name in ("ista", "fista"):
        (t,) = bh.solve(four, name, alpha=[2.0], max_iter=50, tol=0)
        assert np.all(t.x == 0)


@pytest.mark.slow
def test_fista_converges_to_its_own_lasso_truth(four):
    tau = float(four.tau([0.01])[0])
    lasso = bh.truth.lasso(four, [tau])[0]
    assert lasso.status == "certified"
    # the LASSO solution itself is not the BP solution: tau -> 0 would be needed
    assert rel(lasso.x, four.x_true) > 1e-2
    (f,) = bh.solve(four, "fista", alpha=[0.01], max_iter=3000, tol=0,
                    references={"x_bp": four.x_true, "x_lasso": lasso.x})
    # FISTA heads for its own truth, slowly (measured after 3000 iterations: 6.0e-3 to
    # x_lasso, 5.4e-2 to x_bp; its history oscillates, see docs/moscoso2012.md)
    assert rel(f.x, lasso.x) <= 1e-2
    assert rel(f.x, lasso.x) < 0.2 * rel(f.x, four.x_true)


# -- the case: FISTA alpha = 0.01 (Fig. 3, right) only where its LASSO truth is wanted --------
def test_case_runs_fista_on_the_noiseless_configurations_only():
    from pathlib import Path

    from benchharness.case import load_case

    case = load_case(Path(__file__).parents[2] / "cases" / "moscoso2012.toml")
    fista = [c for c in case.cells() if c.algorithm.function == "fista"]
    assert sorted(c.instance.resolved["preset"] for c in fista) == \
        ["fig1_four", "fig1_six", "fig1_three"]
    assert {(c.beta, c.alpha, c.algorithm.max_iter, c.instance.resolved["h"],
             c.instance.resolved["normalize"]) for c in fista} == {(0.0, 0.01, 3000, 1.0, False)}
    # every other cell is GeLMA, on all 3 + 30 + 2 problems, at 6 alphas and 3 budgets, and
    # the whole-matrix step's 6 alphas on the 3 + 2 noiseless problems
    rest = [c for c in case.cells() if c.algorithm.function != "fista"]
    assert {c.algorithm.function for c in rest} == {"gelma"}
    whole = [c for c in rest if c.algorithm.settings.get("step_rule") == "whole_matrix"]
    assert len(rest) - len(whole) == (3 + 30 + 2) * 6 * 3
    assert len(whole) == (3 + 2) * 6 and {c.beta for c in whole} == {0.0}
