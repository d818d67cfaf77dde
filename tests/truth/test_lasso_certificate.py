"""truth.lasso_certificate: KKT, duality gap and uniqueness of a LASSO solution."""

from __future__ import annotations

import numpy as np
import pytest

import benchharness as bh
from benchharness.truth import lasso_certificate


def test_uniqueness_is_decided_only_for_a_passing_certificate(monkeypatch):
    """A failed candidate (here x = 0 far below tau_max) has a large near-tight set E;
    forming A_E for it cost 37 s and 6 GB at m = 10^5. Its uniqueness is never asked."""
    p = bh.instances.make("certified_lasso", seed=0, m=40, n=120, k=4, lam=0.05)
    tau = p.meta["lam"]

    def refuse(*_):
        raise AssertionError("uniqueness decided for a failed certificate")

    with monkeypatch.context() as mp:
        mp.setattr(lasso_certificate, "injective_on_phases", refuse)
        cert = lasso_certificate.check_lasso(p.A, p.y, np.zeros(p.n), tau, tol=1e-9)
    assert not cert.passed and not cert.unique and not cert.certified
    # the planted minimizer passes, and its uniqueness is decided (true)
    cert = lasso_certificate.check_lasso(p.A, p.y, p.x_true, tau, tol=1e-9)
    assert cert.passed and cert.unique and cert.certified
    with monkeypatch.context() as mp:
        mp.setattr(lasso_certificate, "injective_on_phases", refuse)
        with pytest.raises(AssertionError, match="uniqueness decided"):
            lasso_certificate.check_lasso(p.A, p.y, p.x_true, tau, tol=1e-9)


# -- uniqueness: both sides of the near-tight line -------------------------------------------
def _with_a_copy_of_a_support_column(complex_=False):
    """The planted LASSO minimizer on ``[A, a_j]`` (a_j a column of its support): the
    copy has ``|g| = tau`` exactly, so mass moved between a_j and its copy is another
    minimizer and the minimizer is not unique."""
    p = bh.instances.make("certified_lasso", seed=3, m=30, n=80, k=4, lam=0.05,
                          complex=complex_)
    j = int(np.flatnonzero(p.x_true)[0])
    A = np.hstack([p.A, p.A[:, [j]]])
    x = np.append(p.x_true, 0.0)
    return A, p.y, x, p.meta["lam"], j


@pytest.mark.parametrize("complex_", [False, True])
def test_a_minimizer_with_a_duplicated_column_is_optimal_but_not_unique(complex_):
    A, y, x, tau, j = _with_a_copy_of_a_support_column(complex_)
    cert = lasso_certificate.check_lasso(A, y, x, tau, tol=1e-9)
    assert cert.passed and not cert.unique and not cert.certified
    # the other minimizer, written by hand: half of x_j moved onto the copy
    other = x.copy()
    other[j], other[-1] = x[j] / 2, x[j] / 2
    assert lasso_certificate.lasso_objective(A, y, other, tau) == pytest.approx(
        lasso_certificate.lasso_objective(A, y, x, tau), rel=1e-12)
    assert lasso_certificate.check_lasso(A, y, other, tau, tol=1e-9).passed
    # without the copy the same x is the unique minimizer
    cert = lasso_certificate.check_lasso(A[:, :-1], y, x[:-1], tau, tol=1e-9)
    assert cert.passed and cert.unique


def test_an_off_support_column_just_below_tau_leaves_the_minimizer_unique():
    """The other side of the line: a column whose |g| is 1e-6 below tau is not in E."""
    A, y, x, tau, j = _with_a_copy_of_a_support_column()
    g = A[:, :-1].T @ (y - A[:, :-1] @ x[:-1])
    # a new column a with a^T r = (1 - 1e-6) tau: not tight, so still unique
    r = y - A[:, :-1] @ x[:-1]
    a = r / np.vdot(r, r).real * (1 - 1e-6) * abs(g[j])
    B = np.hstack([A[:, :-1], a[:, None]])
    cert = lasso_certificate.check_lasso(B, y, x, tau, tol=1e-9)
    assert cert.off_support_max == pytest.approx(1 - 1e-6, abs=1e-12)
    assert cert.passed and cert.unique


# -- the KKT residual: both halves -----------------------------------------------------------
# A = [[1, 0, 2], [0, 1, 0]], y = (3, 0), tau = 1, x = (2, 0, 0): r = (1, 0), g = A^T r = (1, 0, 2).
# On the support g_0 = tau sign(x_0) holds exactly; off it |g_2| = 2 = 2 tau: residual 1.
_A = np.array([[1.0, 0.0, 2.0], [0.0, 1.0, 0.0]])
_Y = np.array([3.0, 0.0])


def test_kkt_residual_of_an_x_that_violates_only_off_its_support():
    cert = lasso_certificate.check_lasso(_A, _Y, np.array([2.0, 0.0, 0.0]), 1.0)
    assert cert.kkt_residual == 1.0 and cert.off_support_max == 2.0
    assert not cert.passed


def test_kkt_residual_of_an_x_that_violates_only_on_its_support():
    # x = (1.5, 0, 0): r = (1.5, 0), g = (1.5, 0, 3): on-support 0.5, off-support 3 - 1 = 2
    cert = lasso_certificate.check_lasso(_A, _Y, np.array([1.5, 0.0, 0.0]), 1.0)
    assert cert.kkt_residual == 2.0
    # with a_2 = (0.5, 0) the off-support |g_2| = 0.75 < tau: only the on-support 0.5 is left
    A = np.array([[1.0, 0.0, 0.5], [0.0, 1.0, 0.0]])
    cert = lasso_certificate.check_lasso(A, _Y, np.array([1.5, 0.0, 0.0]), 1.0)
    assert cert.kkt_residual == 0.5


def test_kkt_residual_of_zero_is_the_excess_of_the_largest_correlation():
    """x = 0 has no support: the residual is all off-support, ``||A^T y||_inf / tau - 1``."""
    p = bh.instances.make("certified_lasso", seed=0, m=40, n=120, k=4, lam=0.05)
    tau = p.meta["lam"]
    cert = lasso_certificate.check_lasso(p.A, p.y, np.zeros(p.n), tau)
    expected = float(np.max(np.abs(p.A.T @ p.y))) / tau - 1.0
    assert expected > 1.0
    assert cert.kkt_residual == pytest.approx(expected, rel=1e-12)
    # at tau = ||A^T y||_inf the same x = 0 is the minimizer: residual 0 (the line itself)
    tau_max = float(np.max(np.abs(p.A.T @ p.y)))
    cert = lasso_certificate.check_lasso(p.A, p.y, np.zeros(p.n), tau_max)
    assert cert.kkt_residual == 0.0 and cert.passed
