"""GeLMA reaches the exact BP solution for every tau (the paper's central claim), and its
trace says so honestly: stopping rule, operator input, recorded facts."""

from __future__ import annotations

import math

import numpy as np
import pytest

import benchharness as bh
from benchharness.algorithms import gelma

from .conftest import rel

ALPHAS = (0.5, 2.0, 20.0, 200.0)

#: Iteration bounds, about 1.5x what the slowest alpha (200) needs to meet the practical
#: stop tol = 1e-10 at the default step (measured: gaussian 1332, certified complex 13317,
#: imaging 22162 iterations; the errors to x_bp were then 1e-8, 7e-8 and 9e-8).
BUDGET = {"gaussian": 2000, "certified_complex": 20000, "imaging": 33000}


def _check_exact_bp(case, budget: int) -> None:
    p = case.problem
    traces = gelma(p, p.tau(np.asarray(ALPHAS)), max_iter=budget, tol=1e-10,
                   references={"x_bp": case.x_bp})
    for a, t in zip(ALPHAS, traces, strict=True):
        assert t.status == "converged", (a, t.status, t.iterations)
        assert rel(t.x, case.x_bp) <= 1e-6, a
        assert t.first_reached["x_bp"][1e-6] <= t.iterations
        assert t.alpha == pytest.approx(a)


def test_exact_bp_for_every_alpha_on_gaussian(gaussian):
    _check_exact_bp(gaussian, BUDGET["gaussian"])


@pytest.mark.slow
def test_exact_bp_for_every_alpha_on_certified_complex(certified_complex):
    _check_exact_bp(certified_complex, BUDGET["certified_complex"])


@pytest.mark.slow
def test_exact_bp_for_every_alpha_on_the_papers_imaging_instance(imaging):
    assert imaging.problem.norm < 1e-4  # the raw physical scaling, not normalized
    _check_exact_bp(imaging, BUDGET["imaging"])


def test_x_is_zero_until_z_has_accumulated_and_the_stop_waits(gaussian):
    """alpha >= 1: x_{k+1} = 0 while (k dt + 1) <= alpha, i.e. x_1..x_39 = 0 for alpha =
    20.3 and dt = 0.5; a stop on the change of x alone would end at iteration 1."""
    p = gaussian.problem
    (t,) = gelma(p, p.tau([20.3]), max_iter=3000, tol=1e-9, references={"x_bp": gaussian.x_bp},
                 dt=0.5)
    zero_until = math.floor((20.3 - 1) / 0.5) + 1
    h = t.history.set_index("iteration")
    assert (h.loc[1:zero_until, "support_size"] == 0).all()
    assert h.loc[zero_until + 1, "support_size"] > 0
    assert t.status == "converged"
    assert t.iterations > 2 * zero_until
    assert rel(t.x, gaussian.x_bp) <= 1e-6


def test_practical_stop_off_runs_to_max_iter(gaussian):
    p = gaussian.problem
    traces = gelma(p, p.tau([0.5, 20.0]), max_iter=700, tol=0)
    assert [t.status for t in traces] == ["max_iter", "max_iter"]
    assert [t.iterations for t in traces] == [700, 700]


def test_trace_records_the_step_and_the_scaling(gaussian):
    p = gaussian.problem
    (t,) = gelma(p, p.tau([2.0]), max_iter=5, tol=0, step_rule="whole_matrix")
    assert t.info["step_rule"] == "whole_matrix"
    c = t.info["scale"]
    assert t.info["dt"] == 0.5
    assert t.info["scaled_norm"] == pytest.approx(c * p.norm)
    assert t.info["stability"] == pytest.approx(0.9)
    assert t.info["primal_step"] == pytest.approx(c * c * 0.5)
    assert t.info["tau_scaled"] == pytest.approx(c * c * t.tau)
    assert t.tau == pytest.approx(2.0 * p.tau_max)
    assert t.alpha == pytest.approx(2.0)


def test_history_objective_is_the_l1_norm_and_residual_is_relative(certified_complex):
    p = certified_complex.problem
    (t,) = gelma(p, p.tau([2.0]), max_iter=60, tol=0)
    last = t.history.iloc[-1]
    assert last["iteration"] == 60
    assert last["objective"] == pytest.approx(np.sum(np.abs(t.x)), rel=1e-12)
    assert last["residual"] == pytest.approx(
        np.linalg.norm(p.A @ t.x - p.y) / np.linalg.norm(p.y), rel=1e-9)
    assert last["support_size"] == np.count_nonzero(t.x)


def test_linear_operator_gives_the_dense_iterates_and_the_bp_solution():
    with np.errstate(all="ignore"):
        op = bh.instances.make("partial_dct", seed=0, m=64, n=256, k=5)
    dense = bh.Problem(op.dense(), op.y, x_true=op.x_true)
    assert op.is_operator and not dense.is_operator
    taus = op.tau([0.5, 20.0])
    a = gelma(op, taus, max_iter=1500, tol=0)
    b = gelma(dense, taus, max_iter=1500, tol=0)
    for ta, tb in zip(a, b, strict=True):
        np.testing.assert_allclose(ta.x, tb.x, rtol=0, atol=1e-10)
        assert rel(ta.x, op.x_true) <= 1e-6  # 5-sparse in 64 DCT rows: x_true is x_bp
