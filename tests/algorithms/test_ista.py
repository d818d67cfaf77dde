"""ISTA and FISTA (the LASSO methods) reach the exact LASSO solution, give exactly 0 for
alpha >= 1, reach the planted x of certified_lasso; a too-large step is detected.
FISTA's own properties are in test_fista.py."""

from __future__ import annotations

import numpy as np
import pytest

import benchharness as bh
from benchharness.algorithms import StepSizeWarning, fista, ista

from .conftest import rel

METHODS = {"ista": ista, "fista": fista}


@pytest.mark.parametrize("name", METHODS)
@pytest.mark.parametrize("case", ["gaussian", "certified_complex"])
def test_reaches_the_exact_lasso_solution(name, case, request):
    c = request.getfixturevalue(case)
    p = c.problem
    traces = METHODS[name](p, p.tau(np.asarray(c.alphas)), max_iter=3000, tol=1e-13,
                           references={"x_lasso": c.x_lasso, "x_bp": c.x_bp})
    for j, t in enumerate(traces):
        assert rel(t.x, c.x_lasso[:, j]) <= 1e-6, (name, t.alpha)
        assert t.first_reached["x_lasso"][1e-6] <= t.iterations
        # the LASSO solution is not the BP solution: that would need tau -> 0
        assert rel(t.x, c.x_bp) > 1e-3


@pytest.mark.parametrize("name", METHODS)
@pytest.mark.parametrize("case", ["gaussian", "certified_complex"])
def test_alpha_above_one_gives_exactly_zero(name, case, request):
    p = request.getfixturevalue(case).problem
    stopped = METHODS[name](p, p.tau([1.001, 1.5, 20.0]), max_iter=100, tol=1e-10)
    for t in stopped:
        assert np.all(t.x == 0)
        assert t.status == "converged" and t.iterations == 1
        assert t.history["support_size"].tolist() == [0]
    running = METHODS[name](p, p.tau([1.001, 20.0]), max_iter=100, tol=0)
    for t in running:
        assert np.all(t.x == 0) and t.iterations == 100
        assert (t.history["support_size"] == 0).all()


@pytest.mark.parametrize("name", METHODS)
@pytest.mark.parametrize("case", ["gaussian", "certified_complex"])
def test_alpha_one_gives_zero_up_to_round_off(name, case, request):
    """tau = ||A^* y||_inf itself: the boundary, where an entry may survive by an ulp."""
    p = request.getfixturevalue(case).problem
    (t,) = METHODS[name](p, p.tau([1.0]), max_iter=100, tol=0)
    assert np.max(np.abs(t.x)) <= 1e-14 * np.max(np.abs(p.x_true))


@pytest.mark.parametrize("name", METHODS)
@pytest.mark.parametrize("complex_", [False, True])
def test_certified_lasso_planted_x_is_reached(name, complex_):
    """y = A x + lam w makes x the unique LASSO minimizer at tau = lam (no solver needed)."""
    p = bh.instances.make("certified_lasso", seed=0, m=60, n=200, k=6, lam=0.05,
                          complex=complex_)
    (t,) = METHODS[name](p, [p.meta["lam"]], max_iter=3000, tol=1e-13)
    assert rel(t.x, p.x_true) <= 1e-6
    assert t.first_reached["x_true"][1e-6] <= t.iterations
    assert t.alpha == pytest.approx(p.meta["alpha"])


@pytest.mark.parametrize("name", METHODS)
def test_too_large_a_step_is_detected_and_not_propagated(name, gaussian):
    p = gaussian.problem
    L = p.norm**2
    with pytest.warns(StepSizeWarning, match="not guaranteed"):
        small, large = METHODS[name](p, p.tau([0.1, 2.0]), max_iter=500, tol=0, step=3.0 / L)
    assert small.status == "diverged"
    assert small.iterations < 30
    assert np.all(np.isfinite(small.x))
    assert "diverged at iteration" in small.message
    # the other column of the batch is unaffected: 0 is its fixed point for any step
    assert large.status == "max_iter" and np.all(large.x == 0)


def test_default_step_is_one_over_L(gaussian):
    p = gaussian.problem
    for fn in (ista, fista):
        (t,) = fn(p, p.tau([0.5]), max_iter=2, tol=0)
        assert t.info["step"] == pytest.approx(1 / p.norm**2)
        assert t.info["L"] == pytest.approx(p.norm**2)
