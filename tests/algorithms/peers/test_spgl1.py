"""spgl1's adapters against planted exact answers; products through the counter only."""

from __future__ import annotations

import numpy as np
import pytest

import benchharness as bh
from benchharness.algorithms.peers.spgl1_status import SPGL1_EXITS

TIGHT_BP = dict(bp_tol=1e-12, opt_tol=1e-12, ls_tol=1e-12, dec_tol=1e-12)
TIGHT_LASSO = dict(opt_tol=1e-9)  # root_tol follows opt_tol


@pytest.mark.parametrize("which", ["bp_real", "bp_complex"])
def test_spgl1_bp_reaches_the_certified_bp_solution_at_tight_settings(which, request, rel):
    p = request.getfixturevalue(which)
    t = bh.solve(p, "spgl1_bp", alpha=1.0, max_iter=5000, **TIGHT_BP)
    assert rel(t.x, p.x_true) < 1e-8
    assert t.iterations > 0 and t.first_reached["x_true"][1e-8] == t.iterations


def test_spgl1_bp_counts_every_product_it_makes(bp_real):
    """The counted operator is spgl1's only A: the counter equals spgl1's own count."""
    t = bh.solve(bp_real, "spgl1_bp", alpha=1.0, max_iter=5000)
    assert t.products == t.info["spgl1_products"] > 0


def test_spgl1_bp_counts_on_an_operator_problem():
    p = bh.instances.make("partial_dct", m=32, n=128, k=3, seed=0)
    assert p.is_operator
    t = bh.solve(p, "spgl1_bp", alpha=1.0, max_iter=2000)
    assert t.products == t.info["spgl1_products"] > 0


def test_spgl1_bp_claims_success_at_x_zero_on_the_raw_imaging_matrix(imaging):
    """Its absolute optimality test holds at once on data of small norm (issue 17)."""
    t = bh.solve(imaging, "spgl1_bp", alpha=1.0, max_iter=1000)
    assert t.status == "converged" and t.iterations == 0
    assert not np.any(t.x) and rel_err(t.x, imaging.x_true) == 1.0
    assert "exit 1" in t.message


def rel_err(x, ref):
    return float(np.linalg.norm(x - ref) / np.linalg.norm(ref))


@pytest.mark.parametrize("which,accuracy", [("lasso_real", 1e-8), ("lasso_complex", 1e-6)])
def test_spgl1_lasso_finds_the_radius_of_our_tau(which, accuracy, request, rel):
    p = request.getfixturevalue(which)
    t = bh.solve(p, "spgl1_lasso", tau=p.meta["lam"], max_iter=20000, **TIGHT_LASSO)
    assert rel(t.x, p.x_true) < accuracy
    # the radius it found is the l1 norm of the exact LASSO solution
    assert t.info["radius"] == pytest.approx(np.sum(np.abs(p.x_true)), rel=10 * accuracy)


def test_spgl1_lasso_above_tau_max_is_zero(lasso_real):
    t = bh.solve(lasso_real, "spgl1_lasso", alpha=1.5)
    assert t.status == "converged" and not np.any(t.x) and t.products == 0


def test_exit_codes_are_mapped():
    assert {s for s, _ in SPGL1_EXITS.values()} == {"converged", "max_iter", "failed"}
