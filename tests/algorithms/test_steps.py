"""The step rules: GeLMA's (dt, scale) rule derived, shown sharp, and scale invariant; 1/L."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

import benchharness as bh
from benchharness.algorithms import StepSizeWarning, gelma
from benchharness.algorithms.steps import GELMA_DT, GELMA_MARGIN, gelma_stability, gelma_step

from .conftest import rel


def _block(dt: float, sigma: float) -> np.ndarray:
    """GeLMA's error map on one singular value sigma of c A_S (steps.gelma_step Notes)."""
    return np.array([[1 - dt * sigma**2, dt * sigma], [-dt * sigma, 1.0]])


@pytest.mark.parametrize("dt", [0.05, 0.25, 0.5, 0.75, 0.95, 1.05, 1.5, 3.0])
def test_stability_region_matches_the_spectral_radius(dt):
    """dt < 1 and dt sigma^2 (1 - dt/2) < 2  <=>  both eigenvalues inside the unit circle."""
    for sigma in np.geomspace(1e-3, 30, 400):
        rho = max(abs(np.linalg.eigvals(_block(dt, sigma))))
        predicted = dt < 1 and gelma_stability(dt, sigma) < 1
        if abs(gelma_stability(dt, sigma) - 1) < 1e-3:
            continue  # on the boundary itself rho = 1
        assert (rho < 1) == predicted, (dt, sigma, rho)


def test_dt_one_is_marginal_for_every_singular_value():
    """At dt = 1 the determinant is 1: no mode decays, whatever the scaling."""
    for sigma in (1e-5, 1e-2, 0.5, 1.0, 1.9):
        assert np.linalg.det(_block(1.0, sigma)) == pytest.approx(1.0, abs=1e-15)


def test_default_step_is_half_and_uses_ninety_percent_of_the_bound():
    s = gelma_step(3.3e-5)
    assert s.dt == GELMA_DT == 0.5
    assert s.stability == pytest.approx(GELMA_MARGIN)
    assert s.scaled_norm == pytest.approx(math.sqrt(4.8))
    assert s.primal_step == pytest.approx(s.scale**2 * 0.5)
    assert s.stable


@pytest.mark.parametrize("kwargs", [dict(dt=1.0), dict(dt=1.1), dict(dt=0.5, scale=10.0)])
def test_steps_outside_the_region_warn(kwargs):
    with pytest.warns(StepSizeWarning, match="outside the stable region"):
        assert not gelma_step(1.0, **kwargs).stable


def _support_carries_the_norm() -> bh.Problem:
    """A = [2Q, C] with Q orthogonal 20 x 20 and C small: the BP solution is supported on
    the 2Q block (certificate ||C^T w||_inf ~ 0.1), whose norm is ||A|| to 0.4 %."""
    rng = np.random.default_rng(0)
    B = 2.0 * np.linalg.qr(rng.standard_normal((20, 20)))[0]
    C = rng.standard_normal((20, 20))
    C *= 0.1 / np.linalg.norm(C, axis=0)
    xs = rng.choice([-1.0, 1.0], 20) * rng.uniform(1, 2, 20)
    w = np.linalg.solve(B.T, np.sign(xs))
    assert np.max(np.abs(C.T @ w)) < 0.2  # x is the unique BP solution
    A = np.hstack([B, C])
    x = np.concatenate([xs, np.zeros(20)])
    return bh.Problem(A, A @ x, x_true=x)


def _scale_at(problem: bh.Problem, dt: float, fraction: float) -> float:
    return math.sqrt(2 * fraction / (dt * (1 - dt / 2))) / problem.norm


@pytest.mark.parametrize("dt", [0.25, 0.5, 0.75])
def test_the_bound_is_sharp_when_the_support_carries_the_norm(dt):
    p = _support_carries_the_norm()
    taus = p.tau([0.5, 2.0, 20.0])
    inside = gelma(p, taus, dt=dt, scale=_scale_at(p, dt, 0.95), max_iter=1000, tol=0)
    for t in inside:
        assert rel(t.x, p.x_true) <= 1e-6
    with pytest.warns(StepSizeWarning):
        outside = gelma(p, taus, dt=dt, scale=_scale_at(p, dt, 1.05), max_iter=1000, tol=0)
    for t in outside:  # the top mode grows; the threshold keeps it bounded but far away
        assert rel(t.x, p.x_true) > 0.1


def test_dt_one_stalls_at_any_scale(gaussian):
    """Measured: 4e-2..3e-1 from x_bp after 1500 iterations at dt = 1, at each scale; dt =
    0.9 at the largest of them reaches 1e-6 in about 1100."""
    p = gaussian.problem
    taus = p.tau([0.5, 2.0])
    for scaled_norm in (0.5, 1.0, 1.5):  # dt ||cA||^2 (1 - dt/2) < 2 for all three
        with pytest.warns(StepSizeWarning):
            traces = gelma(p, taus, dt=1.0, scale=scaled_norm / p.norm, max_iter=1500, tol=0)
        assert all(rel(t.x, gaussian.x_bp) > 1e-2 for t in traces)
    ok = gelma(p, taus, dt=0.9, scale=1.5 / p.norm, max_iter=1500, tol=0)
    assert all(rel(t.x, gaussian.x_bp) < 1e-6 for t in ok)


def test_papers_rule_diverges_on_the_raw_imaging_matrix(imaging_problem):
    """dt = 0.9 / ||A|| ~ 2.7e4 on the raw matrix: detected, stopped, x stays finite."""
    p = imaging_problem
    with pytest.warns(StepSizeWarning, match=r"dt = 27\d\d\d"):
        traces = gelma(p, p.tau([0.5, 20.0]), dt=0.9 / p.norm, scale=1.0, max_iter=500,
                       tol=0)
    for t in traces:
        assert t.status == "diverged"
        assert t.iterations < 50
        assert np.all(np.isfinite(t.x))
        assert t.history["iteration"].iloc[-1] == t.iterations
        assert "diverged at iteration" in t.message


def test_default_is_scale_invariant(gaussian):
    """Scaling A and y by 1e-5 (the BP solution is unchanged) changes nothing but round-off."""
    p = gaussian.problem
    small = bh.Problem(p.A * 1e-5, p.y * 1e-5, x_true=p.x_true)
    a = gelma(p, p.tau([0.5, 20.0]), max_iter=400, tol=0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # and no step warning
        b = gelma(small, small.tau([0.5, 20.0]), max_iter=400, tol=0)
    for ta, tb in zip(a, b, strict=True):
        assert ta.alpha == pytest.approx(tb.alpha)
        assert tb.info["scaled_norm"] == pytest.approx(ta.info["scaled_norm"])
        np.testing.assert_allclose(tb.x, ta.x, rtol=0, atol=1e-9 * np.abs(ta.x).max())
