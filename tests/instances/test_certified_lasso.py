import numpy as np
import pytest
import scipy.fft

from benchharness import instances
from benchharness.errors import InvalidParameter

from ..tolerances import TOL, rel

CASES = [
    dict(m=40, n=120, k=8, lam=0.1),
    dict(m=40, n=120, k=3, lam=2.0, dynamic_range="high"),
    dict(m=30, n=80, k=7, lam=0.05, complex=True),
]


def _lasso_objective(p, x, lam):
    return lam * np.sum(np.abs(x)) + 0.5 * np.linalg.norm(p.A @ x - p.y) ** 2


@pytest.mark.parametrize("params", CASES)
def test_planted_signal_satisfies_the_lasso_kkt_conditions(params):
    p = instances.make("certified_lasso", seed=0, **params)
    lam = params["lam"]
    x = p.x_true
    S = np.flatnonzero(x)
    off = np.setdiff1d(np.arange(p.n), S)
    g = p.A.conj().T @ (p.y - p.A @ x)
    np.testing.assert_allclose(g[S], lam * x[S] / np.abs(x[S]), rtol=0, atol=TOL["kkt"] * lam)
    assert np.max(np.abs(g[off])) < lam
    assert np.max(np.abs(g[off])) == pytest.approx(lam * (1 - p.meta["certificate_margin"]),
                                                   rel=TOL["recorded"])
    assert p.meta["lam"] == p.meta["tau"] == lam
    assert p.meta["alpha"] == pytest.approx(lam / np.max(np.abs(p.A.conj().T @ p.y)),
                                            rel=TOL["roundoff"])
    assert 0 < p.meta["alpha"] < 1


@pytest.mark.parametrize("params", CASES)
def test_no_nearby_point_does_better(params):
    # A perturbation oracle independent of the KKT algebra: the objective only grows.
    p = instances.make("certified_lasso", seed=1, **params)
    lam = params["lam"]
    best = _lasso_objective(p, p.x_true, lam)
    rng = np.random.default_rng(0)
    for scale in (1e-6, 1e-4, 1e-2):
        for _ in range(20):
            d = rng.standard_normal(p.n)
            if params.get("complex"):
                d = d + 1j * rng.standard_normal(p.n)
            assert _lasso_objective(p, p.x_true + scale * d, lam) > best


@pytest.mark.parametrize("params", CASES)
def test_fields_and_determinism(params):
    p, q = (instances.make("certified_lasso", seed=2, **params) for _ in range(2))
    np.testing.assert_allclose(p.b, p.A @ p.x_true, rtol=0, atol=TOL["data"] * np.linalg.norm(p.b))
    assert not np.any(p.noise)
    np.testing.assert_allclose(p.y, p.b + params["lam"] * p.meta["certificate_w"], rtol=0,
                               atol=TOL["ulp"] * np.linalg.norm(p.y))
    assert p.A.tobytes() == q.A.tobytes() and p.y.tobytes() == q.y.tobytes()
    # the same draws as the certified family
    c = instances.make("certified", seed=2, **{k: v for k, v in params.items() if k != "lam"})
    assert c.A.tobytes() == p.A.tobytes() and c.x_true.tobytes() == p.x_true.tobytes()
    other = instances.make("certified_lasso", seed=3, **params)
    assert other.A.tobytes() != p.A.tobytes()
    noisy = instances.make("certified_lasso", seed=2, beta=0.05, **params)
    assert noisy.A.tobytes() == p.A.tobytes() and noisy.x_true.tobytes() == p.x_true.tobytes()
    np.testing.assert_allclose(noisy.y, p.y + noisy.noise, rtol=0,
                               atol=TOL["ulp"] * np.linalg.norm(p.y))
    assert np.linalg.norm(noisy.noise) > 0


@pytest.mark.parametrize(("lam", "message"), [(0.0, "lam must be a positive"),
                                              (-1.0, "lam must be a positive"),
                                              (float("nan"), "lam must be a positive"),
                                              ("0.1", "lam must be a positive")])
def test_bad_lambda(lam, message):
    with pytest.raises(InvalidParameter, match=message):
        instances.make("certified_lasso", lam=lam)


@pytest.mark.parametrize("params", [dict(m=40, n=120, k=8, alpha=0.3),
                                    dict(m=30, n=80, k=5, alpha=0.05, complex=True),
                                    dict(m=40, n=120, k=3, alpha=0.8, dynamic_range="high")])
def test_alpha_gives_the_lam_a_case_hits(params):
    p = instances.make("certified_lasso", seed=1, **params)
    lam = p.meta["lam"]
    # a case's cell at this alpha runs at tau = alpha ||A^* y||_inf: lam, to round-off
    assert float(p.tau(params["alpha"])) == pytest.approx(lam, rel=TOL["roundoff"])
    assert p.meta["alpha"] == pytest.approx(params["alpha"], rel=TOL["roundoff"])
    # ... where the planted x satisfies the LASSO optimality condition strictly
    g = p.A.conj().T @ (p.y - p.A @ p.x_true)
    S = np.flatnonzero(p.x_true)
    np.testing.assert_allclose(g[S], lam * p.x_true[S] / np.abs(p.x_true[S]), rtol=0,
                               atol=TOL["kkt"] * lam)
    assert np.max(np.abs(np.delete(g, S))) < lam
    # the same draws as the lam route: only y's lam w term depends on how lam was given
    by_lam = instances.make("certified_lasso", seed=1, lam=lam,
                            **{k: v for k, v in params.items() if k != "alpha"})
    assert by_lam.A.tobytes() == p.A.tobytes()
    np.testing.assert_allclose(by_lam.y, p.y, rtol=TOL["roundoff"])


def test_alpha_route_truth_is_the_planted_minimizer():
    import benchharness as bh

    p = instances.make("certified_lasso", seed=0, m=40, n=120, k=6, alpha=0.2)
    [t] = bh.truth.lasso(p, [p.tau(0.2)], cache=False)
    assert t.status == "certified", t.message
    assert rel(t.x, p.x_true) <= TOL["planted"]


@pytest.mark.parametrize(("kwargs", "message"), [
    (dict(alpha=0.0), "alpha must be a number in"), (dict(alpha=1.0), "alpha must be a number in"),
    (dict(alpha="0.1"), "alpha must be a number in"),
    (dict(alpha=0.1, lam=0.1), "give lam or alpha, not both"),
])
def test_bad_alpha(kwargs, message):
    with pytest.raises(InvalidParameter, match=message):
        instances.make("certified_lasso", **kwargs)


@pytest.mark.parametrize(("size", "lam", "alpha"),
                         [((40, 120, 3), 0.1, None), ((20000, 100000, 50), None, 0.3)])
def test_on_a_partial_dct_operator_kkt_with_a_transform_built_here(size, lam, alpha):
    m, n, k = size
    p = instances.make("certified_lasso", seed=0, matrix="partial_dct", m=m, n=n, k=k,
                       lam=lam, alpha=alpha)
    rows = p.meta["rows"]

    def A(x):
        return scipy.fft.dct(x, type=2, norm="ortho")[rows]

    def At(r):
        full = np.zeros(n)
        full[rows] = r
        return scipy.fft.idct(full, type=2, norm="ortho")

    lam = p.meta["lam"]
    x = p.x_true
    S = np.flatnonzero(x)
    np.testing.assert_allclose(p.b, A(x), rtol=0,
                               atol=TOL["roundoff_operator"] * np.linalg.norm(p.b))
    g = At(p.y - A(x))
    np.testing.assert_allclose(g[S], lam * np.sign(x[S]), rtol=0, atol=TOL["kkt"] * lam)
    off = np.delete(np.abs(g), S)
    assert off.max() < lam
    assert off.max() == pytest.approx(lam * (1 - p.meta["certificate_margin"]), rel=TOL["recorded"])
    assert p.meta["alpha"] == pytest.approx(lam / np.max(np.abs(At(p.y))), rel=TOL["roundoff"])
    if alpha is not None:
        assert p.meta["alpha"] == pytest.approx(alpha, rel=TOL["roundoff"])
    assert p.is_operator and p.norm == 1.0 and p.rank == m
    # the same draws as the certified family
    c = instances.make("certified", seed=0, matrix="partial_dct", m=m, n=n, k=k)
    assert np.array_equal(c.meta["rows"], rows) and c.x_true.tobytes() == x.tobytes()
