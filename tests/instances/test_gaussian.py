import numpy as np
import pytest

from benchharness import instances
from benchharness.errors import InvalidParameter

from ..tolerances import TOL

CASES = [
    dict(m=20, n=60, k=4),
    dict(m=20, n=60, k=4, complex=True),
    dict(m=15, n=40, k=3, normalize=False, signal="sign"),
    dict(m=15, n=40, k=3, complex=True, signal="uniform"),
]


@pytest.mark.parametrize("params", CASES)
def test_shapes_dtype_and_data(params):
    p = instances.make("gaussian", seed=3, **params)
    m, n, k = params["m"], params["n"], params["k"]
    assert p.shape == (m, n)
    assert p.A.dtype == (np.complex128 if params.get("complex") else np.float64)
    assert np.count_nonzero(p.x_true) == k
    np.testing.assert_allclose(p.b, p.A @ p.x_true, rtol=0, atol=TOL["data"] * np.linalg.norm(p.b))
    np.testing.assert_array_equal(p.y, p.b)  # beta = 0: no noise at all
    assert not np.any(p.noise)
    assert p.meta["family"] == "gaussian" and p.meta["seed"] == 3


@pytest.mark.parametrize("params", CASES)
def test_column_normalization(params):
    p = instances.make("gaussian", seed=1, **params)
    norms = np.linalg.norm(p.A, axis=0)
    if params.get("normalize", True):
        np.testing.assert_allclose(norms, 1.0, rtol=TOL["roundoff"])
    else:  # entries N(0, 1/m): column norms scatter around 1
        assert np.ptp(norms) > 0.1


@pytest.mark.parametrize("params", CASES)
def test_deterministic_in_seed(params):
    p, q, r = (instances.make("gaussian", seed=s, **params) for s in (5, 5, 6))
    assert p.A.tobytes() == q.A.tobytes() and p.y.tobytes() == q.y.tobytes()
    assert p.hash == q.hash
    assert p.A.tobytes() != r.A.tobytes() and p.y.tobytes() != r.y.tobytes()


@pytest.mark.parametrize("params", CASES)
def test_noise_level_changes_only_the_noise(params):
    clean = instances.make("gaussian", seed=2, **params)
    noisy = instances.make("gaussian", seed=2, beta=0.1, **params)
    assert clean.A.tobytes() == noisy.A.tobytes()
    assert clean.x_true.tobytes() == noisy.x_true.tobytes()
    np.testing.assert_array_equal(noisy.y, noisy.b + noisy.noise)
    # the paper's model: sd = beta ||b|| / sqrt(m), so ||e|| is about beta ||b||
    ratio = np.linalg.norm(noisy.noise) / (0.1 * np.linalg.norm(noisy.b))
    assert 0.5 < ratio < 1.5


@pytest.mark.parametrize(
    ("params", "message"),
    [
        (dict(m=40, n=40), "m < n"),
        (dict(m=10, n=40, k=11), "k <= m"),
        (dict(m=0), "m must be a positive integer"),
        (dict(k=2.5), "k must be a positive integer"),
        (dict(signal="laplace"), "signal must be one of"),
        (dict(seed=-1), "seed must be a non-negative integer"),
        (dict(beta=-0.1), "beta"),
        (dict(sparsity=3), "no parameter 'sparsity'"),
    ],
)
def test_bad_parameters(params, message):
    with pytest.raises(InvalidParameter, match=message):
        instances.make("gaussian", **params)
