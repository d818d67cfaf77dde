"""spgl1_bpdn: spgl1's own BPDN, judged against the certified x_bpdn at the sigma it is given;
sigma reaches the method (and only a BPDN method), products through the counter only."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import benchharness as bh
from benchharness.errors import InvalidParameter

TIGHT = dict(bp_tol=1e-12, opt_tol=1e-12, ls_tol=1e-12, dec_tol=1e-12)


def _noisy(complex_: bool) -> tuple[bh.Problem, float]:
    """A small noisy Gaussian problem and sigma = the norm of its own noise draw."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        p = bh.instances.make("gaussian", seed=1, m=40, n=120, k=4, beta=0.05,
                              complex=complex_)
    return p, float(np.linalg.norm(p.y - p.b))


@pytest.mark.parametrize("complex_", [False, True], ids=["real", "complex"])
def test_spgl1_bpdn_reaches_the_certified_bpdn_solution_at_tight_settings(complex_, rel):
    p, sigma = _noisy(complex_)
    truth = bh.truth.bpdn(p, sigma, cache=False)
    assert truth.status == "certified" and np.count_nonzero(truth.x) > 0
    t = bh.solve(p, "spgl1_bpdn", sigma=sigma, max_iter=20000, references={"x_bpdn": truth},
                 **TIGHT)
    assert t.status == "converged" and t.info["sigma"] == sigma
    assert rel(t.x, truth.x) < 1e-6
    # it solved BPDN, not BP: its residual is the bound (x_bp would fit y exactly)
    assert np.linalg.norm(p.y - p.matvec(t.x)) == pytest.approx(sigma, rel=1e-6)
    # the reference is a column of its history, and its first-reached iterations exact
    last = t.history.iloc[-1]
    assert last["err_x_bpdn"] == pytest.approx(rel(t.x, truth.x), rel=1e-9)
    assert t.first_reached["x_bpdn"][1e-6] <= t.iterations


def test_a_wrong_sigma_is_visibly_not_the_truth(rel):
    """sigma^2 for sigma (and the per-entry level sigma / sqrt(m) for the norm): spgl1 solves
    the problem it is given, exactly, and that is far from x_bpdn at the right sigma."""
    p, sigma = _noisy(False)
    truth = bh.truth.bpdn(p, sigma, cache=False)
    for wrong in (sigma ** 2, sigma / np.sqrt(p.m)):
        t = bh.solve(p, "spgl1_bpdn", sigma=wrong, max_iter=20000, **TIGHT)
        assert rel(t.x, bh.truth.bpdn(p, wrong, cache=False).x) < 1e-4  # its own problem
        assert rel(t.x, truth.x) > 1e-2  # not ours


def test_spgl1_bpdn_counts_every_product_it_makes():
    p, sigma = _noisy(True)
    t = bh.solve(p, "spgl1_bpdn", sigma=sigma, max_iter=5000)
    assert t.products == t.info["spgl1_products"] > 0


def test_at_sigma_zero_it_is_basis_pursuit(bp_real, rel):
    t = bh.solve(bp_real, "spgl1_bpdn", sigma=0.0, max_iter=5000, **TIGHT)
    assert rel(t.x, bp_real.x_true) < 1e-8


def test_sigma_goes_to_bpdn_methods_only(bp_real):
    with pytest.raises(InvalidParameter, match="spgl1_bpdn.*give sigma"):
        bh.solve(bp_real, "spgl1_bpdn", alpha=1.0)
    with pytest.raises(InvalidParameter, match="sigma must be a finite number >= 0"):
        bh.solve(bp_real, "spgl1_bpdn", sigma=-1.0)
    with pytest.raises(InvalidParameter, match="'gelma' solves bp, not bpdn"):
        bh.solve(bp_real, "gelma", alpha=2.0, sigma=0.1)
    assert "sigma" not in bh.algorithms.get("spgl1_bpdn").settings  # the harness's, not a setting


# -- bh.method(solves="bpdn") ------------------------------------------------------------------
@bh.method(solves="bpdn")
def projected_subgradient_free(A, y, tau, *, sigma, max_iter, callback):
    """BPDN by spgl1 on the counted A (a box of the public API)."""
    import spgl1

    x, _, _, info = spgl1.spg_bpdn(A.aslinearoperator(), y, sigma, iter_lim=max_iter,
                                   verbosity=0, **TIGHT)
    callback(x)
    return bh.Result(x, iterations=int(info["niters"]), converged=int(info["stat"]) == 1)


def test_a_bpdn_box_is_given_sigma_and_judged_like_the_peer(rel):
    p, sigma = _noisy(False)
    truth = bh.truth.bpdn(p, sigma, cache=False)
    t = bh.solve(p, projected_subgradient_free, sigma=sigma, max_iter=20000,
                 references={"x_bpdn": {1.0: truth}})
    assert rel(t.x, truth.x) < 1e-6 and t.products > 0
    assert "err_x_bpdn@1.0" in t.history.columns and "x_bpdn@1.0" in t.first_reached


def test_bh_method_checks_sigma_against_what_the_box_solves():
    with pytest.raises(InvalidParameter, match="must take the keyword sigma"):
        bh.method(solves="bpdn")(lambda A, y, tau, *, max_iter: y)
    with pytest.raises(InvalidParameter, match="only a box with solves='bpdn'"):
        bh.method(solves="lasso")(lambda A, y, tau, *, sigma, max_iter: y)
