"""The Gram compression of a working set against the dense thin QR, on partial DCTs.

References written here: the DCT-II rows from ``scipy.fft.dct(eye, norm="ortho")`` (not
the package's operator), the Gram block as their product, projections by ``lstsq``.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.fft
from scipy.sparse.linalg import LinearOperator, cg

import benchharness as bh
from benchharness.instances.partial_dct import PartialDCT
from benchharness.truth import bp_restricted, compression, restricted
from benchharness.truth.bpdn_program import BPDNProgram
from benchharness.truth.compression import Columns, GramBlock, compress_rows, range_rows
from benchharness.truth.lasso_program import LassoProgram
from benchharness.truth.settings import TruthSettings


def _dct_rows(n: int, rows: np.ndarray) -> np.ndarray:
    """The selected rows of the orthonormal DCT-II matrix, from scipy (D x = dct(x))."""
    return scipy.fft.dct(np.eye(n), norm="ortho", axis=0)[rows]


@pytest.fixture
def small():
    rng = np.random.default_rng(7)
    n, m = 512, 96
    rows = np.sort(rng.choice(n, size=m, replace=False))
    A = PartialDCT(n, rows)
    W = np.sort(rng.choice(n, size=40, replace=False))
    return A, _dct_rows(n, rows), W, rng


def test_the_closed_form_gram_is_the_product_of_the_dct_rows(small):
    A, D, W, rng = small
    block = GramBlock.build(Columns(A), W)
    np.testing.assert_allclose(block.G, D[:, W].T @ D[:, W], rtol=0, atol=1e-14)
    # grown by new rows and columns only, then taken back apart
    new = np.setdiff1d(rng.choice(A.shape[1], size=30, replace=False), W)
    grown = block.grow(new)
    both = np.concatenate([W, new])
    np.testing.assert_allclose(grown.G, D[:, both].T @ D[:, both], rtol=0, atol=1e-14)
    np.testing.assert_array_equal(grown.take(np.arange(W.size)).G, block.G)
    # a scaled operator's Gram scales with the square (what the truth's loops see)
    half = GramBlock.build(Columns(A, scale=0.5), W)
    np.testing.assert_allclose(half.G, 0.25 * block.G, rtol=1e-15, atol=0)


def test_gram_rows_equal_dense_qr_rows_in_solution_and_residual(small):
    A, D, W, rng = small
    y = D @ rng.standard_normal(A.shape[1])  # generic y: a residual outside range(A_W)
    dense = compress_rows(D[:, W], y)
    gram = compress_rows(GramBlock.build(Columns(A), W), y)
    assert gram.rank == dense.rank == W.size
    assert isinstance(gram.basis, LinearOperator)  # Q is never formed
    # the residual y - P y, and its norm, against a least-squares projection written here
    x_ls = np.linalg.lstsq(D[:, W], y, rcond=None)[0]
    np.testing.assert_allclose(gram.residual, y - D[:, W] @ x_ls, rtol=0, atol=1e-13)
    assert gram.residual_norm(y) == pytest.approx(dense.residual_norm(y), rel=1e-12)
    # ||A_W x - y||^2 = ||B x - c||^2 + ||residual||^2 at any x, on both
    x = rng.standard_normal(W.size)
    full = np.linalg.norm(D[:, W] @ x - y) ** 2
    for rows in (dense, gram):
        assert np.linalg.norm(rows.B @ x - rows.c) ** 2 + np.linalg.norm(rows.residual) ** 2 \
            == pytest.approx(full, rel=1e-12)
    # the basis maps back: A_W x = basis B x
    np.testing.assert_allclose(gram.basis @ (gram.B @ x), D[:, W] @ x, rtol=0, atol=1e-13)
    # the restricted LASSO and BPDN solutions are the same on both compressions
    settings = TruthSettings()
    tau = 0.3 * float(np.max(np.abs(D[:, W].T @ y)))
    xd = LassoProgram(dense.B, dense.c).solve(tau, settings).x
    xg = LassoProgram(gram.B, gram.c).solve(tau, settings).x
    assert xd is not None and xg is not None and np.count_nonzero(np.abs(xd) > 1e-8) > 0
    np.testing.assert_allclose(xg, xd, rtol=0, atol=1e-8)
    rho = float(np.linalg.norm(gram.residual))
    bound = np.sqrt((1.05 * rho) ** 2 - rho ** 2) + 0.1
    bd = BPDNProgram(dense.B, dense.c).solve(bound, settings).x
    bg = BPDNProgram(gram.B, gram.c).solve(bound, settings).x
    assert bd is not None and bg is not None
    np.testing.assert_allclose(bg, bd, rtol=0, atol=1e-6)


def test_a_rank_deficient_gram_block_keeps_its_numerical_range(small):
    A, D, W, rng = small
    Wd = np.concatenate([W, W[:3]])  # three columns twice: G is singular
    rows = compress_rows(GramBlock.build(Columns(A), Wd), D @ rng.standard_normal(A.shape[1]))
    assert rows.rank == W.size and rows.B.shape == (W.size, Wd.size)
    ref = range_rows(D[:, Wd], D @ rng.standard_normal(A.shape[1]))
    assert ref.rank == rows.rank


def test_the_residual_check_catches_a_y_outside_the_range_of_the_block(small):
    A, D, W, rng = small
    AW = D[:, W]
    inside = AW @ rng.standard_normal(W.size)
    e = rng.standard_normal(AW.shape[0])
    e -= AW @ np.linalg.lstsq(AW, e, rcond=None)[0]  # orthogonal to range(A_W)
    e *= 1e-3 * np.linalg.norm(inside) / np.linalg.norm(e)
    block = GramBlock.build(Columns(A), W)
    on = bp_restricted.restrict(block, inside)
    assert on.feasible and on.residual <= 1e-13
    off = bp_restricted.restrict(block, inside + e)
    assert not off.feasible
    assert off.residual == pytest.approx(np.linalg.norm(e) / np.linalg.norm(inside + e),
                                         rel=1e-9)
    np.testing.assert_allclose(off.farkas, e, rtol=0, atol=1e-12 * np.linalg.norm(inside))


def test_least_norm_dual_from_the_gram_equals_the_dense_one(small):
    A, D, W, rng = small
    S = np.arange(0, W.size, 3)
    s = np.sign(rng.standard_normal(S.size))
    w_d, g_d = compression.least_norm_dual(D[:, W], S, s)
    w_g, g_g = compression.least_norm_dual(GramBlock.build(Columns(A), W), S, s)
    np.testing.assert_allclose(w_g, w_d, rtol=0, atol=1e-13)
    np.testing.assert_allclose(g_g, D[:, W].T @ w_d, rtol=0, atol=1e-13)
    np.testing.assert_allclose(g_g[S], s, rtol=0, atol=1e-13)


def test_the_loop_takes_the_gram_path_only_for_a_large_block_of_a_gram_operator():
    A = PartialDCT(4096, np.arange(0, 4096, 2))  # m = 2048
    source = Columns(A)
    dtype = np.dtype(float)
    assert isinstance(compression.block_of(source, np.arange(100), 2048, dtype), np.ndarray)
    big = compression.block_of(source, np.arange(600), 2048, dtype)
    assert isinstance(big, GramBlock)
    # past m / 2 columns the block is dense again (a Gram path compresses nothing there)
    dense = compression.grow_block(source, big, big.W, np.arange(600, 1100))
    assert isinstance(dense, np.ndarray) and dense.shape == (2048, 1100)
    np.testing.assert_allclose(dense, A.columns(np.arange(1100)), rtol=0, atol=0)
    # an operator without a closed-form Gram, and a plain callable, stay dense
    from scipy.sparse.linalg import aslinearoperator

    plain = Columns(aslinearoperator(np.eye(2048, 4096)))
    assert isinstance(compression.block_of(plain, np.arange(600), 2048, dtype), np.ndarray)
    assert not compression.use_gram(lambda idx: A.columns(idx), 2048, 600)


@pytest.fixture
def gram_from_64_columns(monkeypatch):
    """The Gram path from |W| > 64 at m = 1024 (the package's line is 2^20 entries)."""
    monkeypatch.setattr(compression, "GRAM_FROM", 64 * 1024)
    return monkeypatch


def _dense_path(monkeypatch):
    monkeypatch.setattr(compression, "GRAM_FROM", float("inf"))


@pytest.fixture
def planted():
    return bh.instances.make("certified", seed=2, matrix="partial_dct", m=1024, n=8192,
                             k=40)


def test_bp_truth_through_the_gram_equals_the_dense_path(planted, gram_from_64_columns):
    t = bh.truth.basis_pursuit(planted, cache=False)
    assert t.status == "certified" and t.info["compression"] == "gram"
    assert t.info["working_set"] > 64
    np.testing.assert_allclose(t.x, planted.x_true, rtol=0, atol=1e-9)
    _dense_path(gram_from_64_columns)
    d = bh.truth.basis_pursuit(planted, cache=False)
    assert d.status == "certified" and d.info["compression"] == "qr"
    np.testing.assert_allclose(t.x, d.x, rtol=0, atol=1e-10)
    assert t.info["working_set"] == d.info["working_set"]


def test_lasso_and_bpdn_truths_through_the_gram_equal_the_dense_path(gram_from_64_columns):
    p = bh.instances.make("partial_dct", seed=4, m=1024, n=8192, k=40, beta=0.05)
    taus = p.tau([0.01])
    sigma = 0.05 * float(np.linalg.norm(p.b))
    [lt] = bh.truth.lasso(p, taus, cache=False)
    bt = bh.truth.bpdn(p, sigma, cache=False)
    assert lt.status == "certified" and bt.status == "certified"
    assert lt.info["compression"] == bt.info["compression"] == "gram"
    _dense_path(gram_from_64_columns)
    [ld] = bh.truth.lasso(p, taus, cache=False)
    bd = bh.truth.bpdn(p, sigma, cache=False)
    assert ld.status == "certified" and bd.status == "certified"
    assert ld.info["compression"] == bd.info["compression"] == "qr"
    np.testing.assert_allclose(lt.x, ld.x, rtol=0, atol=1e-9 * np.abs(ld.x).max())
    np.testing.assert_allclose(bt.x, bd.x, rtol=0, atol=1e-9 * np.abs(bd.x).max())


def test_the_gram_bound_is_a_one_line_status_naming_the_size(planted, gram_from_64_columns):
    gram_from_64_columns.setattr(restricted, "MAX_GRAM", 80 ** 2)  # it needs 96
    t = bh.truth.basis_pursuit(planted, cache=False)
    assert t.status == "solver_failed" and t.x is None
    assert t.info["working_set_end"] == "too_large"
    assert "\n" not in t.message
    assert "Gram matrix of the working set would grow past" in t.message
    assert f"|W| = {t.info['working_set']} + " in t.message and "m = 1024" in t.message


@pytest.mark.slow
def test_a_planted_k1000_certificate_at_m_1e5_is_found_and_verified_by_scipy_dct():
    p = bh.instances.make("certified", seed=3, matrix="partial_dct", m=100_000,
                          n=1_000_000, k=1000)
    rows = np.asarray(p.meta["rows"])
    n = p.n

    def forward(x):  # the test's own transform: scipy's orthonormal DCT-II, rows kept
        return scipy.fft.dct(x, norm="ortho")[rows]

    def adjoint(w):
        full = np.zeros(n)
        full[rows] = w
        return scipy.fft.idct(full, norm="ortho")

    t = bh.truth.basis_pursuit(p, cache=False)
    assert t.status == "certified" and t.info["compression"] == "gram"
    S = np.flatnonzero(p.x_true)
    assert S.size == 1000
    # the truth is the planted x, feasible under the test's transform
    np.testing.assert_allclose(t.x, p.x_true, rtol=0, atol=1e-9)
    assert np.linalg.norm(forward(t.x) - p.y) <= 1e-12 * np.linalg.norm(p.y)
    # a certificate computed and checked with the test's transform alone: the least-norm
    # w = A_S z with (A_S^T A_S) z = sign(x_S) by conjugate gradients, then
    # A_S^T w = sign(x_S), |A^T w| < 1 off S and y^T w = ||x||_1 (no duality gap)
    s = np.sign(p.x_true[S])

    def on_support(z):
        x = np.zeros(n)
        x[S] = z
        return x

    normal = LinearOperator((S.size, S.size), dtype=float,
                            matvec=lambda z: adjoint(forward(on_support(z)))[S])
    z, info = cg(normal, s, rtol=1e-13, maxiter=200)
    assert info == 0
    w = forward(on_support(z))
    g = adjoint(w)
    np.testing.assert_allclose(g[S], s, rtol=0, atol=1e-9)
    off = np.ones(n, dtype=bool)
    off[S] = False
    assert np.abs(g[off]).max() < 1.0 - 1e-3
    assert float(p.y @ w) == pytest.approx(np.abs(t.x).sum(), rel=1e-10)
    # and the truth's own certificate says the same
    assert t.certificate["off_support_max"] < 1.0 and t.certificate["support_size"] >= 1000
