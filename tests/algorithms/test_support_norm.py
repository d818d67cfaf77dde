"""The ||A_E|| oracle of GeLMA's support rule (benchharness.algorithms.support_norm):
exact against the dense SVD of A_E (dense A, the partial DCT's closed-form Gram matrix,
warm Lanczos for large E), a power iteration for operators without either, and the
block bound of a grown E against the SVD and against the Frobenius form written here."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
import scipy.sparse.linalg as sla

import benchharness as bh
from benchharness.algorithms import support_norm
from benchharness.algorithms.step_settings import SETTINGS
from benchharness.algorithms.support_norm import SupportNorm


def test_support_norm_is_the_svd_of_the_columns_dense_and_bounded_for_operators(gaussian):
    p = gaussian.problem
    rng = np.random.default_rng(1)
    op = bh.Problem(sla.aslinearoperator(p.A), p.y, x_true=p.x_true)
    for size in (1, 5, 40, 150):
        mask = np.zeros(p.n, bool)
        mask[rng.choice(p.n, size, replace=False)] = True
        exact = np.linalg.norm(p.A[:, mask], 2)
        assert SupportNorm(p)(mask) == pytest.approx(exact, rel=1e-12)
        power = SupportNorm(op)(mask)  # a power iteration, inflated by 2 %, capped at ||A||
        assert exact * (1 - 1e-3) <= power <= min(1.03 * exact, p.norm * (1 + 1e-12))
    assert SupportNorm(p)(np.zeros(p.n, bool)) == 0.0


def test_partial_dct_gram_and_the_support_norm_from_it_are_the_dense_ones():
    """The partial DCT's closed-form Gram block equals A_L^T A_R of its dense matrix;
    SupportNorm built on it gives ||A_E||_2 of the SVD, and its block bound is an upper
    bound that is tight when few columns join."""
    p = bh.instances.make("partial_dct", seed=2, m=60, n=300, k=4)
    D = p.dense()
    rng = np.random.default_rng(4)
    left, right = rng.choice(p.n, 17, replace=False), rng.choice(p.n, 9, replace=False)
    np.testing.assert_allclose(p.A.gram(left, right), D[:, left].T @ D[:, right],
                               rtol=0, atol=1e-15)
    norm = SupportNorm(p)
    assert norm._gram is not None  # the closed form, not the columns
    for size in (1, 8, 40):
        base = np.zeros(p.n, bool)
        base[rng.choice(p.n, size, replace=False)] = True
        exact_base = np.linalg.norm(D[:, base], 2)
        assert norm(base) == pytest.approx(exact_base, rel=1e-12)
        for extra in (1, 3, 20):
            mask = base.copy()
            mask[rng.choice(np.flatnonzero(~base), extra, replace=False)] = True
            exact = np.linalg.norm(D[:, mask], 2)
            bound = norm.bound(base, mask, float(exact_base))
            assert exact * (1 - 1e-12) <= bound <= 1.0 + 1e-12
            if extra == 1:
                assert bound <= 1.3 * exact


@pytest.mark.parametrize("family", ["partial_dct", "gaussian_complex"])
def test_support_norm_of_large_supports_is_the_svd_through_warm_lanczos(family, monkeypatch):
    """From BOUND_MIN_SUPPORT columns on, ||A_E|| comes from Lanczos on the kept Gram
    matrix, warm-started from the last top eigenvector: over a sequence of growing E (as
    a run visits them) it equals the dense SVD, the Gram matrix is extended, never rebuilt,
    and an ARPACK failure falls back to the dense eigenvalue problem."""
    from benchharness.algorithms import support_norm

    if family == "partial_dct":
        p = bh.instances.make("partial_dct", seed=3, m=700, n=3000, k=5)
        D = p.dense()
    else:
        p = bh.instances.make("gaussian", seed=3, m=700, n=3000, k=5, complex=True)
        D = p.A
    norm = SupportNorm(p)
    rng = np.random.default_rng(5)
    E = np.zeros(p.n, bool)
    E[rng.choice(p.n, SETTINGS.bound_min_support, replace=False)] = True
    calls = []
    eigsh = sla.eigsh
    monkeypatch.setattr(support_norm.scipy.sparse.linalg, "eigsh",
                        lambda *a, **kw: calls.append(kw["v0"]) or eigsh(*a, **kw))
    for _ in range(4):
        exact = np.linalg.norm(D[:, E], 2)  # raised by the residual bound, never below
        assert exact * (1 - 1e-12) <= norm(E) <= exact * (1 + SETTINGS.lanczos_rtol)
        assert norm._kept.size == np.count_nonzero(E)  # the union of the E met: E itself
        E[rng.choice(np.flatnonzero(~E), 7, replace=False)] = True
    # each start vector is the last top eigenvector, on the E before the last 7 joined
    assert len(calls) == 4 and np.count_nonzero(calls[-1]) == np.count_nonzero(E) - 2 * 7

    def fails(*a, **kw):
        raise sla.ArpackNoConvergence("no convergence", np.zeros(0), np.zeros((0, 0)))

    monkeypatch.setattr(support_norm.scipy.sparse.linalg, "eigsh", fails)
    assert norm(E) == pytest.approx(np.linalg.norm(D[:, E], 2), rel=1e-12)


def test_support_norm_takes_blocks_from_the_closed_form_when_the_kept_gram_is_full():
    """Once the kept Gram matrix would pass its bound (the union of the E met), the
    partial DCT's blocks come from its closed form directly: the same norms, nothing more
    kept."""
    p = bh.instances.make("partial_dct", seed=2, m=60, n=300, k=4)
    D = p.dense()
    norm = SupportNorm(p, replace(SETTINGS, kept_entries=20 * 20))
    first, second = np.zeros(p.n, bool), np.zeros(p.n, bool)
    cols = np.random.default_rng(1).choice(p.n, 30, replace=False)
    first[cols[:15]], second[cols[15:]] = True, True
    for mask in (first, second):  # 15^2 entries fit, the union's 30^2 do not
        assert norm(mask) == pytest.approx(np.linalg.norm(D[:, mask], 2), rel=1e-12)
        assert norm._kept.size == 15


def test_the_block_bound_is_an_upper_bound_tighter_than_the_frobenius_one():
    """The bound of a grown E, from the exact norm of the E it grew from: never below the
    SVD of A_E, and never above the same 2 x 2 bound with ``||G_BN||_F`` for the cross
    term (written here), whichever of B and N is larger; on an incoherent partial DCT
    with E grown by a quarter, within 10 % of the SVD where the Frobenius form is far
    above it."""
    p = bh.instances.make("partial_dct", seed=5, m=400, n=4000, k=5)
    D = p.dense()
    rng = np.random.default_rng(6)
    norm = SupportNorm(p)
    # (10, 40): more new columns than base ones, q from the other Gram matrix of G_BN
    for size, extra in ((20, 1), (60, 5), (200, 50), (10, 40)):
        cols = rng.choice(p.n, size + extra, replace=False)
        base, grown = np.sort(cols[:size]), np.sort(cols)
        a = np.linalg.norm(D[:, base], 2)
        exact = np.linalg.norm(D[:, grown], 2)
        new = np.setdiff1d(grown, base)
        b = np.linalg.norm(D[:, new], 2) ** 2
        q = np.linalg.norm(D[:, base].T @ D[:, new])  # Frobenius
        frobenius = math.sqrt((a * a + b) / 2 + math.sqrt(((a * a - b) / 2) ** 2 + q * q))
        bound = norm.bound(base, grown, float(a))
        assert exact * (1 - 1e-12) <= bound <= frobenius * (1 + 1e-12)
        if extra == 50:
            assert bound <= 1.1 * exact < frobenius / 1.1


@pytest.mark.parametrize("dtype", [np.float64, np.complex128])
def test_the_bounds_top_eigenvalue_is_every_eigenvalues_top(dtype):
    """The bound's eigenvalue problems ask LAPACK for the top eigenvalue alone: the top of
    numpy's full spectrum to round-off, real and complex, and 0 for a matrix that round-off
    leaves negative."""
    rng = np.random.default_rng(3)
    for n in (1, 2, 37, 150):
        B = rng.standard_normal((90, n)).astype(dtype)
        if dtype == np.complex128:
            B += 1j * rng.standard_normal((90, n))
        G = B.conj().T @ B
        expected = np.linalg.eigvalsh(G)[-1]
        assert abs(support_norm._top_eigenvalue(G) - expected) <= 1e-13 * expected
    assert support_norm._top_eigenvalue(-np.eye(3, dtype=dtype)) == 0.0
