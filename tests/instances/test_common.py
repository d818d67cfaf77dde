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
from scipy.sparse.linalg import aslinearoperator

from benchharness import instances
from benchharness.errors import InvalidParameter
from benchharness.instances._common import add_noise, assemble, is_real, streams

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



@pytest.mark.parametrize("beta", [-0.1, float("nan"), float("inf")])
def test_a_negative_or_non_finite_noise_level_is_refused_by_name(beta):
    with pytest.raises(InvalidParameter) as info:
        add_noise(_b(False), beta, np.random.default_rng(0))
    assert str(info.value) == f"beta (noise level) must be >= 0, got {beta!r}"


def test_noise_at_beta_one_has_the_energy_of_the_data():
    """beta = 1 is noise as large as b (E||e||^2 = ||b||^2; sigma of the ratio sqrt(2/M))."""
    b = _b(False)
    e = add_noise(b, 1.0, np.random.default_rng(3))[1]
    assert (np.linalg.norm(e) / np.linalg.norm(b)) ** 2 == pytest.approx(1.0, abs=0.1)


@pytest.mark.parametrize("seed", [-1, True, 1.0, "3"])
def test_a_seed_that_is_not_a_non_negative_integer_is_refused(seed):
    with pytest.raises(InvalidParameter) as info:
        streams(seed)
    assert str(info.value) == f"seed must be a non-negative integer, got {seed!r}"


@pytest.mark.parametrize(("value", "real"), [
    (1, True), (0.5, True), (True, False), (float("nan"), False), ("1", False), (None, False)])
def test_a_real_parameter_is_a_finite_int_or_float_and_not_a_bool(value, real):
    assert is_real(value) is real


def test_assemble_computes_b_from_an_operator_and_records_beta():
    """b = A x_true by the operator's own product, y = b + e, and beta in the metadata."""
    A = np.random.default_rng(1).standard_normal((6, 9))
    x = np.zeros(9)
    x[[1, 4]] = (2.0, -1.0)
    p = assemble(aslinearoperator(A), x, beta=0.1, noise_rng=np.random.default_rng(2),
                 meta={"family": "hand"})
    np.testing.assert_allclose(p.b, 2.0 * A[:, 1] - A[:, 4], rtol=1e-14)
    np.testing.assert_array_equal(p.y, p.b + p.noise)
    assert p.meta == {"family": "hand", "beta": 0.1}
