import numpy as np
import pytest
import scipy.fft
from scipy.optimize import linprog

from benchharness import instances
from benchharness.errors import InvalidParameter

from ..tolerances import TOL, rel

REAL = [
    dict(m=40, n=120, k=3),  # the minimum-norm certificate suffices
    dict(m=40, n=120, k=8),  # it does not: the LP's
    dict(m=40, n=120, k=8, dynamic_range="high"),
    dict(m=40, n=120, k=8, matrix="bernoulli"),
    dict(m=40, n=120, k=8, min_margin=0.3),
]
COMPLEX = [
    dict(m=30, n=80, k=3, complex=True),
    dict(m=30, n=80, k=7, complex=True),  # the SOCP's
    dict(m=30, n=80, k=7, complex=True, matrix="bernoulli", dynamic_range="high"),
]
METHOD = {(40, 3): "min_norm", (40, 8): "lp", (30, 3): "min_norm", (30, 7): "socp"}


def _bp_lp(A, y):
    """min ||x||_1 s.t. A x = y as an LP in x = u - v, u, v >= 0 (HiGHS)."""
    n = A.shape[1]
    res = linprog(np.ones(2 * n), A_eq=np.hstack([A, -A]), b_eq=y, bounds=(0, None),
                  method="highs")
    assert res.status == 0, res.message
    return res.x[:n] - res.x[n:]


@pytest.mark.parametrize("params", REAL + COMPLEX)
def test_stored_certificate_proves_uniqueness(params):
    p = instances.make("certified", seed=0, **params)
    m, n, k = params["m"], params["n"], params["k"]
    assert p.shape == (m, n)
    assert p.A.dtype == (np.complex128 if params.get("complex") else np.float64)
    S = np.asarray(p.meta["support"])
    off = np.setdiff1d(np.arange(n), S)
    assert S.size == k and np.array_equal(S, np.flatnonzero(p.x_true))
    s = p.x_true[S] / np.abs(p.x_true[S])
    w = p.meta["certificate_w"]
    AS = p.A[:, S]
    np.testing.assert_allclose(AS.conj().T @ w, s, rtol=0, atol=TOL["kkt"])
    top = np.max(np.abs(p.A[:, off].conj().T @ w))
    assert top < 1
    assert 1 - top == pytest.approx(p.meta["certificate_margin"], abs=TOL["recorded"])
    assert p.meta["certificate_margin"] >= params.get("min_margin", 0.05)
    assert p.meta["cond_AS"] == pytest.approx(np.linalg.cond(AS), rel=TOL["recorded"])
    assert p.meta["cond_AS"] < 1e3
    assert p.meta["certificate_method"] == METHOD[(m, k)]
    np.testing.assert_allclose(np.linalg.norm(p.A, axis=0), 1.0, rtol=TOL["roundoff"])


@pytest.mark.parametrize("params", REAL)
def test_bp_recovers_the_planted_signal(params):
    p = instances.make("certified", seed=1, **params)
    x = _bp_lp(p.A, p.y)
    assert rel(x, p.x_true) <= TOL["independent"]


def test_complex_bp_recovers_the_planted_signal():
    import cvxpy as cp

    p = instances.make("certified", seed=1, **COMPLEX[1])
    x = cp.Variable(p.n, complex=True)
    cp.Problem(cp.Minimize(cp.norm1(x)), [p.A @ x == p.y]).solve(solver=cp.CLARABEL)
    assert rel(x.value, p.x_true) <= TOL["independent"]


def test_dynamic_range():
    low = instances.make("certified", seed=2, m=40, n=120, k=8)
    high = instances.make("certified", seed=2, m=40, n=120, k=8, dynamic_range="high")
    mag_low = np.abs(low.x_true[low.x_true != 0])
    mag_high = np.abs(high.x_true[high.x_true != 0])
    assert mag_low.min() >= 1 and mag_low.max() <= 2
    assert mag_high.min() >= 1 and mag_high.max() <= 1e5 and mag_high.max() / mag_high.min() > 100


@pytest.mark.parametrize("params", [REAL[1], COMPLEX[1]])
def test_deterministic_and_noise_only_changes_noise(params):
    p, q, r = (instances.make("certified", seed=s, **params) for s in (3, 3, 4))
    assert p.A.tobytes() == q.A.tobytes() and p.y.tobytes() == q.y.tobytes()
    assert p.meta["certificate_w"].tobytes() == q.meta["certificate_w"].tobytes()
    assert p.A.tobytes() != r.A.tobytes() and p.y.tobytes() != r.y.tobytes()
    np.testing.assert_allclose(p.b, p.A @ p.x_true, rtol=0, atol=TOL["data"] * np.linalg.norm(p.b))
    noisy = instances.make("certified", seed=3, beta=0.1, **params)
    assert noisy.A.tobytes() == p.A.tobytes() and noisy.x_true.tobytes() == p.x_true.tobytes()
    assert noisy.y.tobytes() != p.y.tobytes()
    np.testing.assert_array_equal(noisy.y, noisy.b + noisy.noise)


def test_redraws_until_the_margin_is_met():
    p = instances.make("certified", seed=0, m=40, n=120, k=8, min_margin=0.3)
    assert p.meta["attempts"] == 2  # the first draw's best margin is 0.198


@pytest.mark.parametrize(
    ("params", "message"),
    [
        (dict(m=20, n=50, k=14), "no dual certificate with margin >= 0.05 in 25 draws"),
        (dict(min_margin=1.0), r"min_margin must be in \[0, 1\)"),
        (dict(dynamic_range="medium"), "dynamic_range must be one of low, high"),
        (dict(matrix="dct"), "matrix must be one of gaussian, bernoulli, partial_dct"),
        (dict(complex=1), "complex must be true or false"),
        (dict(m=50, n=40), "m < n"),
    ],
)
def test_bad_parameters(params, message):
    with pytest.raises(InvalidParameter, match=message):
        instances.make("certified", **params)


# -- on an operator: m random rows of the orthonormal DCT-II -------------------------------


def _dct_rows(n, rows):
    """The transform built here, independently of the package: x -> dct(x)[rows], adjoint."""
    def A(x):
        return scipy.fft.dct(x, type=2, norm="ortho")[rows]

    def At(r):
        full = np.zeros(n)
        full[rows] = r
        return scipy.fft.idct(full, type=2, norm="ortho")

    return A, At


def _check_operator_certificate(p, min_margin=0.05):
    m, n = p.shape
    rows = p.meta["rows"]
    A, At = _dct_rows(n, rows)
    S = np.asarray(p.meta["support"])
    assert np.array_equal(S, np.flatnonzero(p.x_true))
    s = np.sign(p.x_true[S])
    w = p.meta["certificate_w"]
    assert w.shape == (m,)
    g = At(w)
    np.testing.assert_allclose(g[S], s, rtol=0, atol=TOL["kkt"])  # A_S^T w = s
    off = np.delete(np.abs(g), S)
    assert off.max() < 1
    assert 1 - off.max() == pytest.approx(p.meta["certificate_margin"], abs=TOL["recorded"])
    assert p.meta["certificate_margin"] >= min_margin
    assert p.meta["certificate_residual"] <= TOL["kkt"]
    assert p.meta["certificate_method"] == "min_norm"
    # the data are the transform of the planted signal; the operator is that transform
    np.testing.assert_allclose(p.b, A(p.x_true), rtol=0,
                               atol=TOL["roundoff_operator"] * np.linalg.norm(p.b))
    rng = np.random.default_rng(0)
    v = rng.standard_normal(n)
    np.testing.assert_allclose(p.A.matvec(v), A(v), rtol=0, atol=TOL["roundoff_operator"])
    assert p.is_operator and p.rank == m and p.norm_estimate.method == "stated"
    assert p.norm == 1.0


def test_certificate_on_a_partial_dct_at_n_1e5():
    p = instances.make("certified", seed=0, matrix="partial_dct", m=20000, n=100000, k=50)
    _check_operator_certificate(p)
    # cond(A_S) from the dense columns of the transform built here
    S = np.asarray(p.meta["support"])
    E = np.zeros((p.n, S.size))
    E[S, np.arange(S.size)] = 1.0
    AS = scipy.fft.dct(E, type=2, norm="ortho", axis=0)[p.meta["rows"]]
    assert p.meta["cond_AS"] == pytest.approx(np.linalg.cond(AS), rel=TOL["recorded"])


def test_certificate_on_a_partial_dct_at_n_1e6():
    p = instances.make("certified", seed=1, matrix="partial_dct", m=100000, n=1000000, k=20)
    _check_operator_certificate(p)


@pytest.mark.parametrize("seed", [0, 1, 3])
def test_operator_draws_are_redrawn_until_certified_and_bp_recovers(seed):
    # small and crowded: the minimum-norm certificate often falls short and is redrawn
    p = instances.make("certified", seed=seed, matrix="partial_dct", m=40, n=120, k=8)
    _check_operator_certificate(p)
    D = scipy.fft.dct(np.eye(120), axis=0, norm="ortho")[p.meta["rows"]]
    x = _bp_lp(D, p.y)
    assert rel(x, p.x_true) <= TOL["independent"]


def test_operator_redraw_count_and_determinism():
    p, q = (instances.make("certified", seed=3, matrix="partial_dct", m=40, n=120, k=8)
            for _ in range(2))
    assert p.meta["attempts"] == 21  # seed 3: 20 draws whose minimum-norm margin is < 0.05
    assert np.array_equal(p.meta["rows"], q.meta["rows"]) and p.hash == q.hash
    assert p.meta["certificate_w"].tobytes() == q.meta["certificate_w"].tobytes()
    noisy = instances.make("certified", seed=3, beta=0.1, matrix="partial_dct", m=40, n=120,
                           k=8)
    assert np.array_equal(noisy.meta["rows"], p.meta["rows"])
    assert noisy.y.tobytes() != p.y.tobytes()
    np.testing.assert_array_equal(noisy.y, noisy.b + noisy.noise)


def test_operator_matrix_is_real_only():
    with pytest.raises(InvalidParameter, match="'partial_dct' is real: complex must be false"):
        instances.make("certified", matrix="partial_dct", complex=True)
