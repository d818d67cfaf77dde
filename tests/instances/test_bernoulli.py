import numpy as np
import pytest

from benchharness import instances
from benchharness.errors import InvalidParameter

from ..tolerances import TOL

CASES = [dict(m=16, n=50, k=3), dict(m=25, n=80, k=5, signal="sign")]


@pytest.mark.parametrize("params", CASES)
def test_entries_are_plus_minus_one_over_sqrt_m(params):
    p = instances.make("bernoulli", seed=0, **params)
    m, n = params["m"], params["n"]
    assert p.shape == (m, n) and p.A.dtype == np.float64
    np.testing.assert_array_equal(np.abs(p.A), np.full((m, n), 1 / np.sqrt(m)))
    # entries exactly +-1/sqrt(m): a column's norm is a few roundings from 1
    np.testing.assert_allclose(np.linalg.norm(p.A, axis=0), 1.0, rtol=TOL["ulp"])
    assert 0.3 < np.mean(p.A > 0) < 0.7  # both signs, about equally often
    assert np.count_nonzero(p.x_true) == params["k"]
    np.testing.assert_allclose(p.b, p.A @ p.x_true, rtol=0, atol=TOL["data"] * np.linalg.norm(p.b))


@pytest.mark.parametrize("params", CASES)
def test_deterministic_in_seed(params):
    p, q, r = (instances.make("bernoulli", seed=s, **params) for s in (9, 9, 10))
    assert p.A.tobytes() == q.A.tobytes() and p.y.tobytes() == q.y.tobytes()
    assert p.A.tobytes() != r.A.tobytes() and p.y.tobytes() != r.y.tobytes()


@pytest.mark.parametrize("params", CASES)
def test_noise_level_changes_only_the_noise(params):
    clean = instances.make("bernoulli", seed=4, **params)
    noisy = instances.make("bernoulli", seed=4, beta=0.05, **params)
    assert clean.A.tobytes() == noisy.A.tobytes()
    assert clean.x_true.tobytes() == noisy.x_true.tobytes()
    assert clean.y.tobytes() != noisy.y.tobytes()
    np.testing.assert_array_equal(noisy.y, noisy.b + noisy.noise)


@pytest.mark.parametrize(
    ("params", "message"),
    [(dict(m=50, n=50), "m < n"), (dict(k=0), "k must be"), (dict(signal="x"), "signal")],
)
def test_bad_parameters(params, message):
    with pytest.raises(InvalidParameter, match=message):
        instances.make("bernoulli", **params)
