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


def test_objective_and_gap_by_hand():
    """x = (2, 0, 0), tau = 1 on the data above: A x - y = (-1, 0), so P = 2 + 1/2 = 2.5;
    g = A^T r = (1, 0, 2) exceeds tau, so w = r / 2 = (0.5, 0) and D = 1.5 - 0.125 = 1.375."""
    x = np.array([2.0, 0.0, 0.0])
    assert lasso_certificate.lasso_objective(_A, _Y, x, 1.0) == 2.5
    assert lasso_certificate.lasso_duality_gap(_A, _Y, x, 1.0) == pytest.approx(
        (2.5 - 1.375) / 2.5, rel=1e-15)
    # at tau >= ||A^T y||_inf = 6 the residual y itself is dual feasible: x = 0 has gap 0
    for tau in (6.0, 7.0):
        assert lasso_certificate.lasso_duality_gap(_A, _Y, np.zeros(3), tau) == 0.0


def test_the_residual_is_relative_to_tau():
    # tau = 0.5, a_2 = (0.5, 0), x = (1.5, 0, 0): g = (1.5, 0, 0.75); on the support
    # |1.5 - 0.5| / 0.5 = 2, off it 0.75 / 0.5 - 1 = 0.5
    A = np.array([[1.0, 0.0, 0.5], [0.0, 1.0, 0.0]])
    cert = lasso_certificate.check_lasso(A, _Y, np.array([1.5, 0.0, 0.0]), 0.5)
    assert cert.kkt_residual == 2.0 and cert.off_support_max == 1.5


def test_a_support_may_hold_zeros_and_may_be_every_column():
    x = np.array([2.0, 0.0, 0.0])
    # S = {0, 1} with x_1 = 0: its subgradient may be anything in [-tau, tau] (here g_1 = 0)
    cert = lasso_certificate.check_lasso(_A, _Y, x, 1.0, support=np.array([0, 1]))
    assert cert.kkt_residual == 1.0 and cert.off_support_max == 2.0
    cert = lasso_certificate.check_lasso(_A, _Y, x, 1.0, support=np.array([0, 1, 2]))
    assert cert.off_support_max == 0.0 and cert.kkt_residual == 2.0  # |g_2 - 0| / tau


def test_passing_needs_both_the_kkt_and_the_gap():
    """x = 0 just below tau_max = ||A^T y||_inf: KKT residual d = 1e-4, gap about d^2."""
    cert = lasso_certificate.check_lasso(*_zero_below_tau_max(), tol=1e-6)
    assert cert.kkt_residual == pytest.approx(1e-4, rel=1e-9)
    assert cert.duality_gap == pytest.approx((1e-4 / (1 + 1e-4)) ** 2, rel=1e-6)
    assert not cert.passed


def _zero_below_tau_max():
    p = bh.instances.make("gaussian", seed=0, m=20, n=50, k=3)
    return p.A, p.y, np.zeros(p.n), float(np.max(np.abs(p.A.T @ p.y))) / (1 + 1e-4)


def _planted():
    p = bh.instances.make("certified_lasso", seed=0, m=40, n=120, k=4, lam=0.05)
    return p.A, p.y, p.x_true, p.meta["lam"]


@pytest.mark.parametrize(("data", "decides"), [(_zero_below_tau_max, "kkt_residual"),
                                               (_planted, "duality_gap")])
def test_passing_at_exactly_the_tolerance_and_not_one_ulp_below(data, decides):
    A, y, x, tau = data()
    first = lasso_certificate.check_lasso(A, y, x, tau)
    value = getattr(first, decides)
    assert value == max(first.kkt_residual, first.duality_gap) > 0  # it is the larger one
    assert lasso_certificate.check_lasso(A, y, x, tau, tol=value).passed
    assert not lasso_certificate.check_lasso(A, y, x, tau,
                                             tol=float(np.nextafter(value, 0.0))).passed


@pytest.mark.parametrize(("complex_", "m", "size"), [(False, 8, 8), (True, 4, 7)])
def test_a_unique_minimizer_may_have_as_many_nonzeros_as_real_equations(complex_, m, size):
    """|E| = m for real data (m real equations), up to 2m - 1 for complex data: the
    limits where uniqueness is still decided rather than refused unseen."""
    p = bh.instances.make("gaussian", seed=0, m=m, n=4 * m if complex_ else 20, k=2,
                          beta=0.3, complex=complex_)
    tau = float(p.tau([1e-3])[0])
    [t] = bh.truth.lasso(p, [tau], cache=False)
    cert = lasso_certificate.check_lasso(p.A, p.y, t.x, tau, tol=1e-8)
    assert np.count_nonzero(t.x) == size
    assert cert.passed and cert.unique


def test_describe_says_which_of_the_three_verdicts_holds():
    A, y, x, tau, _ = _with_a_copy_of_a_support_column()
    unique = lasso_certificate.check_lasso(A[:, :-1], y, x[:-1], tau, tol=1e-9)
    optimal = lasso_certificate.check_lasso(A, y, x, tau, tol=1e-9)
    failed = lasso_certificate.check_lasso(A, y, np.zeros_like(x), tau, tol=1e-9)
    assert unique.describe().startswith("certified unique optimum: KKT ")
    assert optimal.describe().startswith("optimal, uniqueness not certified: KKT ")
    assert failed.describe().startswith("not certified: KKT ")


def test_an_empty_support_may_be_given_as_a_list():
    cert = lasso_certificate.check_lasso(_A, _Y, np.zeros(3), 6.0, support=[])
    assert cert.passed and cert.kkt_residual == 0.0 and cert.support.dtype.kind == "i"


def _planted_with_real_a(y_complex, *, m=4, n=12, size=6, seed=7):
    """A LASSO minimizer planted on a real A with |S| = size > m nonzeros: the columns of S
    are scaled so that ``|a_i^T r| = tau`` for a chosen residual r (real or complex), the
    others so that ``|a_i^T r| <= tau / 2``; then ``x_S = |x_S| s_S`` with ``s = A^T r / tau``
    and ``y = A x + r`` satisfy the KKT conditions exactly."""
    rng = np.random.default_rng(seed)
    tau = 0.3
    r = rng.standard_normal(m) + (1j * rng.standard_normal(m) if y_complex else 0.0)
    A = rng.standard_normal((m, n))
    A[:, :size] *= tau / np.abs(A[:, :size].T @ r)
    A[:, size:] *= 0.5 * tau / np.abs(A[:, size:].T @ r)
    s = (A[:, :size].T @ r) / tau
    x = np.zeros(n, dtype=s.dtype)
    x[:size] = rng.uniform(1.0, 2.0, size) * s
    return A, A @ x + r, x, tau


@pytest.mark.parametrize("y_complex", [True, False])
def test_real_a_with_complex_y_decides_uniqueness_up_to_2m(y_complex):
    """Real A with complex y makes x complex, so two minimizers differ by ``diag(s_S) c``
    with c real and ``A_S diag(s_S) c = 0``: 2m real equations, not m. With |S| = m + 2
    the minimizer is unique (the 2m x |S| real matrix of ``A_S diag(s_S)`` has full column
    rank, computed here), though ``A_S`` alone has a null space -- and with real y it
    has one: ``A_S diag(s_S) c = 0`` for real s and the null vector, another minimizer."""
    A, y, x, tau = _planted_with_real_a(y_complex)
    m, size = A.shape[0], np.count_nonzero(x)
    assert m < size <= 2 * m - 1 and np.isrealobj(A) and np.iscomplexobj(y) == y_complex
    s = x[:size] / np.abs(x[:size])
    B = A[:, :size] * s
    rank = np.linalg.matrix_rank(np.vstack([B.real, B.imag]))
    assert rank == (size if y_complex else m)
    cert = lasso_certificate.check_lasso(A, y, x, tau, tol=1e-9)
    assert cert.passed and cert.kkt_residual <= 1e-12
    assert cert.unique == y_complex and cert.certified == y_complex
    if not y_complex:  # the other minimizer, from the null space of A_S diag(s_S)
        c = np.linalg.svd(B)[2][-1]
        other = x.copy()
        other[:size] += 0.5 * np.min(np.abs(x[:size])) * c * s / np.max(np.abs(c))
        assert not np.allclose(other, x)
        assert lasso_certificate.lasso_objective(A, y, other, tau) == pytest.approx(
            lasso_certificate.lasso_objective(A, y, x, tau), rel=1e-12)
