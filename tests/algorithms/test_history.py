"""History and first-reached bookkeeping: the schedule, exactness under subsampling, columns."""

from __future__ import annotations

import numpy as np
import pytest

import benchharness as bh
from benchharness.algorithms import HISTORY_COLUMNS, gelma, history, ista
from benchharness.algorithms.history import record_schedule, relative_errors, sparse_support
from benchharness.schema import BUDGETS, EPSILONS

from ..tolerances import TOL


def test_schedule_is_every_iteration_then_log_spaced_with_budgets_and_the_end():
    s = record_schedule(10**6)
    assert s[:5000].tolist() == list(range(1, 5001))
    assert set(BUDGETS) <= set(s.tolist())
    assert s[-1] == 10**6
    tail = s[s > 5000]
    ratios = tail[1:] / tail[:-1]
    assert np.all(ratios <= 10 ** (1 / 100) + 1e-3)  # about 100 points per decade
    assert s.size < 5000 + 100 * np.log10(10**6 / 5000) + 10
    assert record_schedule(7).tolist() == list(range(1, 8))
    short = record_schedule(250, every_until=10, per_decade=5).tolist()
    assert short == [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 16, 25, 40, 63, 100, 158, 250]


def test_history_columns_and_the_last_row_is_the_returned_iterate(gaussian):
    p = gaussian.problem
    t, = ista(p, p.tau([0.2]), max_iter=3200, tol=0, references={"x_bp": gaussian.x_bp})
    h = t.history
    assert list(h.columns) == list(HISTORY_COLUMNS)
    assert h["iteration"].tolist() == list(range(1, 3201))
    assert set(BUDGETS) - {b for b in BUDGETS if b > 3200} <= set(h["iteration"])
    last = h.iloc[-1]
    tau = t.tau
    r = np.linalg.norm(p.A @ t.x - p.y)
    assert last["objective"] == pytest.approx(tau * np.abs(t.x).sum() + 0.5 * r**2, rel=1e-10)
    assert last["residual"] == pytest.approx(r / np.linalg.norm(p.y), rel=1e-8)
    assert last["err_x_bp"] == pytest.approx(
        np.linalg.norm(t.x - gaussian.x_bp) / np.linalg.norm(gaussian.x_bp), rel=1e-10)
    assert h["err_x_lasso"].isna().all()
    assert h["support_size"].dtype == np.int64


def test_first_reached_is_exact_where_the_history_is_subsampled(monkeypatch, gaussian):
    """With the history subsampled after iteration 20, first_reached still equals the
    first iteration the full history shows below each eps."""
    p = gaussian.problem
    taus = p.tau([0.5, 2.0, 20.0])
    refs = {"x_bp": gaussian.x_bp}
    full = gelma(p, taus, max_iter=900, tol=0, references=refs)
    monkeypatch.setattr(history, "RECORD_ALL_UNTIL", 20)
    monkeypatch.setattr(history, "LOG_POINTS_PER_DECADE", 10)
    sub = gelma(p, taus, max_iter=900, tol=0, references=refs)
    for f, s in zip(full, sub, strict=True):
        assert len(s.history) < 60 < len(f.history)
        assert set(s.history["iteration"]) <= set(f.history["iteration"])
        assert s.history["iteration"].iloc[-1] == 900
        assert s.first_reached == f.first_reached
        err = f.history.set_index("iteration")["err_x_bp"]
        for eps in EPSILONS:
            hit = err[err <= eps]
            if len(hit):
                assert f.first_reached["x_bp"][eps] == hit.index[0]
            else:
                assert eps not in f.first_reached["x_bp"]
        assert 1e-2 in f.first_reached["x_bp"]
        merged = f.history.set_index("iteration").loc[s.history["iteration"]]
        np.testing.assert_allclose(s.history["err_x_bp"], merged["err_x_bp"], rtol=1e-12)


def test_zero_reference_gives_absolute_error(gaussian):
    p = gaussian.problem
    (t,) = ista(p, p.tau([2.0]), max_iter=3, tol=0, references={"x_lasso": np.zeros(p.n)})
    assert (t.history["err_x_lasso"] == 0).all()
    assert t.first_reached["x_lasso"][1e-8] == 1


@pytest.mark.parametrize("cplx", [False, True])
@pytest.mark.parametrize("two_d", [False, True])
def test_relative_errors_in_place_on_a_sparse_reference_is_bit_identical(cplx, two_d):
    rng = np.random.default_rng(3)
    n, k = 2000, 3
    X = rng.standard_normal((n, k)) + (1j * rng.standard_normal((n, k)) if cplx else 0)
    X[rng.random((n, k)) < 0.5] = 0
    ref = np.zeros((n, k) if two_d else n, dtype=X.dtype)
    rows = rng.choice(n, 40, replace=False)
    ref[rows] = rng.standard_normal(ref[rows].shape)
    norms = np.linalg.norm(ref, axis=0) * np.ones(k)
    support = sparse_support(ref)
    assert support is not None and set(support) <= set(rows)
    before = X.copy()
    expected = relative_errors(X, ref, norms)
    got = relative_errors(X, ref, norms, support)
    assert got.tobytes() == expected.tobytes()
    assert X.tobytes() == before.tobytes()  # put back exactly
    direct = np.linalg.norm(X - (ref if two_d else ref[:, None]), axis=0) / norms
    np.testing.assert_allclose(got, direct, rtol=1e-13)
    dense = rng.standard_normal(n)
    assert sparse_support(dense) is None


@pytest.mark.parametrize("cplx", [False, True])
@pytest.mark.parametrize("k", [1, 3])
def test_large_iterates_are_measured_in_one_compiled_pass_as_by_hand(cplx, k, monkeypatch):
    """A Recorder fed iterates of every sparsity (empty, sparse, dense), all columns or
    some live, against a sparse and a dense reference, on the route of n >= 2^14 (the
    compiled scan): errors, l1 norm and support size as computed directly by numpy, and
    first_reached where the hand-made errors cross each eps."""
    from benchharness.algorithms import fused
    from benchharness.algorithms.references import References

    rng = np.random.default_rng(5)
    n = 4000
    monkeypatch.setattr(fused, "FUSED_MIN_ROWS", 1)  # the route of n >= 2^14
    monkeypatch.setattr(history, "FUSED_MIN_ROWS", 1)
    scans = []
    spied = history.scan_columns
    monkeypatch.setattr(history, "scan_columns", lambda *a: scans.append(1) or spied(*a))

    def draw(shape):
        v = rng.standard_normal(shape)
        return v + 1j * rng.standard_normal(shape) if cplx else v

    x_true = np.zeros(n, dtype=complex if cplx else float)
    x_true[rng.choice(n, 30, replace=False)] = draw(30)
    x_lasso = draw((n, k))  # a dense reference, one per column
    problem = bh.Problem(draw((20, n)), draw(20))
    refs = References.coerce({"x_true": x_true, "x_lasso": x_lasso}, problem, k)
    taus = np.linspace(0.1, 0.3, k)
    rec = history.Recorder(refs, k, taus=taus, objective="lasso", y_norm=2.0, max_iter=20)
    iterates = {j: [] for j in range(k)}
    for it in range(1, 21):
        live = np.arange(k) if it < 12 or k == 1 else np.asarray([0, 2])  # column 1 left
        X = np.zeros((n, live.size), dtype=x_true.dtype)
        share = [0.0, 0.001, 0.01, 0.5][it % 4]
        on = rng.random(X.shape) < share
        X[on] = draw(int(on.sum()))
        if it >= 15:  # close to x_true: the small eps get reached
            X = x_true[:, None] + 10.0 ** (-it + 4) * (X != 0) * X
        for i, j in enumerate(live):
            iterates[j].append(X[:, i])
        r = rng.random(live.size) + 0.5
        finishing = (live == 1) if it == 11 and k > 1 else None
        rec.observe(it, X, r, live, finishing)
    assert len(scans) == 20  # every iteration took the compiled route
    for j in range(k):
        last = 11 if j == 1 and k > 1 else 20
        h = rec.history(j, last)
        assert h["iteration"].tolist() == list(range(1, last + 1))
        X_j = np.stack(iterates[j])
        err_true = np.linalg.norm(X_j - x_true, axis=1) / np.linalg.norm(x_true)
        np.testing.assert_allclose(h["err_x_true"], err_true, rtol=TOL["sum_order"],
                                   atol=1e-300)
        np.testing.assert_allclose(h["err_x_lasso"],
                                   np.linalg.norm(X_j - x_lasso[:, j], axis=1)
                                   / np.linalg.norm(x_lasso[:, j]), rtol=TOL["sum_order"])
        assert h["support_size"].tolist() == np.count_nonzero(X_j, axis=1).tolist()
        l1 = np.abs(X_j).sum(axis=1)
        np.testing.assert_allclose(h["objective"] - taus[j] * l1,
                                   0.5 * (h["residual"] * 2.0) ** 2, rtol=1e-9)
        first = rec.first_reached(j, last)["x_true"]
        for eps in EPSILONS:
            hit = np.flatnonzero(err_true <= eps)
            assert first.get(eps) == (int(hit[0]) + 1 if hit.size else None)


@pytest.mark.parametrize("order", ["C", "F"])
def test_dense_rows_are_numpys_own_sums_and_counts_as_columns_leave(order, monkeypatch):
    """Off the compiled scan: a stored row's l1 norm is einsum's sum over |X| (sum's
    for one column) bit for bit, whatever X's layout and however many columns are live
    (the buffers kept across rows follow them); its support size is count_nonzero's;
    first_reached is the first row whose error is at most each eps."""
    from benchharness.algorithms.references import References

    monkeypatch.setattr(history, "small_route", lambda: False)

    rng = np.random.default_rng(11)
    n, k = 300, 3
    x_true = np.zeros(n, dtype=complex)
    x_true[:10] = 1.0
    problem = bh.Problem(rng.standard_normal((20, n)), rng.standard_normal(20))
    refs = References.coerce({"x_true": x_true}, problem, k)
    rec = history.Recorder(refs, k, taus=np.ones(k), objective="bp", y_norm=1.0,
                           max_iter=40)
    # live columns per iteration; the one leaving returns the iterate of that iteration
    schedule = [([0, 1, 2], None), ([0, 1, 2], 1), ([0, 2], None), ([0, 2], 0),
                ([2], None), ([2], 2)]
    expected = {j: [] for j in range(k)}
    for it, (live, leaving) in enumerate(schedule, start=1):
        noise = rng.standard_normal((n, len(live))) * (rng.random((n, len(live))) < 0.5)
        X = np.asarray(x_true[:, None] + 10.0 ** -(2 * it) * noise, order=order)
        finishing = None if leaving is None else np.asarray(live) == leaving
        rec.observe(it, X, np.ones(len(live)), np.asarray(live), finishing)
        absolute = np.abs(X)
        l1 = absolute.sum(axis=0) if len(live) == 1 else np.einsum("ij->j", absolute)
        for i, j in enumerate(live):
            expected[j].append((it, l1[i], np.count_nonzero(X[:, i])))
    for j in range(k):
        h = rec.history(j, 40)
        assert list(zip(h["iteration"], h["objective"], h["support_size"],
                        strict=True)) == expected[j]
        first = rec.first_reached(j, 40)["x_true"]
        for eps in EPSILONS:
            hit = h["iteration"][h["err_x_true"] <= eps]
            assert first.get(eps) == (int(hit.iloc[0]) if hit.size else None)


def test_a_diverged_columns_last_row_on_the_compiled_route(monkeypatch):
    """finish_at (a diverged column returns an earlier iterate) on the route of
    n >= 2^14: that row's l1 norm and support size from the scan, as numpy's."""
    from benchharness.algorithms import fused
    from benchharness.algorithms.references import References

    monkeypatch.setattr(fused, "FUSED_MIN_ROWS", 1)
    monkeypatch.setattr(history, "FUSED_MIN_ROWS", 1)
    rng = np.random.default_rng(8)
    n, k = 500, 2
    x_lasso = rng.standard_normal((n, k))  # per column: the scan must not misread it
    problem = bh.Problem(rng.standard_normal((20, n)), rng.standard_normal(20))
    refs = References.coerce({"x_lasso": x_lasso}, problem, k)
    rec = history.Recorder(refs, k, taus=np.ones(k), objective="bp", y_norm=1.0,
                           max_iter=10)
    x = rng.standard_normal(n) * (rng.random(n) < 0.3)
    rec.finish_at(4, x, 0.5, 1)
    row = rec.history(1, 4).iloc[-1]
    assert row["iteration"] == 4 and row["support_size"] == np.count_nonzero(x)
    assert row["objective"] == pytest.approx(np.abs(x).sum(), rel=TOL["sum_order"])
    assert row["err_x_lasso"] == pytest.approx(
        np.linalg.norm(x - x_lasso[:, 1]) / np.linalg.norm(x_lasso[:, 1]), rel=TOL["sum_order"])


def test_first_reached_and_last_rows_of_columns_that_leave_between_scheduled_rows(monkeypatch):
    """Iterations 3 to 7 are not scheduled rows: a column that returns there gets its
    row anyway, an error equal to eps reaches it, an eps reached at the last iteration
    counts, and a reference given twice (x_bp = x_true) or per column (x_lasso) is
    measured on the live columns. Errors are exact binary fractions, so every value below
    is a hand value."""
    from benchharness.algorithms.references import References

    monkeypatch.setattr(history, "RECORD_ALL_UNTIL", 2)
    monkeypatch.setattr(history, "LOG_POINTS_PER_DECADE", 1)
    n, k, eps = 4, 2, (0.5, 0.25, 0.125)
    e = np.eye(n)
    x_lasso = np.column_stack([e[0], e[0] + 0.01 * e[3]])  # per column
    refs = References.coerce({"x_true": e[0], "x_bp": e[0].copy(), "x_lasso": x_lasso},
                             bh.Problem(np.ones((3, n)) + np.eye(3, n), np.ones(3)), k)
    rec = history.Recorder(refs, k, taus=np.ones(k), objective="bp", y_norm=1.0,
                           max_iter=1000, epsilons=eps, budgets=())
    assert [it for it in range(1, 8) if rec.scheduled(it)] == [1, 2]
    # column 0 errors to e_0: 1, 1, 0.5, 0.375, 0.25 (returns at 5); column 1 alone from 6
    col0 = {1: e[1], 2: e[1], 3: 0.5 * e[1], 4: 0.375 * e[1], 5: 0.25 * e[1]}
    col1 = {1: e[2], 2: e[2], 3: e[2], 4: e[2], 5: e[2], 6: 0.0625 * e[2], 7: 0.03125 * e[2]}
    for it in range(1, 8):
        live = [0, 1] if it <= 5 else [1]
        X = np.column_stack([e[0] + (col0 if j == 0 else col1)[it] for j in live])
        finishing = {5: np.array([True, False]), 7: np.array([True])}.get(it)
        rec.observe(it, X, np.ones(len(live)), np.asarray(live), finishing)
    first0, first1 = rec.first_reached(0, 5), rec.first_reached(1, 7)
    assert first0["x_true"] == first0["x_bp"] == {0.5: 3, 0.25: 5}
    assert first0["x_lasso"] == {0.5: 3, 0.25: 5}  # column 0's x_lasso is e_0 too
    # column 1 reaches every eps of every reference at 6: nothing is pending when it
    # returns at 7, and that row is still written
    assert first1["x_true"] == first1["x_bp"] == first1["x_lasso"] == {
        0.5: 6, 0.25: 6, 0.125: 6}
    assert rec.first_reached(0, 4)["x_true"] == {0.5: 3}
    h0, h1 = rec.history(0, 5), rec.history(1, 7)
    assert h0["iteration"].tolist() == [1, 2, 5] and h1["iteration"].tolist() == [1, 2, 7]
    assert h0.iloc[-1][["err_x_true", "err_x_bp", "err_x_lasso", "objective"]].tolist() == [
        0.25, 0.25, 0.25, 1.25]
    assert h1.iloc[-1]["support_size"] == 2 and h1.iloc[-1]["err_x_true"] == 0.03125
    assert h1.iloc[-1]["err_x_lasso"] == pytest.approx(
        np.hypot(0.03125, 0.01) / np.hypot(1.0, 0.01), rel=1e-15)


def _histories_equal(a, b) -> None:
    assert a.history.equals(b.history)  # bit for bit, NaN where both are NaN
    assert a.first_reached == b.first_reached
    assert a.iterations == b.iterations and a.status == b.status
    assert np.array_equal(a.x, b.x)


@pytest.mark.parametrize("k", [1, 3])
@pytest.mark.parametrize("cplx", [False, True])
@pytest.mark.parametrize("method", ["ista", "fista", "gelma"])
@pytest.mark.parametrize("scanned", [True, False])
def test_deferred_rows_are_the_row_by_row_rows_bit_for_bit(k, cplx, method, scanned,
                                                           monkeypatch):
    """Small iterates are measured in blocks while every column is live (history module
    notes): the history and first-reached iterations of the row-by-row route
    (DEFER_ROWS = 0), bit for bit, over runs that fill several blocks, stop on the
    practical test (columns leaving at different iterations) and carry two references
    (one given twice, one per column); on the compiled scan and on numpy's passes."""
    from benchharness.algorithms import fused

    if scanned and not fused.small_route():
        pytest.skip("small iterates keep numpy's passes on this machine")
    monkeypatch.setattr(history, "small_route", lambda: scanned)
    rng = np.random.default_rng(5)
    m, n = 30, 120
    A = rng.standard_normal((m, n)) + (1j * rng.standard_normal((m, n)) if cplx else 0)
    x = np.zeros(n, dtype=A.dtype)
    x[rng.choice(n, 4, replace=False)] = 1.0 + (0.5j if cplx else 0)
    p = bh.Problem(A, A @ x, x_true=x)
    fn = {"ista": ista, "gelma": gelma, "fista": bh.algorithms.fista}[method]
    alphas = [0.02, 0.05, 0.1] if method != "gelma" else [2.0, 5.0, 20.0]
    tau = p.tau(alphas[:k])
    # x_lasso: the iterates a run ends on, so that every eps is reached on the way
    end = fn(p, tau, max_iter=150, tol=0)
    refs = {"x_bp": x, "x_lasso": np.column_stack([t.x for t in end])}
    monkeypatch.setattr(history, "DEFER_ROWS", 16)
    runs = [fn(p, tau, max_iter=150, tol=tol, references=refs) for tol in (0, 1e-6)]
    monkeypatch.setattr(history, "DEFER_ROWS", 0)
    rows = [fn(p, tau, max_iter=150, tol=tol, references=refs) for tol in (0, 1e-6)]
    for a_run, b_run in zip(runs, rows, strict=True):
        for a, b in zip(a_run, b_run, strict=True):
            _histories_equal(a, b)
    for t in runs[0]:
        assert set(t.first_reached["x_lasso"]) == set(EPSILONS)
        assert len(t.history) == 150


def test_deferred_first_reached_stays_exact_where_the_history_is_subsampled(monkeypatch):
    """Past the every-iteration head, deferred rows that are not history rows still give
    first-reached exactly (DEFER_ROWS = 0 is the row-by-row route)."""
    rng = np.random.default_rng(2)
    A = rng.standard_normal((40, 100))
    x = np.zeros(100)
    x[[3, 50, 77]] = [1.0, -2.0, 0.5]
    p = bh.Problem(A, A @ x, x_true=x)
    monkeypatch.setattr(history, "RECORD_ALL_UNTIL", 5)
    monkeypatch.setattr(history, "LOG_POINTS_PER_DECADE", 4)
    (a,) = gelma(p, p.tau([2.0]), max_iter=3000, tol=0)
    monkeypatch.setattr(history, "DEFER_ROWS", 0)
    (b,) = gelma(p, p.tau([2.0]), max_iter=3000, tol=0)
    _histories_equal(a, b)
    assert len(a.history) < 40
    assert 1e-6 in a.first_reached["x_true"]
