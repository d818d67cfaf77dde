"""instances._common: the paper's noise model, measured to a tolerance that sees a factor sqrt(2).

``e`` has standard deviation ``sd = beta ||b|| / sqrt(m)`` per entry, so ``E||e||^2 =
beta^2 ||b||^2`` exactly, real or complex (circular: real and imaginary parts of variance
``sd^2 / 2`` each). The sample mean of ``|e_i|^2 / sd^2`` over N entries has standard
deviation ``sqrt(2 / N)`` (real) or ``1 / sqrt(N)`` (complex); at N = 2 * 10^5 that is
0.3 % or 0.2 %, so a tolerance of 2 % is six sigma or more and still a tenth of the 50 %
(a factor 2 in variance, sqrt(2) in norm) that a wrongly scaled complex noise would give.
"""

from __future__ import annotations

import numpy as np
import pytest

from benchharness import instances
from benchharness.instances._common import add_noise

M, DRAWS, BETA = 4000, 50, 0.03
RTOL = 0.02


def _b(cplx: bool) -> np.ndarray:
    rng = np.random.default_rng(7)
    b = rng.standard_normal(M)
    return b + 1j * rng.standard_normal(M) if cplx else b


@pytest.mark.parametrize("cplx", [False, True])
def test_noise_energy_is_beta_squared_times_the_datas(cplx):
    b = _b(cplx)
    rng = np.random.default_rng(11)
    sd2 = (BETA * np.linalg.norm(b)) ** 2 / M
    e = np.concatenate([add_noise(b, BETA, rng)[1] for _ in range(DRAWS)])
    assert np.iscomplexobj(e) is cplx
    assert np.mean(np.abs(e) ** 2) / sd2 == pytest.approx(1.0, rel=RTOL)
    if cplx:  # circular: half the variance in each part, the parts uncorrelated
        assert np.mean(e.real**2) / sd2 == pytest.approx(0.5, rel=RTOL)
        assert np.mean(e.imag**2) / sd2 == pytest.approx(0.5, rel=RTOL)
        assert abs(np.mean(e.real * e.imag)) / sd2 < RTOL


def test_y_is_b_plus_e_and_zero_beta_is_exactly_no_noise():
    b = _b(True)
    y, e = add_noise(b, BETA, np.random.default_rng(0))
    np.testing.assert_array_equal(y, b + e)
    y, e = add_noise(b, 0.0, np.random.default_rng(0))
    assert not e.any() and np.array_equal(y, b)


@pytest.mark.parametrize("cplx", [False, True])
def test_a_family_noise_has_the_stated_energy_over_many_seeds(cplx):
    """Through a family (the path every instance takes): ``||e||^2 / (beta ||b||)^2``,
    averaged over 40 seeds of m = 200 (8000 entries, so 1.6 % or 1.1 % sigma; 6 % is four
    sigma and well inside the factor of 2 a wrong scaling gives)."""
    ratios = []
    for seed in range(40):
        p = instances.make("gaussian", seed=seed, m=200, n=250, k=5, beta=BETA, complex=cplx)
        ratios.append(np.linalg.norm(p.noise) ** 2 / (BETA * np.linalg.norm(p.b)) ** 2)
    assert np.mean(ratios) == pytest.approx(1.0, rel=0.06)

