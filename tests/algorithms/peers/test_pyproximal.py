"""pyproximal's adapters on pylops operators: exact answers, every iterate recorded, every
product counted."""

from __future__ import annotations

import pytest

import benchharness as bh


@pytest.mark.parametrize("which", ["lasso_real", "lasso_complex"])
def test_fista_reaches_the_lasso_minimizer(which, request, rel):
    p = request.getfixturevalue(which)
    t = bh.solve(p, "pyproximal_fista", tau=p.meta["lam"], max_iter=3000)
    assert rel(t.x, p.x_true) < 1e-7
    # its callback hands over every iterate: first_reached is exact, as for the built-ins
    assert t.first_reached["x_true"][1e-6] < t.iterations == 3000
    assert len(t.history) == 3000


def test_fista_products_are_two_per_iteration_through_the_operator(lasso_real):
    t = bh.solve(lasso_real, "pyproximal_fista", tau=lasso_real.meta["lam"], max_iter=100)
    # L2(Op, b) forms A^* b once and A^* A x_0 once at set-up: 2 more
    assert t.products == 2 * 100 + 2


def test_fista_objective_tol_stops_it(lasso_real):
    t = bh.solve(lasso_real, "pyproximal_fista", tau=lasso_real.meta["lam"], max_iter=5000,
                 objective_tol=1e-14)
    assert t.status == "converged" and t.iterations < 5000


@pytest.mark.parametrize("which", ["bp_real", "bp_complex"])
@pytest.mark.parametrize("alpha", [0.5, 20])
def test_admm_reaches_the_certified_bp_solution(which, alpha, request, rel):
    p = request.getfixturevalue(which)
    t = bh.solve(p, "pyproximal_admm", alpha=alpha, max_iter=3000)
    assert rel(t.x, p.x_true) < 1e-9
    assert t.products == 2 * 3000 + 2
