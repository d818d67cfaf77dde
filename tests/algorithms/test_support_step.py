"""GeLMA's default step, the support rule: sized on ||A_E||, re-sized as the support
changes, backed off when a mode grows. Judged against the exact BP solution, against
the dense SVD of A_E, and against hand-picked fixed steps."""

from __future__ import annotations

import warnings
from dataclasses import replace

import numpy as np
import pytest

import benchharness as bh
from benchharness.algorithms import gelma
from benchharness.algorithms.step_settings import SETTINGS
from benchharness.algorithms.support_step import default_dt
from benchharness.errors import InvalidParameter
from benchharness.metrics import support_counts

from ..tolerances import TOL
from .conftest import rel

ALPHAS = (0.5, 2.0, 20.0, 200.0)


def test_dt_follows_alpha_between_the_measured_knots():
    assert [default_dt(a) for a in (0.01, 0.5, 1.0, 2.0)] == [0.5, 0.5, 0.5, 0.5]
    assert default_dt(20.0) == pytest.approx(0.75)
    assert default_dt(200.0) == default_dt(2000.0) == pytest.approx(0.9)
    assert 0.5 < default_dt(5.0) < 0.75
    # complex data: one knot earlier
    c = [default_dt(a, complex_data=True) for a in (0.5, 1.0, 2.0, 20.0, 200.0)]
    assert c == pytest.approx([0.5, 0.5, 0.75, 0.9, 0.9])


def test_default_reaches_bp_for_every_alpha_and_records_what_it_did(gaussian):
    p = gaussian.problem
    traces = gelma(p, p.tau(np.asarray(ALPHAS)), max_iter=3000, tol=1e-12,
                   references={"x_bp": gaussian.x_bp})
    for a, t in zip(ALPHAS, traces, strict=True):
        assert t.status == "converged"
        assert rel(t.x, gaussian.x_bp) <= 1e-6
        info = t.info
        assert info["step_rule"] == "support" and info["dt"] == pytest.approx(default_dt(a))
        assert info["backoffs"] == 0
        assert info["backoffs"] == 0 and info["estimates"] >= 1
        assert info["scale_min"] <= info["scale"] <= info["scale_max"]
        # the step is the one the rule states: margin 0.8 of the bound on ||A_E||
        c, dt = info["scale"], info["dt"]
        assert info["stability"] == pytest.approx(0.8)
        assert dt * (c * info["support_norm"]) ** 2 * (1 - dt / 2) == pytest.approx(1.6)
        # and it is far larger than the whole-matrix step: the point of the rule
        assert c * p.norm > 1.5 * np.sqrt(1.6 / (dt * (1 - dt / 2)))


def test_default_beats_the_whole_matrix_rule_and_stays_near_the_best_fixed_step(gaussian):
    """On Gaussian 60 x 200 the best of a few hand-picked fixed steps (dt, s = c max ||a_j||)
    against the default; bench_gelma_step.py does the full grid on every family."""
    p = gaussian.problem
    taus = p.tau([0.5, 20.0])
    ref = {"x_bp": gaussian.x_bp}

    def its(**kw):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ts = gelma(p, taus, max_iter=4000, tol=1e-13, references=ref, **kw)
        return np.array([t.first_reached["x_bp"].get(1e-6, np.inf) for t in ts])

    colmax = np.max(np.linalg.norm(p.A, axis=0))
    best = np.min([its(step_rule="fixed", dt=dt, scale=s / colmax)
                   for dt in (0.25, 0.5, 0.75, 0.9) for s in (1.0, 1.5, 2.0)], axis=0)
    default, whole = its(), its(step_rule="whole_matrix")
    assert np.all(default <= 1.5 * best)
    assert np.all(default < whole)


@pytest.mark.parametrize("family", ["certified_complex", "partial_dct"])
def test_default_reaches_bp_on_other_families(family, certified_complex):
    if family == "certified_complex":
        p, x_bp, budget = certified_complex.problem, certified_complex.x_bp, 12000
    else:
        p = bh.instances.make("partial_dct", seed=0, m=128, n=512, k=8)
        x_bp, budget = p.x_true, 3000  # 8-sparse in 128 DCT rows: x_true is the BP solution
    traces = gelma(p, p.tau(np.asarray(ALPHAS)), max_iter=budget, tol=1e-12,
                   references={"x_bp": x_bp})
    for t in traces:
        assert t.status == "converged", (t.alpha, t.iterations)
        assert rel(t.x, x_bp) <= 1e-6


@pytest.mark.slow
@pytest.mark.parametrize("normalize", [False, True])
def test_default_reaches_bp_on_the_papers_imaging_instance(normalize, imaging):
    if normalize:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            p = bh.instances.make("array_imaging", normalize=True)
        x_bp = bh.truth.basis_pursuit(p).x
    else:
        p, x_bp = imaging.problem, imaging.x_bp
    traces = gelma(p, p.tau(np.asarray(ALPHAS)), max_iter=16000, tol=1e-12,
                   references={"x_bp": x_bp})
    for t in traces:
        assert t.first_reached["x_bp"][1e-6] <= 11000, t.alpha
        assert rel(t.x, x_bp) <= 1e-6


def test_papers_fig1_four_at_alpha_20_in_300_iterations(imaging_problem):
    """The paper's Fig. 1/3 setting (raw columns, noiseless, tau = 20 ||A^*b||_inf,
    300 iterations) at the default step: every scatterer, no ghost, error <= 1e-2."""
    p = imaging_problem
    t = bh.solve(p, "gelma", alpha=20, max_iter=300, tol=0)
    assert t.iterations == 300
    counts = support_counts(t.x, p.x_true, 0.1)
    assert counts["exact_support"], counts
    assert rel(t.x, p.x_true) <= 1e-2


def test_back_off_engages_and_recovers_when_the_step_is_too_large(gaussian):
    """margin 3 puts c at 1.7x the stable bound on every support: the modes grow, the
    rule restores a saved state, halves the margin and converges."""
    p = gaussian.problem
    traces = gelma(p, p.tau([0.5, 20.0]), max_iter=4000, tol=1e-12, margin=3.0,
                   references={"x_bp": gaussian.x_bp})
    for t in traces:
        assert t.info["backoffs"] >= 1
        assert t.info["backoff_iterations"] > 0
        assert t.info["margin_final"] <= 1.5
        assert t.status == "converged"
        assert rel(t.x, gaussian.x_bp) <= 1e-6
        # the growth was real: the residual left its earlier level before the back-off
        assert t.history["residual"].max() > 2.0


@pytest.mark.parametrize("ahead_min_rows", [SETTINGS.ahead_min_rows, 1])
@pytest.mark.parametrize("complex_data", [False, True])
def test_fast_paths_give_the_plain_paths_iterates(
        gaussian, imaging_problem, complex_data, ahead_min_rows, monkeypatch):
    """The large-problem fast paths (one switch: the look-ahead's compiled pass and its
    drift bound, the back-off's flip samples on the rows E has held since the last
    sample) switched on for a small problem, on runs that back off (margin 3) and in
    which E grows, settles and columns stop: the back-off judges the same sums to the
    order of a sum's rounding (the same terms, zeros left out, summed in another order),
    and so takes the same decisions, and the iterates are the same bit for bit (the
    look-ahead's E is a set: its rounding slack of 1e-12 is far above the ulp by which
    the compiled pass's squared modulus can differ). The drift bound skips passes. With
    and without E taking in the rows near tau (``ahead``, on at scale)."""
    from benchharness.algorithms import backoff, support_step

    p = imaging_problem if complex_data else gaussian.problem
    taus = p.tau([0.5, 20.0])
    samples: list[list[np.ndarray]] = [[], []]
    sample = backoff.BackOff._sample_flip

    def spied(self, phase, X, X_prev):  # the sums the back-off judges, after each sample
        sample(self, phase, X, X_prev)
        st = self.state
        samples[self.rows_steps].append(np.concatenate([st.cols, st.turn, st.growth]))

    monkeypatch.setattr(backoff.BackOff, "_sample_flip", spied)
    settings = replace(SETTINGS, ahead_min_rows=ahead_min_rows)
    monkeypatch.setattr(support_step, "SETTINGS", replace(settings, fast_paths=False))
    plain = gelma(p, taus, max_iter=1500, tol=1e-12, margin=3.0)
    passes = []
    rows_above = support_step.rows_above_outside
    monkeypatch.setattr(support_step, "rows_above_outside",
                        lambda *a: passes.append(1) or rows_above(*a))
    monkeypatch.setattr(support_step, "SETTINGS", replace(settings, fast_paths=True))
    fast = gelma(p, taus, max_iter=1500, tol=1e-12, margin=3.0)
    assert len(samples[0]) == len(samples[1]) > 50
    for a, b in zip(*samples, strict=True):
        np.testing.assert_allclose(b, a, rtol=TOL["sum_order"], atol=TOL["sum_order"])
    assert 0 < len(passes) < 0.9 * sum(t.iterations for t in fast)
    assert sum(d.info["backoffs"] for d in plain) >= 1
    for d, r in zip(plain, fast, strict=True):
        for key in ("backoffs", "backoff_iterations", "estimates", "bounds", "margin_final"):
            assert r.info[key] == d.info[key], key
        assert (r.iterations, r.status) == (d.iterations, d.status)
        np.testing.assert_array_equal(r.x, d.x)


@pytest.mark.parametrize("family", ["array_imaging", "gaussian"])
def test_noisy_data_never_blow_up(family):
    """beta 0.05-0.3, alpha 2-200, 3000 iterations: the error to x_true stays finite and
    at most 1.5 at every iteration (the zero vector has 1). With noise BP's support
    grows far beyond the sparse one; the rule re-sizes the step as it does."""
    worst = 0.0
    for beta in (0.05, 0.1, 0.3):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            if family == "gaussian":
                p = bh.instances.make("gaussian", seed=1, m=80, n=300, k=8, beta=beta)
            else:
                p = bh.instances.make("array_imaging", seed=1, beta=beta)
            traces = bh.solve(p, "gelma", alpha=[2.0, 20.0, 200.0], max_iter=3000, tol=0)
        for t in traces:
            err = t.history["err_x_true"].to_numpy()
            assert t.status == "max_iter" and t.history["iteration"].iloc[-1] == 3000
            assert np.all(np.isfinite(err))
            worst = max(worst, float(err.max()))
    assert worst <= 1.5


def test_identical_iterates_when_a_and_y_are_scaled(gaussian):
    p = gaussian.problem
    # not alpha = 2: at dt = 0.5 its first entry meets the threshold exactly at iteration
    # 3 (zeta + r = 2y, |A^*(2y)|_max = tau), where rounding, not the scale, decides
    alphas = np.asarray([0.5, 2.5, 20.0, 200.0])
    for f in (1e-5, 1e5):
        q = bh.Problem(p.A * f, p.y * f, x_true=p.x_true)
        a = gelma(p, p.tau(alphas), max_iter=600, tol=0)
        b = gelma(q, q.tau(alphas), max_iter=600, tol=0)
        for ta, tb in zip(a, b, strict=True):
            assert tb.info["scale"] == pytest.approx(ta.info["scale"] / f, rel=1e-9)
            np.testing.assert_allclose(tb.x, ta.x, rtol=0, atol=1e-9 * np.abs(ta.x).max())
            np.testing.assert_array_equal(tb.history["support_size"],
                                          ta.history["support_size"])


def test_rule_names_and_conflicts_are_checked(gaussian):
    p = gaussian.problem
    with pytest.raises(InvalidParameter, match="step_rule must be one of"):
        gelma(p, p.tau([1.0]), step_rule="adaptive")
    with pytest.raises(InvalidParameter, match="scale fixes the step"):
        gelma(p, p.tau([1.0]), step_rule="support", scale=1.0)
    with pytest.raises(InvalidParameter, match="needs a scale"):
        gelma(p, p.tau([1.0]), step_rule="fixed")
    with pytest.raises(InvalidParameter, match="margin"):
        gelma(p, p.tau([1.0]), margin=-1.0)
    (t,) = gelma(p, p.tau([2.0]), max_iter=3, tol=0, dt=0.5, scale=1.0)
    assert t.info["step_rule"] == "fixed" and t.info["scale"] == 1.0


def test_e_holds_every_iterate_and_no_step_is_redone(gaussian, monkeypatch):
    """The look-ahead takes E's growth from the gradient before the step: every iterate
    lies in E, and each iteration costs exactly its two products (no redone step)."""
    from benchharness.algorithms import backoff

    p = gaussian.problem
    seen = []
    watch = backoff.BackOff.watch

    def checked(self, iteration, rel_residual, X, X_prev, Z, R):
        seen.append(bool(np.all((X == 0) | self.state.E)))
        return watch(self, iteration, rel_residual, X, X_prev, Z, R)

    monkeypatch.setattr(backoff.BackOff, "watch", checked)
    traces = gelma(p, p.tau(np.asarray(ALPHAS)), max_iter=400, tol=1e-12)
    assert len(seen) > 100 and all(seen)
    for t in traces:
        assert t.products == 2 * t.iterations
        assert t.info["bounds"] + t.info["estimates"] >= 2


def test_sized_by_the_bound_the_rule_still_reaches_bp(gaussian, monkeypatch):
    """With the block bound standing in for ||A_E|| from the first columns on (at scale it
    does from 256), the steps stay stable: x_bp to 1e-6, bounds used, every sigma an upper
    bound of the exact ||A_E|| it stands for."""
    from benchharness.algorithms import support_step

    monkeypatch.setattr(support_step, "SETTINGS", replace(SETTINGS, bound_min_support=1))
    p = gaussian.problem
    A = p.dense()
    checked = []
    estimate = support_step.SupportStep._estimate

    def spied(self, j, *, grown=False):
        estimate(self, j, grown=grown)
        E = self.state.E[:, j]
        if E.any():
            exact = np.linalg.norm(A[:, E], 2)
            checked.append(self.state.sigma[j] >= exact * (1 - 1e-12))

    monkeypatch.setattr(support_step.SupportStep, "_estimate", spied)
    traces = gelma(p, p.tau(np.asarray([0.5, 2.0])), max_iter=3000, tol=1e-13,
                   references={"x_bp": gaussian.x_bp})
    assert checked and all(checked)
    for t in traces:
        assert t.info["bounds"] > 0 and t.status == "converged"
        assert rel(t.x, gaussian.x_bp) <= 1e-6


def test_e_taking_in_the_rows_near_tau_still_reaches_bp(gaussian, monkeypatch):
    """E growing ahead of the iterate (every row with |g_i| > tau (1 - ahead) when a
    column grows, as at scale): every iterate in E, E larger than without, and BP to
    1e-6 at every alpha."""
    from benchharness.algorithms import backoff, support_step

    p = gaussian.problem
    seen: dict[int, list[bool]] = {}
    widest: dict[int, int] = {}
    watch = backoff.BackOff.watch
    runs = {}
    for ahead_min_rows in (SETTINGS.ahead_min_rows, 1):
        seen[ahead_min_rows], widest[ahead_min_rows] = [], 0

        def checked(self, iteration, rel_residual, X, X_prev, Z, R, key=ahead_min_rows):
            seen[key].append(bool(np.all((X == 0) | self.state.E)))
            widest[key] = max(widest[key], int(self.state.E.sum(axis=0).max()))
            return watch(self, iteration, rel_residual, X, X_prev, Z, R)

        monkeypatch.setattr(support_step, "SETTINGS",
                            replace(SETTINGS, ahead_min_rows=ahead_min_rows))
        monkeypatch.setattr(backoff.BackOff, "watch", checked)
        runs[ahead_min_rows] = gelma(p, p.tau(np.asarray(ALPHAS)), max_iter=3000,
                                     tol=1e-12, references={"x_bp": gaussian.x_bp})
    assert all(seen[1]) and len(seen[1]) > 100
    assert widest[1] > widest[SETTINGS.ahead_min_rows]
    for t in runs[1]:
        assert t.status == "converged" and rel(t.x, gaussian.x_bp) <= 1e-6


def test_the_drift_bound_takes_the_largest_column_norm(gaussian):
    """The look-ahead's drift bound ``|g_i - g'_i| <= ||a_i|| ||W - W'||`` takes the
    largest column norm of an operator's closed form (the partial DCT, ``sqrt(m / n)``
    against ``||A|| = 1``, also through the counted view GeLMA's batch gives the rule),
    and inf (``||A||`` is kept) for a dense A, whose columns would cost a product's pass,
    and an operator that states none."""
    from scipy.sparse.linalg import aslinearoperator

    from benchharness.algorithms import support_step
    from benchharness.algorithms.products import counting

    dct = bh.instances.make("partial_dct", seed=2, m=300, n=3000, k=10)
    dense = dct.dense()
    expected = np.linalg.norm(dense, axis=0).max()
    for p in (dct, counting(dct)[0]):
        assert expected <= support_step._largest_column_norm(p) <= expected * (1 + 1e-11)
    assert np.sqrt(0.1) * 0.9 < expected < 0.5
    plain = bh.Problem(aslinearoperator(gaussian.problem.A), gaussian.problem.y)
    assert support_step._largest_column_norm(plain) == np.inf
    assert support_step._largest_column_norm(gaussian.problem) == np.inf


@pytest.mark.parametrize("ahead_min_rows", [SETTINGS.ahead_min_rows, 1])
def test_the_column_bound_skips_passes_and_keeps_the_iterates(ahead_min_rows, monkeypatch):
    """On a partial DCT with the fast paths on: the iterates of the plain paths bit for
    bit, and fewer look-ahead passes with the column bound than with ``||A||`` in its
    place (a pass the bound skips finds nothing above tau, so E and every step are the
    same either way); with and without rows near tau (``ahead``), which are read from
    the gradient instead of bounded."""
    from benchharness.algorithms import support_step

    p = bh.instances.make("partial_dct", seed=2, m=300, n=3000, k=10)
    taus = p.tau([2.0, 0.5])
    settings = replace(SETTINGS, ahead_min_rows=ahead_min_rows)
    monkeypatch.setattr(support_step, "SETTINGS", replace(settings, fast_paths=False))
    plain = gelma(p, taus, max_iter=400, tol=1e-10)
    passes: list[int] = []
    rows_above = support_step.rows_above_outside
    monkeypatch.setattr(support_step, "rows_above_outside",
                        lambda *a: passes.append(1) or rows_above(*a))
    monkeypatch.setattr(support_step, "SETTINGS", replace(settings, fast_paths=True))
    fast = gelma(p, taus, max_iter=400, tol=1e-10)
    with_columns = len(passes)
    passes.clear()
    monkeypatch.setattr(support_step, "_largest_column_norm", lambda problem: np.inf)
    with_norm = gelma(p, taus, max_iter=400, tol=1e-10)
    for d, r, q in zip(plain, fast, with_norm, strict=True):
        assert (r.iterations, r.status) == (d.iterations, d.status) == (q.iterations, q.status)
        np.testing.assert_array_equal(r.x, d.x)
        np.testing.assert_array_equal(q.x, d.x)
    assert 0 < with_columns < len(passes)


def test_the_history_of_a_large_run_is_measured_on_e_as_over_n(monkeypatch):
    """At 2000 x 20000 (the fast paths, every history row measured as it comes) GeLMA's
    history is measured on the rows of E, which hold the iterate at every row (checked
    over n here): the histories of the same run measured over all n, nonzeros exactly,
    errors and l1 norms to the order of a sum's rounding."""
    from benchharness.algorithms import fused, history, support_step

    p = bh.instances.make("partial_dct", seed=4, m=2000, n=20000, k=40)
    taus = p.tau([2.0, 0.7])
    held = []
    scan = fused.scan_held_columns

    def spied(X, rows_held, *rest):  # every held set holds its column's nonzeros
        for j, rows in enumerate(rows_held):
            off = np.ones(X.shape[0], dtype=bool)
            off[rows] = False
            assert not np.any(X[off, j])
        held.append(1)
        return scan(X, rows_held, *rest)

    monkeypatch.setattr(history, "scan_held_columns", spied)
    on_e = gelma(p, taus, max_iter=300, tol=1e-9)
    assert len(held) >= max(t.iterations for t in on_e) - 1  # a row an iteration, on E
    monkeypatch.setattr(support_step.SupportStep, "held", None)
    over_n = gelma(p, taus, max_iter=300, tol=1e-9)
    for a, b in zip(over_n, on_e, strict=True):
        np.testing.assert_array_equal(b.x, a.x)
        assert b.history["support_size"].tolist() == a.history["support_size"].tolist()
        for column in ("objective", "err_x_true"):
            np.testing.assert_allclose(b.history[column], a.history[column],
                                       rtol=TOL["sum_order"])
