"""ADMM on the dual of BP: x_bp for every tau, on dense (exact dual step) and operator
(linearized, exact when A A^* = I) problems; BP duality at the limit."""

from __future__ import annotations

import numpy as np
import pytest

import benchharness as bh
from benchharness.errors import InvalidParameter


def rel(x, ref):
    return float(np.linalg.norm(x - ref) / np.linalg.norm(ref))


@pytest.mark.parametrize("complex_", [False, True])
@pytest.mark.parametrize("dual_step", ["exact", "linearized"])
def test_reaches_the_certified_bp_solution_for_every_tau(complex_, dual_step):
    p = bh.instances.make("certified", seed=0, m=60, n=200, k=6, complex=complex_)
    ts = bh.solve(p, "admm_bp", alpha=[0.5, 2, 20], max_iter=5000, tol=1e-13,
                  dual_step=dual_step)
    for t in ts:
        assert t.status == "converged" and rel(t.x, p.x_true) < 1e-8


def test_its_dual_certifies_the_bp_value():
    """At the limit z is a BP dual point: Re(y^* z) / ||A^* z||_inf = ||x_bp||_1."""
    p = bh.instances.make("certified", seed=0, m=60, n=200, k=6)
    t = bh.solve(p, "admm_bp", alpha=2, max_iter=5000, tol=1e-13)
    bound = bh.truth.lower_bound(p.A, p.y, t.dual)
    assert bound == pytest.approx(np.sum(np.abs(p.x_true)), rel=1e-9)


def test_operator_problem_with_orthonormal_rows():
    p = bh.instances.make("partial_dct", m=64, n=256, k=5, seed=0)
    x_bp = bh.truth.basis_pursuit(p).x
    t = bh.solve(p, "admm_bp", alpha=2, max_iter=5000, tol=1e-13)
    assert t.info["dual_step"] == "linearized" and rel(t.x, x_bp) < 1e-8


def test_products_three_per_iteration_plus_the_gram():
    p = bh.instances.make("certified", seed=0, m=30, n=90, k=3)
    t = bh.solve(p, "admm_bp", alpha=2, max_iter=50, tol=0)
    assert t.products == 3 * 50 + 2 * p.m
    op = bh.instances.make("partial_dct", m=32, n=128, k=3, seed=0)
    t = bh.solve(op, "admm_bp", alpha=2, max_iter=50, tol=0)
    assert t.products == 3 * 50


@pytest.mark.parametrize("settings", [dict(beta=0), dict(gamma=1.7), dict(gamma=-1),
                                      dict(dual_step="newton")])
def test_bad_settings_are_refused(settings):
    p = bh.instances.make("certified", seed=0, m=30, n=90, k=3)
    with pytest.raises(InvalidParameter):
        bh.solve(p, "admm_bp", alpha=2, **settings)
