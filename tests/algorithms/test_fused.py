"""The compiled route against numpy's passes (benchharness.algorithms.fused): large
iterates, and small ones where the compiled step is numpy's bit for bit."""

from __future__ import annotations

import functools
from dataclasses import replace

import numpy as np
import pytest

from benchharness.algorithms import fused
from benchharness.algorithms.prox import expand_thresholds, gradient_step, soft_threshold_positive

from ..tolerances import TOL

N = fused.FUSED_MIN_ROWS + 3  # the compiled route, and a length no vector width divides


def _draw(rng, shape, cplx):
    v = rng.standard_normal(shape)
    return v + 1j * rng.standard_normal(shape) if cplx else v


def _numpy_step(X, mu, G, a, D=None, beta=0.0):
    """The route below FUSED_MIN_ROWS, spelled out: x_k + beta (x_k - x_{k-1}) for FISTA,
    then the gradient step and the threshold, each a numpy pass."""
    B = X if D is None else D * beta + X
    return soft_threshold_positive(gradient_step(B, mu, G.copy()), a)


@pytest.mark.parametrize("k", [1, 3])
@pytest.mark.parametrize("momentum", [False, True])
def test_real_step_is_numpys_bit_for_bit_non_finite_values_included(k, momentum):
    rng = np.random.default_rng(1)
    X, G, D = (_draw(rng, (N, k), False) for _ in range(3))
    X[::7] = np.nan
    G[3::11] = np.inf
    G[5::13] = -np.inf
    X[::17] = 0.0  # and entries the threshold sends to exactly 0
    mu = 0.7 if k == 1 else np.linspace(0.5, 1.5, k)
    a = expand_thresholds(np.linspace(0.3, 1.2, k), N)  # (1,) or (N, k)
    with np.errstate(invalid="ignore"):
        expected = _numpy_step(X, mu, G, a, D if momentum else None, 0.4)
    got = fused.threshold_step(X, mu, G.copy(), a, D=D.copy() if momentum else None,
                               beta=0.4)
    assert got.tobytes() == expected.tobytes()
    assert np.isnan(got[np.isnan(X)]).all() and np.count_nonzero(got == 0) > N // 20


@pytest.mark.parametrize("k", [1, 3])
@pytest.mark.parametrize("momentum", [False, True])
def test_complex_step_is_numpys_bit_for_bit_where_the_modulus_is(k, momentum):
    """The compiled modulus is numpy's formula: bit for bit where small_route says so
    (the machines numpy forms it with a fused multiply-add on, and those without);
    elsewhere the entries agree to an ulp of |v|, and the zeros (|v| <= a) are the same
    entries."""
    rng = np.random.default_rng(2)
    X, G, D = (_draw(rng, (N, k), True) for _ in range(3))
    mu = np.linspace(0.5, 1.5, k)
    a = np.linspace(0.6, 1.2, k)
    expected = _numpy_step(X, mu, G, expand_thresholds(a, N), D if momentum else None, 0.4)
    got = fused.threshold_step(X, mu, G.copy(), a, D=D.copy() if momentum else None,
                               beta=0.4)
    if fused.small_route():
        assert got.tobytes() == expected.tobytes()
    # an ulp of |v| moves eta(v) = v (1 - a / |v|) by about an ulp of v itself
    v = gradient_step(X if not momentum else D * 0.4 + X, mu, G.copy())
    assert np.all(np.abs(got - expected) <= TOL["ulp"] * np.abs(v))
    assert np.array_equal(got == 0, expected == 0)
    assert 0 < np.count_nonzero(got == 0) < got.size


def test_the_compiled_modulus_is_numpys_on_special_values():
    """Infinities (also with a NaN part), NaNs, zeros of either sign, subnormal and huge
    parts, one part zero: the modulus of numpy's complex absolute, NaN for NaN."""
    kernels = fused._kernels()
    inf, nan = np.inf, np.nan
    parts = [0.0, -0.0, 5e-324, -2.5e-310, 1e-300, 1.0, -3.0, 1e300, -1.7e308, inf, -inf, nan]
    v = np.array([complex(re, im) for re in parts for im in parts])
    rng = np.random.default_rng(4)
    v = np.concatenate([v, rng.standard_normal(999) + 1j * rng.standard_normal(999)])
    got = np.array([kernels.modulus(z.real, z.imag) for z in v])
    expected = np.abs(v)
    if fused.small_route():
        assert got.tobytes() == np.where(np.isnan(expected), got, expected).tobytes()
    np.testing.assert_allclose(got, expected, rtol=TOL["ulp"])
    assert np.array_equal(np.isnan(got), np.isnan(expected))


@pytest.mark.parametrize("complex_data", [False, True])
def test_small_iterates_take_the_compiled_step_with_numpys_iterates(
        gaussian, imaging_problem, complex_data, monkeypatch):
    """ISTA, FISTA and GeLMA (both step rules) on small problems: the compiled step gives
    the iterates of numpy's passes bit for bit, and so the same histories (measured
    alike; small_route holding: this machine's numpy forms the modulus as the compiled
    loop does)."""
    from benchharness.algorithms import fista, gelma, ista

    if not fused.small_route():
        pytest.skip("numpy forms the complex modulus otherwise on this machine")
    p = imaging_problem if complex_data else gaussian.problem
    taus = p.tau([0.5, 5.0])
    calls = []
    compiled = fused._compiled_step
    monkeypatch.setattr(fused, "_compiled_step", lambda *a: calls.append(1) or compiled(*a))
    methods = (gelma, functools.partial(gelma, step_rule="whole_matrix"), ista, fista)

    def runs():
        return [t for fn in methods for t in fn(p, taus, max_iter=300, tol=1e-10,
                                                references={"x_bp": p.x_true})]

    on = runs()
    assert len(calls) >= sum(t.iterations for t in on) // 2  # every step, two columns each
    monkeypatch.setattr(fused, "small_route", lambda: False)
    off = runs()
    for a, b in zip(off, on, strict=True):
        assert (b.iterations, b.status) == (a.iterations, a.status)
        assert b.x.tobytes() == a.x.tobytes()
        assert b.history.equals(a.history) and b.first_reached == a.first_reached


def test_what_the_compiled_route_does_not_take_goes_through_numpy(monkeypatch):
    """Fewer rows (where small_route does not hold), another layout or dtype: numpy's
    passes, the same values."""
    monkeypatch.setattr(fused, "small_route", lambda: False)
    rng = np.random.default_rng(3)
    for X in (_draw(rng, (100, 2), False),
              np.asfortranarray(_draw(rng, (N, 2), False)),
              _draw(rng, (N, 2), False).astype(np.float32)):
        assert not fused.takes_fused(X)
        G = np.ones_like(X)
        a = np.asarray([0.5, 0.8], dtype=X.dtype)
        expected = soft_threshold_positive(gradient_step(X, 0.5, G.copy()), a)
        assert np.array_equal(fused.threshold_step(X, 0.5, G.copy(), a), expected)


@pytest.mark.parametrize("cplx", [False, True])
@pytest.mark.parametrize("k", [1, 3])
def test_scan_counts_sums_and_distances_as_numpy(cplx, k):
    """Nonzeros, l1 norms and distances to a sparse (n,) and a dense (n, k) reference,
    the rows of the reference's support at both ends of the column included."""
    rng = np.random.default_rng(4)
    X = _draw(rng, (N, k), cplx)
    X[rng.random((N, k)) < 0.9] = 0
    sparse = np.zeros(N, dtype=X.dtype)
    sparse[[0, 5, 77, N - 1]] = _draw(rng, 4, cplx)
    dense = _draw(rng, (N, k), cplx)
    rows = np.arange(N)  # the union of the supports: every row (dense is dense)
    values = np.stack([np.broadcast_to(sparse[:, None], (N, k)), dense], axis=1)
    cols = np.arange(k)
    count, l1, err2 = fused.scan_columns(X, rows, values, cols)
    assert count.tolist() == np.count_nonzero(X, axis=0).tolist()
    np.testing.assert_allclose(l1, np.abs(X).sum(axis=0), rtol=TOL["sum_order"])
    for i, ref in enumerate((sparse[:, None], dense)):
        np.testing.assert_allclose(np.sqrt(err2[i]), np.linalg.norm(X - ref, axis=0),
                                   rtol=TOL["sum_order"])
    # the sparse reference alone, on its own rows: the segments between them
    rows = np.flatnonzero(sparse)
    count, l1, err2 = fused.scan_columns(X, rows, sparse[rows][:, None, None],
                                         np.zeros(k, dtype=np.int64))
    np.testing.assert_allclose(np.sqrt(err2[0]), np.linalg.norm(X - sparse[:, None], axis=0),
                               rtol=TOL["sum_order"])
    # live columns measured against their own column of a per-column reference
    live = np.asarray([k - 1])
    _, _, err2 = fused.scan_columns(np.ascontiguousarray(X[:, live]), np.arange(N),
                                    dense[:, None, :], live)
    np.testing.assert_allclose(np.sqrt(err2[0]),
                               np.linalg.norm(X[:, live] - dense[:, live], axis=0),
                               rtol=TOL["sum_order"])


@pytest.mark.parametrize("cplx", [False, True])
@pytest.mark.parametrize("k", [1, 3])
def test_a_scan_of_the_held_rows_is_the_scan_over_n(cplx, k):
    """An iterate zero off known rows (GeLMA's E): nonzeros, l1 norms and distances to
    a sparse and a per-column reference from those rows and the references' alone, as
    the scan over n gives them, the first and last row and reference rows held or not
    included; a nonzero left out of the held rows is missed (what the caller vouches
    for)."""
    rng = np.random.default_rng(8)
    X = _draw(rng, (N, k), cplx)
    X[rng.random((N, k)) < 0.99] = 0
    X[0, 0] = X[N - 1, k - 1] = 1.5
    held = [np.union1d(np.flatnonzero(X[:, j]), rng.choice(N, 40, replace=False))
            for j in range(k)]
    sparse = np.zeros(N, dtype=X.dtype)
    sparse[[0, 3, 77, held[0][5], N - 1]] = _draw(rng, 5, cplx)
    per_column = np.zeros((N, k), dtype=X.dtype)
    per_column[[3, 77, 500]] = _draw(rng, (3, k), cplx)
    rows = np.flatnonzero((sparse != 0) | np.any(per_column != 0, axis=1))
    values = np.stack([np.broadcast_to(sparse[rows][:, None], (rows.size, k)),
                       per_column[rows]], axis=1)
    cols = np.arange(k)
    expected = fused.scan_columns(X, rows, values, cols)
    got = fused.scan_held_columns(X, held, rows, values, cols)
    assert got[0].tolist() == expected[0].tolist() == np.count_nonzero(X, axis=0).tolist()
    np.testing.assert_allclose(got[1], expected[1], rtol=TOL["sum_order"])
    np.testing.assert_allclose(got[2], expected[2], rtol=TOL["sum_order"])
    missed = [np.setdiff1d(held[0], [np.flatnonzero(X[:, 0])[-2]])] + held[1:]
    assert fused.scan_held_columns(X, missed, rows, values, cols)[0][0] == expected[0][0] - 1


@pytest.mark.parametrize("cplx", [False, True])
def test_rows_above_a_threshold_outside_a_set_of_rows(cplx):
    """The support rule's look-ahead: the rows off E where |g_i| > thr, E and the rows
    found at both ends of the column too, none found, E every row, and more rows than
    the first pass keeps (a second pass fills them in)."""
    rng = np.random.default_rng(6)
    k = 3
    G = _draw(rng, (N, k), cplx)
    for j in range(k):
        skip = np.sort(rng.choice(np.arange(2, N - 2), 40, replace=False))
        skip = np.concatenate([[0], skip, [N - 1]])
        G[skip[5], j] = 1e3  # a large entry in E: not a new row
        G[[1, N - 2], j] = [-50.0, 50.0]  # new rows next to the ends
        off = np.ones(N, dtype=bool)
        off[skip] = False
        for thr in (0.05, 2.5, 40.0, 1e4):  # 0.05: most of the 2^14 rows
            expected = np.flatnonzero(off & (np.abs(G[:, j]) > thr))
            got, below = fused.rows_above_outside(G, j, skip, thr)
            assert got.dtype == np.int64 and got.tolist() == expected.tolist()
            rest = np.abs(G[off & (np.abs(G[:, j]) <= thr), j])
            assert below == pytest.approx(rest.max() if rest.size else 0.0, rel=TOL["ulp"])
    rows, below = fused.rows_above_outside(G, 0, np.arange(N), 0.0)
    assert rows.size == 0 and below == 0.0
    assert fused.rows_above_outside(G, 0, skip, 0.05)[0].size > fused._kernels().ROWS_KEPT


@pytest.mark.parametrize("complex_data", [False, True])
def test_methods_on_the_compiled_route_run_and_record_as_on_numpys(
        gaussian, imaging_problem, complex_data, monkeypatch):
    """GeLMA (support rule), ISTA and FISTA with every large-iterate route switched on
    for a small problem: the same iterates (real data bit for bit), statuses and
    iterations, and histories and first-reached iterations to round-off; GeLMA's
    look-ahead skips most of its passes over n, by its bound."""
    from benchharness.algorithms import fista, gelma, history, ista, support_step

    p = imaging_problem if complex_data else gaussian.problem
    taus = p.tau([0.5, 5.0])
    refs = {"x_bp": p.x_true}
    runs = {}
    passes = []  # the look-ahead's passes over n (the others its bound ruled out)
    rows_above = support_step.rows_above_outside
    for route in ("numpy", "compiled"):
        if route == "compiled":
            for module in (fused, history):
                monkeypatch.setattr(module, "FUSED_MIN_ROWS", 1)
            monkeypatch.setattr(support_step, "SETTINGS",
                                replace(support_step.SETTINGS, fast_paths=True))
            monkeypatch.setattr(support_step, "rows_above_outside",
                                lambda *a: passes.append(1) or rows_above(*a))
        runs[route] = [t for fn in (gelma, ista, fista)
                       for t in fn(p, taus, max_iter=400, tol=1e-10, references=refs)]
    look_aheads = sum(t.iterations for t in runs["compiled"][:2])
    assert 0 < len(passes) < look_aheads * (0.8 if complex_data else 0.5)
    for a, b in zip(runs["numpy"], runs["compiled"], strict=True):
        assert (b.iterations, b.status) == (a.iterations, a.status)
        if complex_data:  # an ulp of a modulus a step, carried through the iterations
            assert np.linalg.norm(b.x - a.x) <= TOL["iterated_ulp"] * np.linalg.norm(a.x)
        else:
            assert b.x.tobytes() == a.x.tobytes()
        assert b.history["support_size"].tolist() == a.history["support_size"].tolist()
        for column in ("objective", "err_x_bp", "residual"):  # relative quantities: an
            # absolute part for the complex iterates' round-off where they are small
            np.testing.assert_allclose(b.history[column], a.history[column],
                                       rtol=TOL["sum_order"] * 10,
                                       atol=TOL["sum_order"] if complex_data else 0)
        assert b.first_reached == a.first_reached


@pytest.mark.parametrize("cplx", [False, True])
def test_above_outside_answers_as_numpys_moduli_or_leaves_a_tie_open(cplx):
    """max |G[i, j]| off a set of rows against thresholds around it: numpy's answer; a
    complex threshold at the largest modulus itself is left open (None), and one whose
    square leaves the normal range; a real one is decided (|g| is exact)."""
    rng = np.random.default_rng(6)
    G = _draw(rng, (300, 2), cplx)
    skip = np.sort(rng.choice(300, 40, replace=False)).astype(np.int64)
    for j in (0, 1):
        off = np.delete(np.abs(G[:, j]), skip)
        top = float(off.max())
        for thr in (0.5 * top, top * (1 - 1e-6), top * (1 + 1e-6), 2 * top):
            assert fused.above_outside(G, j, skip, thr) == (top > thr)
        assert fused.above_outside(G, j, skip, top) is (None if cplx else False)
        assert fused.above_outside(G, j, np.arange(300), 1e-3) is False
        assert fused.above_outside(G, j, skip, 1e-160) is (None if cplx else True)


def test_warm_up_loads_every_compiled_loop_before_a_batch_starts_its_clock():
    """In a new process numba's import and cache take far longer than a small batch: the
    first timed run of a process paid it (a run's first batch, a session's first
    bh.solve). After constructing a TauBatch, before any step, every loop the methods and
    the history call is loaded for both dtypes (no numba compile left inside a clock)."""
    import subprocess
    import sys

    code = """
import numba, numpy as np, benchharness as bh
from benchharness.algorithms import _kernels as k
from benchharness.algorithms.batch import TauBatch
p = bh.instances.make("gaussian", seed=0, m=10, n=30, k=2)
TauBatch(p, p.tau([0.5]), algorithm="x", objective="lasso", max_iter=5, tol=0, references=None)
names = ["threshold_step_real", "threshold_step_complex", "scan", "scan_held",
         "rows_above_outside"]
print(sorted((n, len(getattr(k, n).signatures)) for n in names))
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    loaded = dict(eval(out))  # noqa: S307 - our own subprocess's printed list
    assert loaded["scan"] >= 2 and loaded["scan_held"] >= 2  # real and complex references
    assert all(loaded[name] >= 1 for name in loaded), loaded
