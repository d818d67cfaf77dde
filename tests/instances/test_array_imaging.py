import cmath
import json
import math

import numpy as np
import pytest
from scipy.optimize import linprog

from benchharness import instances
from benchharness.errors import InvalidParameter
from benchharness.instances import array_imaging as ai
from benchharness.problem import RANK_RTOL, RankDeficiencyWarning

from ..tolerances import TOL, rel

# A is numerically rank-deficient at every geometry here; one test asserts the warning.
pytestmark = pytest.mark.filterwarnings("ignore::benchharness.problem.RankDeficiencyWarning")


@pytest.fixture(scope="module")
def default():
    return instances.make("array_imaging")


def test_default_shape_dtype_and_scale(default):
    p = default
    assert p.shape == (100, 1681) and p.A.dtype == np.complex128
    assert p.meta["params"]["preset"] == "fig1_four"
    assert np.max(np.abs(p.A)) < 1e-6  # raw, unscaled Green's functions
    assert p.singular_values[0] == pytest.approx(3.2849e-5, rel=1e-4)  # quoted to 5 digits
    assert np.all(p.x_true.imag == 0) and np.all(p.x_true.real >= 0)
    np.testing.assert_allclose(p.b, p.A @ p.x_true, rtol=0, atol=TOL["data"] * np.linalg.norm(p.b))
    np.testing.assert_array_equal(p.y, p.b)
    json.dumps(p.meta)  # metadata stays JSON-friendly


def _green(x, y):
    r = math.dist(x, y)
    return cmath.exp(-2j * math.pi * r) / (4 * math.pi * r)


@pytest.mark.parametrize(("i", "j"), [(7, 31), (0, 0), (40, 40), (20, 20)])
def test_a_column_by_hand(default, i, j):
    # The documented geometry: element p at (p - 49.5, 0), source element 50 at (0.5, 0);
    # pixel (i, j) at (j - 20, 120 + i - 20); column i*41 + j.
    y = (j - 20.0, 100.0 + i)
    source = (0.5, 0.0)
    expected = [_green((p - 49.5, 0.0), y) * _green(y, source) for p in range(100)]
    np.testing.assert_allclose(default.A[:, i * 41 + j], expected, rtol=TOL["roundoff"], atol=0)
    assert default.meta["source_element"] == 50
    assert default.meta["source_position"] == [0.5, 0.0]


def test_reciprocity_of_the_green_function(default):
    rng = np.random.default_rng(0)
    x, y = rng.uniform(-50, 150, (2, 30, 2))
    np.testing.assert_array_equal(ai.green(x, y), ai.green(y, x))
    np.testing.assert_allclose(ai.green(x[0], y[0]), _green(x[0], y[0]), rtol=TOL["roundoff"])
    # so the source row of A is G0(x_s, y_j)^2
    pixels = ai.pixel_coordinates(default)
    np.testing.assert_allclose(default.A[50], ai.green([0.5, 0.0], pixels) ** 2,
                               rtol=TOL["roundoff"])


def test_odd_array_illuminates_from_the_exact_centre():
    p = instances.make("array_imaging", n_transducers=41, grid=25)
    assert p.meta["source_element"] == 20 and p.meta["source_position"] == [0.0, 0.0]


@pytest.mark.parametrize(("preset", "count"), [("fig1_three", 3), ("fig1_six", 6),
                                               ("fig1_four", 4)])
def test_presets(preset, count):
    p = instances.make("array_imaging", preset=preset)
    config = p.meta["scatterers"]
    assert len(config) == count == np.count_nonzero(p.x_true)
    rho = [c[2] for c in config]
    assert min(rho) > 0 and len(set(rho)) == count  # positive, all different
    img = ai.image(p, p.x_true.real)
    for i, j, r in config:
        assert img[i, j] == r
    # well separated: distinct columns at least 3 apart, or 10 apart in range
    for a in range(count):
        for b in range(a):
            (ia, ja, _), (ib, jb, _) = config[a], config[b]
            assert abs(ja - jb) >= 3 or abs(ia - ib) >= 10


def test_default_preset_is_the_unique_bp_solution(default):
    """The paper's claim (noiseless, Fig. 1): BP recovers the configuration exactly.

    Real-x BP as an LP in whitened form: with [Re A; Im A] = U S V^T truncated at 1e-8,
    the constraints V_r^T x = S_r^{-1} U_r^T [Re y; Im y] have orthonormal rows, which
    HiGHS handles (on the raw stacked rows it stops at a non-optimal point).
    """
    p = default
    Ar = np.vstack([p.A.real, p.A.imag])
    yr = np.concatenate([p.y.real, p.y.imag])
    U, s, Vt = np.linalg.svd(Ar, full_matrices=False)
    r = int(np.count_nonzero(s > 1e-8 * s[0]))
    B, c = Vt[:r], (U[:, :r].T @ yr) / s[:r]
    n = p.n
    res = linprog(np.ones(2 * n), A_eq=np.hstack([B, -B]), b_eq=c, bounds=(0, None),
                  method="highs")
    assert res.status == 0
    x = res.x[:n] - res.x[n:]
    xt = p.x_true.real
    assert rel(x, xt) <= TOL["independent"]


#: Singular values of the default geometry above ``rtol * s_max``, by grid spacing h.
SIGNIFICANT = {
    (1.0, 1e-6): 55, (1.0, 1e-8): 59, (1.0, 1e-10): 63, (1.0, 1e-12): 67,
    (0.5, 1e-6): 34, (0.5, 1e-8): 37, (0.5, 1e-10): 41, (0.5, 1e-12): 44,
}


@pytest.mark.parametrize("h", [1.0, 0.5])
def test_significant_singular_values(h):
    s = instances.make("array_imaging", h=h).singular_values
    for (hh, rtol), count in SIGNIFICANT.items():
        if hh == h:
            assert np.count_nonzero(s > rtol * s[0]) == count, rtol


def test_rank_deficiency_is_reported():
    expected = SIGNIFICANT[(1.0, RANK_RTOL)]
    with pytest.warns(RankDeficiencyWarning, match=f"{expected} of 100"):
        p = instances.make("array_imaging")
    assert p.rank == expected


def test_normalize_gives_unit_columns(default):
    p = instances.make("array_imaging", normalize=True)
    np.testing.assert_allclose(np.linalg.norm(p.A, axis=0), 1.0, rtol=TOL["roundoff"])
    np.testing.assert_allclose(p.A, default.A / np.linalg.norm(default.A, axis=0), rtol=TOL["ulp"])
    assert p.x_true.tobytes() == default.x_true.tobytes()


def test_pixel_order_and_coordinates(default):
    xy = ai.pixel_coordinates(default)
    assert xy.shape == (1681, 2)
    i, j = 3, 17
    np.testing.assert_array_equal(xy[i * 41 + j], [j - 20.0, 100.0 + i])
    img = ai.image(default, np.arange(1681))
    assert img[i, j] == i * 41 + j
    with pytest.raises(InvalidParameter, match=r"shape \(1681,\)"):
        ai.image(default, np.zeros(100))
    p = instances.make("array_imaging", grid=25, h=0.5, distance=60.0)
    np.testing.assert_array_equal(ai.pixel_coordinates(p)[0], [-6.0, 54.0])


def test_explicit_scatterers():
    config = [[0, 0, 2.0], [30, 5, 0.5]]
    p = instances.make("array_imaging", scatterers=config)
    assert p.meta["configuration"] == "explicit" and p.meta["params"]["preset"] is None
    assert p.meta["support"] == [0, 30 * 41 + 5]
    np.testing.assert_array_equal(p.x_true[[0, 1235]].real, [2.0, 0.5])


def test_random_scatterers():
    kw = dict(n_scatterers=8, reflectivity=(0.5, 2.0), min_separation=6)
    p, q, r = (instances.make("array_imaging", seed=s, **kw) for s in (1, 1, 2))
    config = p.meta["scatterers"]
    assert len(config) == 8 and p.meta["configuration"] == "random"
    assert all(0.5 <= c[2] <= 2.0 for c in config)
    for a in range(8):
        for b in range(a):
            assert math.dist(config[a][:2], config[b][:2]) >= 6
    assert p.y.tobytes() == q.y.tobytes() and p.A.tobytes() == q.A.tobytes()
    assert p.y.tobytes() != r.y.tobytes() and p.A.tobytes() == r.A.tobytes()


def test_tiny_noise_changes_only_the_noise(default):
    # The matrix does not depend on the seed; the scatterers (random ones) and noise do.
    noisy = instances.make("array_imaging", beta=1e-7)
    assert noisy.A.tobytes() == default.A.tobytes()
    assert noisy.x_true.tobytes() == default.x_true.tobytes()
    assert noisy.y.tobytes() != default.y.tobytes()
    np.testing.assert_array_equal(noisy.y, noisy.b + noisy.noise)
    assert np.linalg.norm(noisy.noise) == pytest.approx(1e-7 * np.linalg.norm(noisy.b), rel=0.5)


def test_paper_noise_level_builds_and_records_what_lies_outside_the_range():
    clean = instances.make("array_imaging")
    p = instances.make("array_imaging", beta=0.05)
    assert p.noise is not None
    assert clean.outside_range < 1e-9
    # 37 of 100 directions are not significant: about sqrt(37/100) of the noise is there
    assert 0.2 * 0.05 < p.outside_range < 0.05


@pytest.mark.parametrize(
    ("params", "message"),
    [
        (dict(preset="fig2"), "unknown preset 'fig2'"),
        (dict(preset="fig2", n_scatterers=3), "unknown preset 'fig2'"),
        (dict(grid=19), "needs grid >= 21"),
        (dict(distance=10.0), "image window reaches the array"),
        (dict(n_transducers=1), "n_transducers must be an integer >= 2"),
        (dict(n_transducers=2000, grid=41), "fewer transducers than pixels"),
        (dict(h=0.0), "h must be a positive length"),
        (dict(spacing=-1.0), "spacing must be a positive length"),
        (dict(scatterers=[[0, 41, 1.0]]), "cross-range index must be an integer in 0..40"),
        (dict(scatterers=[[1, 1, -1.0]]), "reflectivity must be a positive real"),
        (dict(scatterers=[[1, 1, 1.0], [1, 1, 2.0]]), "share a grid point"),
        (dict(scatterers=[[1, 1]]), r"must be \(range index"),
        (dict(scatterers=[]), "scatterers is empty"),
        (dict(scatterers=[[1, 1, 1.0]], n_scatterers=2), "not both"),
        (dict(n_scatterers=0), "n_scatterers must be a positive integer"),
        (dict(n_scatterers=2, reflectivity=(2.0, 1.0)), "0 < low <= high"),
        (dict(n_scatterers=50, min_separation=12), "could not place 50 scatterers"),
        (dict(normalize="yes"), "normalize must be true or false"),
        (dict(reflectivity=5.0), r"reflectivity must be a range \(low, high\)"),
        (dict(min_separation=0.5), "min_separation must be >= 1"),
    ],
)
def test_bad_parameters(params, message):
    with pytest.raises(InvalidParameter, match=message):
        instances.make("array_imaging", **params)
