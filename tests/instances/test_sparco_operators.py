"""Sparco's operators against dense matrices written in the test from Spot's definitions."""

import numpy as np
import pytest
import scipy.fft
import scipy.linalg

from benchharness.instances.sparco.operators import (
    DCT,
    DFT,
    Adjoint,
    Convolution,
    Dictionary,
    Dirac,
    Heaviside,
    Matrix,
    Product,
    Restriction,
)
from benchharness.instances.sparco.wavelet import Wavelet, daubechies_filter

from ..tolerances import TOL

N = 64


def _dense(op, dtype):
    return op.matmat(np.eye(op.shape[1], dtype=dtype))


def _heaviside(n, normalized):
    H = np.tril(np.ones((n, n)))  # column j: ones from row j on
    return H / np.sqrt(n - np.arange(n)) if normalized else H


def _haar_level(n):
    """One Haar step: pairwise sums and differences over sqrt(2)."""
    T = np.zeros((n, n))
    for k in range(n // 2):
        T[k, 2 * k] = T[k, 2 * k + 1] = 1 / np.sqrt(2)
        T[n // 2 + k, 2 * k], T[n // 2 + k, 2 * k + 1] = 1 / np.sqrt(2), -1 / np.sqrt(2)
    return T


def _haar(n, levels):
    W = np.eye(n)
    size = n
    for _ in range(levels):
        step = np.eye(n)
        step[:size, :size] = _haar_level(size)
        W = step @ W
        size //= 2
    return W


rng = np.random.default_rng(7)
CONV_KERNEL = rng.standard_normal(9)
IDX = np.array([3, 0, 17, 3, 63, 17, 3])  # repeated samples: the adjoint must add them

#: id -> (operator, its dense matrix from the definition)
CASES = {
    "dft": (DFT(N), scipy.linalg.dft(N) / np.sqrt(N)),
    "dct": (DCT(N), scipy.fft.dct(np.eye(N), norm="ortho", axis=0)),
    "dirac": (Dirac(N), np.eye(N)),
    "heaviside": (Heaviside(N, normalized=False), _heaviside(N, False)),
    "heaviside-normalized": (Heaviside(N, normalized=True), _heaviside(N, True)),
    "restriction": (Restriction(N, IDX), np.eye(N)[IDX]),
    "convolution": (Convolution(N, CONV_KERNEL),
                    scipy.linalg.toeplitz(np.r_[CONV_KERNEL, np.zeros(N - 9)], np.zeros(N))),
    "haar": (Wavelet(N, filter_length=2, levels=5), _haar(N, 5)),
    "haar-full": (Wavelet(N, filter_length=2, levels=6), _haar(N, 6)),
    "dictionary": (Dictionary([Adjoint(DFT(N)), Dirac(N)]),
                   np.hstack([scipy.linalg.dft(N).conj().T / np.sqrt(N), np.eye(N)])),
    "product": (Product(Matrix(CONV_KERNEL[:4, None] * np.ones((4, N))), Adjoint(DCT(N))),
                (CONV_KERNEL[:4, None] * np.ones((4, N)))
                @ scipy.fft.dct(np.eye(N), norm="ortho", axis=0).T),
}


@pytest.mark.parametrize("case", list(CASES))
def test_operator_is_its_definition_and_the_adjoint_its_conjugate_transpose(case):
    op, M = CASES[case]
    assert op.shape == M.shape
    dtype = np.complex128 if np.iscomplexobj(M) else np.float64
    assert op.dtype == dtype
    scale = max(1.0, float(np.abs(M).max()))
    np.testing.assert_allclose(_dense(op, dtype), M, rtol=0, atol=1e-14 * scale * N)
    r = np.random.default_rng(0)
    X = r.standard_normal((M.shape[1], 3)) + 1j * r.standard_normal((M.shape[1], 3))
    Y = r.standard_normal((M.shape[0], 3)) + 1j * r.standard_normal((M.shape[0], 3))
    tol = 1e-13 * scale * N
    np.testing.assert_allclose(op.matmat(X), M @ X, rtol=0, atol=tol)  # complex input too
    np.testing.assert_allclose(op.rmatmat(Y), M.conj().T @ Y, rtol=0, atol=tol)
    np.testing.assert_allclose(op.matvec(X[:, 0]), M @ X[:, 0], rtol=0, atol=tol)
    np.testing.assert_allclose(op.rmatvec(Y[:, 0]), M.conj().T @ Y[:, 0], rtol=0, atol=tol)


def test_heaviside_solve_is_spots_divide():
    b = np.random.default_rng(1).standard_normal(N)
    for normalized in (False, True):
        x = Heaviside(N, normalized).solve(b)
        np.testing.assert_allclose(x, np.linalg.solve(_heaviside(N, normalized), b),
                                   rtol=0, atol=1e-12)


#: length -> bound on |daubcqf - table|: the polynomial's roots lose digits as the
#: length grows (the toolbox's own routine does too: it warns past length ~ 40)
FILTER_TOL = {2: 1e-16, 4: 1e-16, 8: 1e-15, 12: 1e-14, 20: 1e-11}


@pytest.mark.parametrize("length", list(FILTER_TOL))
def test_daubechies_filters_are_the_published_ones(length):
    """daubcqf(N, 'min') is Daubechies' minimum-phase filter: PyWavelets' db{N/2}
    reconstruction low-pass, an independent table of the same numbers."""
    pywt = pytest.importorskip("pywt")
    h = daubechies_filter(length)
    np.testing.assert_allclose(h, pywt.Wavelet(f"db{length // 2}").rec_lo, rtol=0,
                               atol=FILTER_TOL[length])
    assert abs(np.sum(h) - np.sqrt(2)) < TOL["ulp"] * 10  # normalized so
    assert abs(h @ h - 1) < 100 * FILTER_TOL[length] + 1e-15  # orthonormal to its accuracy


def test_rwt_analysis_step_by_its_formula():
    """One level of mdwt by its loop in the toolbox's C code, written out here."""
    W = Wavelet(16, filter_length=8, levels=1)
    h = daubechies_filter(8)
    x = np.random.default_rng(2).standard_normal(16)
    lo = [sum(h[j] * x[(2 * k + j) % 16] for j in range(8)) for k in range(8)]
    h1 = h.copy()
    h1[0::2] *= -1  # the toolbox's h1: h with its even taps negated
    hi = [sum(x[(2 * k + j) % 16] * h1[7 - j] for j in range(8)) for k in range(8)]
    np.testing.assert_allclose(W.matvec(x), np.r_[lo, hi], rtol=0, atol=1e-14)


@pytest.mark.parametrize("length", [2, 8])
def test_wavelet_is_orthogonal_and_levels_nest(length):
    W = Wavelet(N, filter_length=length, levels=5)
    D = _dense(W, np.float64)
    np.testing.assert_allclose(D.T @ D, np.eye(N), rtol=0, atol=1e-14 * N)
    np.testing.assert_allclose(W.rmatmat(np.eye(N)), D.T, rtol=0, atol=1e-15 * N)
    # level 2 is level 1 followed by level 1 on the approximation half
    one, two = Wavelet(N, length, 1), Wavelet(N, length, 2)
    half = Wavelet(N // 2, length, 1)
    x = np.random.default_rng(3).standard_normal(N)
    a = one.matvec(x)
    np.testing.assert_allclose(two.matvec(x), np.r_[half.matvec(a[: N // 2]), a[N // 2:]],
                               rtol=0, atol=1e-14)


def test_pywavelets_periodization_is_another_alignment():
    """Why PyWavelets does not stand for Spot's wavelet: one level of its periodized db4
    is this transform of the signal shifted by 3 samples, and five levels differ."""
    pywt = pytest.importorskip("pywt")
    x = np.random.default_rng(4).standard_normal(N)
    cA, cD = pywt.dwt(x, "db4", mode="periodization")
    np.testing.assert_allclose(Wavelet(N, 8, 1).matvec(np.roll(x, 3)), np.r_[cA, cD],
                               rtol=0, atol=1e-13)
    with pytest.warns(UserWarning):  # pywt: "level 5 is too high" for db4 at n = 64
        theirs = np.concatenate(pywt.wavedec(x, "db4", mode="periodization", level=5))
    assert np.abs(Wavelet(N, 8, 5).matvec(x) - theirs).max() > 0.1


def test_wavelet_refuses_a_length_it_cannot_split():
    with pytest.raises(ValueError, match="multiple of 2"):
        Wavelet(48, 2, 5)
