"""The sparco family against Sparco's definitions, written out in the test.

The deterministic problems' exact BP values come in closed form: each A is invertible
(an orthogonal wavelet synthesis, a Heaviside or a convolution matrix, all built here
densely), so the BP solution is ``A^{-1} b``. Sparco's published SPGL1 values
(``solutions/solutionBPNNN.mat`` of its distribution: the tau of the last root-finding
step) are quoted where they bear on a definition.
"""

import warnings

import numpy as np
import pytest
import scipy.fft
import scipy.linalg
from scipy.sparse.linalg import LinearOperator

import benchharness as bh
from benchharness import instances
from benchharness.errors import BasisPursuitWarning, InvalidParameter

from ..tolerances import TOL


def make(problem, **params):
    with warnings.catch_warnings():  # the square problems warn m >= n; said in the docs
        warnings.simplefilter("ignore", BasisPursuitWarning)
        return instances.make("sparco", problem=problem, **params)


def blocks(n):
    """WaveLab's MakeSignal('Blocks', n), as published."""
    t = np.arange(1, n + 1) / n
    pos = [0.1, 0.13, 0.15, 0.23, 0.25, 0.40, 0.44, 0.65, 0.76, 0.78, 0.81]
    hgt = [4, -5, 3, -4, 5, -4.2, 2.1, 4.3, -3.1, 2.1, -4.2]
    return sum((1 + np.sign(t - p)) * (h / 2) for p, h in zip(pos, hgt, strict=True))


def haar_analysis(n, levels):
    """The orthogonal Haar transform: at each level, [pair sums; pair differences] / sqrt 2
    of the approximation part."""
    W = np.eye(n)
    size = n
    for _ in range(levels):
        half = np.eye(size // 2)
        step = np.vstack([np.kron(half, [1, 1]), np.kron(half, [1, -1])]) / np.sqrt(2)
        W[:size] = step @ W[:size]
        size //= 2
    return W


def heaviside(n, normalized):
    H = np.tril(np.ones((n, n)))
    return H / np.sqrt(n - np.arange(n)) if normalized else H


def dct_matrix(n):
    return scipy.fft.dct(np.eye(n), norm="ortho", axis=0)


#: problem -> (shape, dtype, A is an operator) at Sparco's default sizes
SHAPES = {
    1: ((1024, 2048), np.complex128, True),
    2: ((1024, 1024), np.float64, True),
    3: ((1024, 2048), np.float64, True),
    4: ((1024, 2048), np.complex128, True),
    5: ((300, 2048), np.float64, True),
    6: ((600, 2048), np.float64, True),
    7: ((600, 2560), np.float64, False),
    8: ((600, 2560), np.complex128, False),
    9: ((128, 128), np.float64, True),
    10: ((1024, 1024), np.float64, True),
    11: ((256, 1024), np.float64, False),
    12: ((2000, 8192), np.float64, True),
    902: ((200, 1000), np.float64, True),
    903: ((1024, 1024), np.float64, True),
}
#: the dense 600 x 2560 problems take seconds (their QR and SVD): their default size once,
#: in the slow test below; here at Sparco's own scale = 0.25
QUICK = {7: dict(scale=0.25), 8: dict(scale=0.25)}


@pytest.mark.parametrize("problem", list(SHAPES))
def test_shape_dtype_and_x0_reproducing_b(problem):
    shape, dtype, operator = SHAPES[problem]
    p = make(problem, **QUICK.get(problem, {}))
    if problem in QUICK:
        shape = (shape[0] // 4, shape[1] // 4)
    assert p.shape == shape and p.dtype == dtype and p.is_operator == operator
    assert isinstance(p.A, LinearOperator) == operator
    assert p.x_true.dtype == dtype and p.y.dtype == dtype
    assert p.meta["family"] == "sparco" and p.meta["sparco"]["number"] == problem
    np.testing.assert_allclose(p.matvec(p.x_true), p.b, rtol=0,
                               atol=1e-13 * np.linalg.norm(p.b))
    assert p.y.tobytes() == p.b.tobytes() and not np.any(p.noise)


@pytest.mark.slow
@pytest.mark.parametrize("problem", [7, 8])
def test_dense_problems_at_their_default_size(problem):
    shape, dtype, _ = SHAPES[problem]
    p = make(problem)
    assert p.shape == shape and p.dtype == dtype
    np.testing.assert_allclose(p.A @ p.A.conj().T, np.eye(shape[0]), rtol=0, atol=1e-13)


# -- the deterministic problems: Sparco's exactly, and their BP values in closed form --

def test_002_haar_synthesis_of_blocks():
    n = 1024
    p = make(2, seed=5)
    W = haar_analysis(n, 5)
    np.testing.assert_allclose(p.dense(), W.T, rtol=0, atol=TOL["ulp"] * 10)
    np.testing.assert_array_equal(p.y, blocks(n))
    x_bp = W @ p.y  # A = W^T is orthogonal: the one feasible point
    np.testing.assert_allclose(p.x_true, x_bp, rtol=0, atol=1e-13)
    l1 = np.abs(x_bp).sum()
    # Sparco's published tau: SPGL1 converged here (residual 7e-14)
    assert abs(l1 - 450.6071531879716) < 1e-12 * l1
    truth = bh.truth.basis_pursuit(p, cache=False)
    assert truth.status == "certified"
    assert abs(np.abs(truth.x).sum() - l1) < 1e-9 * l1


@pytest.mark.parametrize("problem, n, normalized", [(9, 128, False), (10, 1024, True)])
def test_009_010_heaviside_of_blocks(problem, n, normalized):
    p = make(problem, seed=3)
    H = heaviside(n, normalized)
    np.testing.assert_allclose(p.dense(), H, rtol=0, atol=TOL["ulp"])
    np.testing.assert_array_equal(p.y, blocks(n))
    x_bp = scipy.linalg.solve_triangular(H, p.y, lower=True)
    np.testing.assert_allclose(p.x_true, x_bp, rtol=0, atol=1e-12 * np.abs(x_bp).max())
    l1 = np.abs(x_bp).sum()
    if problem == 9:  # the jumps of Blocks: sum |hgt| = 41
        assert abs(l1 - 41.0) < 1e-13
    truth = bh.truth.basis_pursuit(p, cache=False)
    assert truth.status == "certified"
    assert abs(np.abs(truth.x).sum() - l1) < 1e-9 * l1


def test_001_heavisine_in_dft_and_heaviside():
    n = 64
    p = make(1, n=n)
    t = np.arange(1, n + 1) / n
    sine, jump = 4 * np.sin(4 * np.pi * t), -np.sign(t - 0.3) - np.sign(0.72 - t)
    F = scipy.linalg.dft(n) / np.sqrt(n)
    A = np.hstack([F, heaviside(n, True)])
    np.testing.assert_allclose(p.dense(), A, rtol=0, atol=1e-14 * n)
    np.testing.assert_array_equal(p.y, sine + jump)
    np.testing.assert_allclose(p.x_true[:n], F.conj().T @ sine, rtol=0, atol=1e-13 * n)
    np.testing.assert_allclose(p.x_true[n:], np.linalg.solve(heaviside(n, True), jump),
                               rtol=0, atol=1e-12)
    # two periods of a sine: two DFT coefficients; two jumps: two Heaviside columns
    assert np.count_nonzero(np.abs(p.x_true) > 1e-9) == 4


def test_903_convolution_is_invertible_with_x0_its_solution():
    p = make(903, seed=2)
    n = 1024
    u = np.linspace(-1, 1, n)
    g = np.exp(-0.5 * (u / 0.05) ** 2)
    ricker = (u / -0.05**2) ** 2 * g - g / 0.05**2  # the second derivative of g
    kernel = ricker[467:] / ricker[467]
    C = scipy.linalg.toeplitz(np.r_[kernel, np.zeros(467)], np.zeros(n))
    np.testing.assert_allclose(p.dense(), C, rtol=0, atol=1e-12)
    # unit lower triangular: det C = 1, so x0 (C x0 = b) is the one feasible point and
    # ||x_bp||_1 = ||x0||_1 -- in exact arithmetic: C's condition number is ~1e18, and
    # forward substitution on b returns entries of 1e3 where x0 has zeros
    assert np.all(np.diag(C) == 1) and not np.any(np.triu(C, 1))
    np.testing.assert_allclose(C @ p.x_true, p.y, rtol=0, atol=1e-13 * np.linalg.norm(p.y))
    assert np.count_nonzero(p.x_true) == 12
    assert np.all(np.abs(p.x_true[p.x_true != 0]) >= 0.1)


@pytest.mark.slow
def test_903_truth_is_x0():
    """The certified BP truth recovers x0 through C's numerical rank deficiency."""
    p = make(903, seed=0)
    truth = bh.truth.basis_pursuit(p, cache=False)
    assert truth.status == "certified"
    l1 = np.abs(p.x_true).sum()
    assert abs(np.abs(truth.x).sum() - l1) < 1e-9 * l1


@pytest.mark.parametrize("problem", [1, 2, 9, 10])
def test_deterministic_problems_ignore_the_seed(problem):
    a, b = make(problem, seed=0), make(problem, seed=9)
    assert a.y.tobytes() == b.y.tobytes() and a.x_true.tobytes() == b.x_true.tobytes()
    assert a.meta["sparco"]["random"] == "nothing"


@pytest.mark.parametrize("problem", [3, 4, 5, 6, 11, 12, 902, 903])
def test_random_problems_are_deterministic_in_the_seed(problem):
    a, again, other = make(problem, seed=1), make(problem, seed=1), make(problem, seed=2)
    assert a.y.tobytes() == again.y.tobytes() and a.x_true.tobytes() == again.x_true.tobytes()
    assert a.x_true.tobytes() != other.x_true.tobytes()


# -- the random problems: Sparco's constructions ---------------------------------------

def test_005_operator_is_gaussian_times_dct_and_dirac():
    m, n = 20, 64
    p = make(5, m=m, n=n, k=5, seed=4)
    G = p.A.factors[0].matrix
    np.testing.assert_allclose(np.linalg.norm(G, axis=0), 1.0, rtol=0, atol=TOL["ulp"] * 4)
    A = G @ np.hstack([dct_matrix(n).T, np.eye(n)])
    r = np.random.default_rng(0)
    x, w = r.standard_normal((2 * n, 2)), r.standard_normal((m, 2))
    np.testing.assert_allclose(p.matvec(x), A @ x, rtol=0, atol=1e-13)
    np.testing.assert_allclose(p.rmatvec(w), A.T @ w, rtol=0, atol=1e-13)
    np.testing.assert_allclose(p.dense(), A, rtol=0, atol=1e-14)
    # Sparco's coefficients: three fixed cosines, k Gaussian spikes
    cos = np.zeros(n)
    cos[[3, 9, 20]] = np.sqrt(n / 2) * np.array([2, 3, -1])
    np.testing.assert_array_equal(p.x_true[:n], cos)
    assert np.count_nonzero(p.x_true[n:]) == 5


@pytest.mark.parametrize("problem, complex_", [(3, False), (4, True)])
def test_003_004_transform_and_dirac(problem, complex_):
    n = 64
    p = make(problem, n=n, k=6, seed=1)
    T = scipy.linalg.dft(n) / np.sqrt(n) if complex_ else dct_matrix(n)
    A = np.hstack([T.conj().T, np.eye(n)])
    np.testing.assert_allclose(p.dense(), A, rtol=0, atol=1e-14 * n)
    w = np.random.default_rng(0).standard_normal(n) + 1j * complex_
    np.testing.assert_allclose(p.rmatvec(w), A.conj().T @ w, rtol=0, atol=1e-13)
    assert np.count_nonzero(p.x_true[n:]) == 6
    assert p.norm_estimate.method == "stated" and abs(p.norm - np.sqrt(2)) < 1e-15


def test_003_with_random_cosines():
    p = make(3, n=64, k=4, c=3, seed=1)
    assert np.count_nonzero(p.x_true[:64]) == 3 and np.count_nonzero(p.x_true[64:]) == 4


def test_902_jittered_rows_of_the_dct():
    n, gamma = 1000, 5
    p = make(902, seed=6)
    idx = p.meta["samples"]
    idx0 = np.arange(0, n, gamma)
    jitter = (idx - idx0 + n // 2) % n - n // 2
    assert idx.shape == (200,) and np.all(np.abs(jitter) <= gamma / 2)
    A = dct_matrix(n)[idx]
    w = np.random.default_rng(0).standard_normal(200)
    np.testing.assert_allclose(p.rmatvec(w), A.T @ w, rtol=0, atol=1e-13)
    np.testing.assert_allclose(p.matvec(p.x_true), A @ p.x_true, rtol=0, atol=1e-13)
    assert np.count_nonzero(p.x_true) == 3


def test_902_repeated_samples_add_in_the_adjoint():
    """With a jitter as large as the spacing samples can coincide: rows repeat."""
    p = make(902, n=60, gamma=2, xi=8.0, k=2, seed=0)
    idx = p.meta["samples"]
    assert np.unique(idx).size < idx.size
    A = dct_matrix(60)[idx]
    w = np.random.default_rng(1).standard_normal(idx.size)
    np.testing.assert_allclose(p.rmatvec(w), A.T @ w, rtol=0, atol=1e-13)
    assert p.rank == np.unique(idx).size
    assert abs(p.norm - np.linalg.norm(A, 2)) < 1e-12


def test_007_008_signs_on_orthonormal_rows():
    real, cplx = make(7, scale=0.25, seed=3), make(8, scale=0.25, seed=3)
    for p in (real, cplx):
        np.testing.assert_allclose(p.A @ p.A.conj().T, np.eye(150), rtol=0, atol=1e-14)
        assert np.count_nonzero(p.x_true) == 5
    assert set(np.unique(real.x_true[real.x_true != 0])) <= {-1.0, 1.0}
    vals = cplx.x_true[cplx.x_true != 0]
    assert np.all(np.abs(vals.real) == 1) and np.all(np.abs(vals.imag) == 1)
    assert np.all(cplx.A.imag == 0)  # a real matrix, held complex: the data are


def test_012_high_dynamic_range_on_restricted_dct():
    p = make(12, m=200, n=1024, k=30, scale=1e4, seed=1)
    mags = np.sort(np.abs(p.x_true[p.x_true != 0]))
    np.testing.assert_allclose(mags, np.exp(np.linspace(0, np.log(1e4), 30)), rtol=1e-14)
    rows = p.meta["rows"]
    assert rows.size == 200 and np.unique(rows).size == 200
    np.testing.assert_allclose(p.dense(), dct_matrix(1024)[rows], rtol=0, atol=1e-14)


def test_011_gaussian_spikes():
    p = make(11, scale=0.5, seed=2)
    assert p.shape == (128, 512) and np.count_nonzero(p.x_true) == 16
    np.testing.assert_array_equal(p.b, p.A @ p.x_true)


# -- parameters --------------------------------------------------------------------------

BAD = {
    "no-problem": (dict(), "sparco needs problem="),
    "unknown": (dict(problem=13), r"sparco has no problem 13; available: 001, 002"),
    "string": (dict(problem="002"), r"sparco has no problem '002'"),
    "foreign-param": (dict(problem=2, m=100), r"sparco problem 002 has no parameter 'm'; "
                      "its parameters: n"),
    "haar-size": (dict(problem=2, n=1000), r"n must be a multiple of 2\^5 = 32"),
    "tall": (dict(problem=11, m=2000), r"need m < n, got m=2000, n=1024"),
    "k-too-large": (dict(problem=3, n=64, k=65), r"need k <= n"),
    "count": (dict(problem=3, k=2.5), r"k must be a positive integer, got 2.5"),
    "scale": (dict(problem=7, scale=-1), r"scale must be a positive number"),
    "903-small": (dict(problem=903, n=400), r"n must exceed 467"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_parameters_are_one_line(case):
    params, message = BAD[case]
    with pytest.raises(InvalidParameter, match=message):
        instances.make("sparco", **params)


def test_the_family_is_registered_with_its_parameters():
    fam = instances.get("sparco")
    assert list(fam.params) == ["problem", "n", "m", "k", "c", "p", "scale", "gamma", "xi"]
    assert "sparco" in instances.available()
