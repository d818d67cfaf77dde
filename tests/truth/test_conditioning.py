"""Scaling and row compression: equivalent problems, correct maps back, recorded facts."""

from __future__ import annotations

import numpy as np
import pytest

import benchharness as bh
from benchharness.linalg import range_residuals
from benchharness.truth.conditioning import condition
from benchharness.truth.refine import refine_lasso

from .conftest import TOL, rel


def _rank_deficient(m=12, n=40, r=7, complex_=False, seed=0):
    """A with singular values 1, ..., 1e-3 (r of them) and then 1e-12: numerical rank r."""
    rng = np.random.default_rng(seed)

    def orth(a, b):
        g = rng.standard_normal((a, b)) + (1j * rng.standard_normal((a, b)) if complex_ else 0)
        return np.linalg.qr(g)[0]

    U, V = orth(m, m), orth(n, m)
    s = np.r_[np.logspace(0, -3, r), np.full(m - r, 1e-12)]
    return (U * s) @ V.conj().T, U, s


@pytest.mark.parametrize("complex_", [False, True])
def test_scaled_data_has_unit_norms_and_maps_back(complex_):
    p = bh.instances.make("certified", seed=0, m=20, n=60, k=3, complex=complex_)
    A, y = 3e-5 * p.A, 3e-5 * p.y
    c = condition(A, y, compress=True)
    assert np.linalg.norm(c.A, 2) == pytest.approx(1.0, rel=1e-12)
    assert np.linalg.norm(c.y) == pytest.approx(1.0, rel=1e-12)
    assert not c.compressed and c.basis is None
    # x' = x / c solves the conditioned constraints, and x_out undoes it
    xs = p.x_true / c.x_scale
    assert np.linalg.norm(c.A @ xs - c.y) <= 1e-13
    assert rel(c.x_out(xs), p.x_true) <= 1e-15
    # the planted dual maps onto a dual of the conditioned problem and back
    w = np.asarray(p.meta["certificate_w"]) / 3e-5  # the certificate of (A, y)
    ws = w * c.sigma1  # w' with A'^* w' = A^* w
    assert np.abs(c.A.conj().T @ ws - A.conj().T @ w).max() <= 1e-12
    assert rel(c.w_out(ws), w) <= 1e-14


@pytest.mark.parametrize("complex_", [False, True])
def test_lasso_tau_maps_to_the_same_minimizer(complex_):
    p = bh.instances.make("certified_lasso", seed=1, m=20, n=60, k=3, lam=0.2,
                          complex=complex_)
    c = condition(p.A, p.y, compress=True)
    S = np.asarray(p.meta["support"])
    xs = refine_lasso(c.A, c.y, c.tau_in(p.meta["lam"]), S, p.x_true)
    assert xs is not None and rel(c.x_out(xs), p.x_true) <= TOL["planted"]


@pytest.mark.parametrize("complex_", [False, True])
def test_rank_deficient_rows_are_compressed_to_the_numerical_range(complex_):
    A, U, s = _rank_deficient(complex_=complex_)
    x = np.zeros(A.shape[1], dtype=A.dtype)
    x[[3, 17]] = 1.0
    y = A @ x
    c = condition(A, y, compress=True, svd=(U, s))
    assert c.rank == 7 and c.compressed and c.A.shape == (7, A.shape[1])
    assert c.range_residual <= 1e-10
    info = c.info()
    assert info["compressed_rows"] == 7 and info["rows"] == 12 and info["compressed"] is True
    # the compressed system is the same constraint set (on the numerical range)
    assert np.linalg.norm(c.A @ (x / c.x_scale) - c.y) <= 1e-10


def test_range_residuals_split_exact_and_numerical_range():
    A, U, s = _rank_deficient()
    rng = np.random.default_rng(1)
    inside = U[:, :7] @ rng.standard_normal(7)
    tail = U[:, 9]  # a direction of singular value 1e-12: in the exact range, not the numerical
    outside = 1e-3 * tail + inside
    assert range_residuals(U, s, inside, A.shape[1]) == pytest.approx((0.0, 0.0), abs=1e-13)
    exact, numerical = range_residuals(U, s, outside, A.shape[1])
    assert exact <= 1e-13  # 1e-12 is above max(m, n) eps s_1 = 9e-15
    assert numerical == pytest.approx(1e-3 / np.linalg.norm(outside), rel=1e-9)
