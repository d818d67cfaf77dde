"""Soft thresholding: closed-form values, the phase of complex entries, the prox property,
and the methods' variant for positive thresholds (the same values, bit for bit)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from benchharness.algorithms import soft_threshold
from benchharness.algorithms.prox import expand_thresholds, soft_threshold_positive


def test_real_values_match_the_papers_three_cases():
    v = np.array([3.0, -3.0, 0.5, -0.5, 1.0, -1.0, 0.0])
    out = soft_threshold(v, 1.0)
    np.testing.assert_array_equal(out, [2.0, -2.0, 0.0, 0.0, 0.0, 0.0, 0.0])


def test_complex_keeps_the_phase_and_shrinks_the_modulus():
    phases = np.linspace(-np.pi, np.pi, 13)
    v = 3.0 * np.exp(1j * phases)
    out = soft_threshold(v, 1.25)
    np.testing.assert_allclose(np.abs(out), 1.75, rtol=1e-15)
    np.testing.assert_allclose(out / np.abs(out), v / np.abs(v), rtol=0, atol=1e-15)


def test_complex_zero_region_is_exactly_zero_and_zero_gives_no_warning():
    v = np.array([0.0, 0.3 + 0.4j, -0.5j, 0.5, -0.2, 1e-300 + 1e-300j], dtype=complex)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        out = soft_threshold(v, 0.5)
    assert out.dtype == np.complex128
    np.testing.assert_array_equal(out, np.zeros(6))


def test_complex_on_the_real_axis_equals_the_real_operator():
    v = np.linspace(-4, 4, 33)
    c = soft_threshold(v.astype(complex), 1.5)
    r = soft_threshold(v, 1.5)
    assert np.all(c.imag == 0)
    np.testing.assert_array_equal(c.real == 0, r == 0)  # the same zero region, exactly
    np.testing.assert_allclose(c.real, r, rtol=1e-15, atol=0)


@pytest.mark.parametrize("dtype", [float, complex])
def test_zero_threshold_is_the_identity(dtype):
    rng = np.random.default_rng(1)
    v = rng.standard_normal(50).astype(dtype)
    if dtype is complex:
        v = v + 1j * rng.standard_normal(50)
    v[::7] = 0
    np.testing.assert_array_equal(soft_threshold(v, 0.0), v)


@pytest.mark.parametrize("dtype", [float, complex])
def test_one_threshold_per_column(dtype):
    rng = np.random.default_rng(2)
    V = rng.standard_normal((40, 3)).astype(dtype)
    if dtype is complex:
        V = V + 1j * rng.standard_normal((40, 3))
    a = np.array([0.1, 0.7, 2.0])
    out = soft_threshold(V, a)
    for j in range(3):
        np.testing.assert_array_equal(out[:, j], soft_threshold(V[:, j], a[j]))


def _prox_objective(x, v, a):
    return a * np.abs(x) + 0.5 * np.abs(x - v) ** 2


finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)


@settings(max_examples=60, deadline=None, database=None)
@given(re=finite, im=finite, a=st.floats(0, 1e3, allow_nan=False),
       dre=st.floats(-1, 1), dim=st.floats(-1, 1), scale=st.floats(1e-6, 1))
def test_is_the_prox_of_the_modulus(re, im, a, dre, dim, scale):
    """eta_a(v) minimizes a|x| + |x - v|^2 / 2: no perturbation does better."""
    v = np.array([complex(re, im)])
    x = soft_threshold(v, a)
    d = scale * complex(dre, dim)
    best = _prox_objective(x, v, a)[0]
    other = _prox_objective(x + d, v, a)[0]
    assert other >= best - 1e-12 * max(1.0, abs(best))


@settings(max_examples=40, deadline=None, database=None)
@given(st.lists(st.tuples(finite, finite), min_size=2, max_size=2), st.floats(0, 100))
def test_is_nonexpansive(pair, a):
    u, v = (np.array([complex(*p)]) for p in pair)
    assert abs(soft_threshold(u, a) - soft_threshold(v, a))[0] <= abs(u - v)[0] * (1 + 1e-12)


def _hard_cases(dtype, rng):
    """(40, 3) entries around the thresholds: 0, |v| = a exactly, tiny, huge, random."""
    a = np.array([0.1, 0.7, 2.0])
    V = rng.standard_normal((40, 3)).astype(dtype)
    if dtype is complex:
        V = V + 1j * rng.standard_normal((40, 3))
    V[0] = 0
    V[1] = a  # on the threshold: exactly 0 comes back
    V[2] = -a
    V[3] = 1e-300
    V[4] = 1e300
    if dtype is complex:
        V[5] = a * np.exp(0.3j)  # |v| = a up to round-off
    return V, a


@pytest.mark.parametrize("dtype", [float, complex])
def test_positive_variant_equals_soft_threshold_bit_for_bit(dtype):
    V, a = _hard_cases(dtype, np.random.default_rng(3))
    ref = soft_threshold(V, a)
    full = expand_thresholds(a, V.shape[0])
    assert full.shape == V.shape and full.flags.c_contiguous
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no errstate needed: never a / 0
        for thresholds in (a, full):
            np.testing.assert_array_equal(soft_threshold_positive(V, thresholds), ref)
            np.testing.assert_array_equal(soft_threshold(V, thresholds), ref)
    for j in range(3):  # one column: the (1,) vector is kept as is
        assert expand_thresholds(a[j:j + 1], 40).shape == (1,)
        np.testing.assert_array_equal(
            soft_threshold_positive(V[:, j:j + 1], expand_thresholds(a[j:j + 1], 40)),
            ref[:, j:j + 1])


@pytest.mark.parametrize("dtype", [float, complex])
@pytest.mark.parametrize("positive", [False, True])
def test_out_may_be_the_input(dtype, positive):
    V, a = _hard_cases(dtype, np.random.default_rng(4))
    ref = soft_threshold(V, a)
    fn = soft_threshold_positive if positive else soft_threshold
    W = V.copy()
    got = fn(W, a, out=W)
    assert got is W
    np.testing.assert_array_equal(W, ref)
    other = np.empty_like(V)
    assert fn(V, a, out=other) is other
    np.testing.assert_array_equal(other, ref)
