"""scikit-learn's adapters: the scaling alpha = tau / m checked on an exact LASSO minimizer."""

from __future__ import annotations

import numpy as np
import pytest

import benchharness as bh
from benchharness.algorithms.peers import sklearn_alpha


def test_alpha_is_tau_over_m():
    assert sklearn_alpha(3.0, 60) == 3.0 / 60


def test_lars_solves_our_lasso_at_our_tau_to_round_off(lasso_real, rel):
    """x_true is the unique minimizer at tau = lam (certified_lasso): LassoLars at
    alpha = lam / m returns it, so the conversion is exact."""
    t = bh.solve(lasso_real, "sklearn_lars", tau=lasso_real.meta["lam"])
    assert t.status == "converged" and rel(t.x, lasso_real.x_true) < 1e-10
    assert t.products == 2 * t.iterations


def test_a_wrong_scaling_would_show(lasso_real, rel):
    """The check can fail: alpha = tau (without / m) is far from the minimizer."""
    from sklearn.linear_model import LassoLars

    A, y, lam = lasso_real.A, lasso_real.y, lasso_real.meta["lam"]
    wrong = LassoLars(alpha=lam / 2, fit_intercept=False).fit(A, y).coef_
    assert rel(wrong, lasso_real.x_true) > 1e-2


def test_coordinate_descent_reaches_it_at_a_tight_tolerance(lasso_real, rel):
    t = bh.solve(lasso_real, "sklearn_lasso", tau=lasso_real.meta["lam"], max_iter=10000,
                 cd_tol=1e-14)
    assert t.status == "converged" and rel(t.x, lasso_real.x_true) < 1e-8
    assert t.products == 2 * t.iterations and t.info["dual_gap"] <= 1e-12


def test_coordinate_descent_stops_at_max_iter(lasso_real):
    t = bh.solve(lasso_real, "sklearn_lasso", tau=lasso_real.meta["lam"], max_iter=2,
                 cd_tol=1e-14)
    assert t.status == "max_iter" and t.iterations == 2


@pytest.mark.parametrize("name", ["sklearn_lasso", "sklearn_lars"])
def test_batched_taus_are_separate_fits(name, lasso_real):
    taus = lasso_real.tau(np.array([0.1, 0.3]))
    both = bh.solve(lasso_real, name, tau=list(taus), cd_tol=1e-12) if name == "sklearn_lasso" \
        else bh.solve(lasso_real, name, tau=list(taus))
    for tau, t in zip(taus, both, strict=True):
        one = bh.solve(lasso_real, name, tau=float(tau), **(
            {"cd_tol": 1e-12} if name == "sklearn_lasso" else {}))
        np.testing.assert_allclose(t.x, one.x, rtol=0, atol=1e-12)
