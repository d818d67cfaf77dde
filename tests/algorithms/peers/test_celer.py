"""celer's adapter, written on bh.method: the scaling alpha = tau / m checked on an exact
LASSO minimizer, its claim of convergence, and its products reported as not counted."""

from __future__ import annotations

import pytest

import benchharness as bh


def test_it_reaches_the_planted_minimizer_at_a_tight_gap(lasso_real, rel):
    t = bh.solve(lasso_real, "celer_lasso", tau=lasso_real.meta["lam"], gap_tol=1e-14)
    assert t.status == "converged" and rel(t.x, lasso_real.x_true) < 1e-8
    assert t.info["dual_gap"] <= 1e-12 * float(lasso_real.y @ lasso_real.y)
    # compiled products with no count: not counted, never 0 or a guess
    assert t.products is None and "entries of A" in t.info["products_not_counted"]


def test_a_wrong_scaling_would_show(lasso_real, rel):
    import celer

    lam, m = lasso_real.meta["lam"], lasso_real.m
    wrong = celer.Lasso(alpha=lam / 2, fit_intercept=False, tol=1e-12).fit(
        lasso_real.A, lasso_real.y).coef_
    assert rel(wrong, lasso_real.x_true) > 1e-2
    right = celer.Lasso(alpha=lam / m, fit_intercept=False, tol=1e-12).fit(
        lasso_real.A, lasso_real.y).coef_
    assert rel(right, lasso_real.x_true) < 1e-8


def test_it_stops_at_max_iter_without_claiming(lasso_real):
    t = bh.solve(lasso_real, "celer_lasso", tau=lasso_real.meta["lam"], max_iter=1,
                 gap_tol=1e-15)
    assert t.status == "max_iter" and t.iterations == 1


@pytest.mark.parametrize(("name", "setting"), [
    ("sklearn_lasso", "cd_tol"), ("sklearn_lars", "eps"), ("skglm_lasso", "ws_tol"),
    ("celer_lasso", "gap_tol"), ("spgl1_bp", "opt_tol"), ("spgl1_lasso", "opt_tol"),
    ("pyproximal_admm", "max_iter"), ("pyproximal_fista", "objective_tol")])
def test_every_peer_maps_tol_or_warns_naming_its_setting(name, setting, lasso_real):
    """tol is never silently ignored: a peer that stops by its own rule says which setting
    does the job; one that takes a callback stops at the harness's tol."""
    tau = lasso_real.meta["lam"]
    with pytest.warns(bh.algorithms.ToleranceWarning, match=f"set {setting}"):
        bh.solve(lasso_real, name, tau=tau, tol=1e-12, max_iter=50)
