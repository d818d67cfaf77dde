"""``bh.method``: a user's solver of ``(A, y, tau)`` judged as a user meets it (only
``benchharness`` imported): the built-in ISTA's iterates and products from a plain ISTA,
set-up inside ``seconds``, products never guessed, claims audited, one line per bad return,
and the same from a case file through the command line."""

from __future__ import annotations

import time

import numpy as np
import pandas as pd
import pytest

import benchharness as bh


@bh.method(solves="lasso")
def plain_ista(A, y, tau, *, max_iter, callback, step=None):
    """ISTA in ten lines, as a user writes it."""
    step = step if step is not None else 1.0 / power_norm(A) ** 2
    x = np.zeros(A.shape[1], dtype=A.dtype)
    for _ in range(max_iter):
        v = x - step * (A.H @ (A @ x - y))
        x = v / np.maximum(np.abs(v), 1e-300) * np.maximum(np.abs(v) - step * tau, 0)
        if callback(x):
            break
    return x


def power_norm(A, iterations=50):
    v = np.ones(A.shape[1])
    for _ in range(iterations):
        v = A.H @ (A @ v)
        v /= np.linalg.norm(v)
    return float(np.sqrt(np.linalg.norm(A.H @ (A @ v))))


@bh.method(solves="lasso")
def slow_setup(A, y, tau, *, max_iter, callback):
    """A factorization's worth of set-up before a single step."""
    time.sleep(0.3)
    return np.zeros(A.shape[1])


@bh.method(solves="lasso")
def false_claim(A, y, tau, *, max_iter, callback):
    """Returns 0 and says it converged."""
    return bh.Result(np.zeros(A.shape[1]), iterations=3, converged=True, message="done")


@bh.method(solves="lasso")
def honest_bp_as_lasso(A, y, tau, *, max_iter, callback):
    """Claims nothing; the harness's stop decides its status."""
    return plain_ista.box(A, y, tau, max_iter=max_iter, callback=callback)


def raw_gradient(A, y, tau, *, max_iter, callback):
    """Works on the entries: its products are invisible to any counter."""
    M = np.asarray(A)
    x = np.zeros(M.shape[1])
    for _ in range(max_iter):
        x = x - 0.1 * M.T @ (M @ x - y)
        if callback(x):
            break
    return x


raw_uncounted = bh.method(raw_gradient, solves="lasso", name="raw_uncounted")
raw_declared = bh.method(raw_gradient, solves="lasso", name="raw_declared", products=2)


@pytest.fixture(scope="module")
def problem():
    return bh.instances.make("gaussian", seed=1, m=40, n=120, k=5)


@pytest.mark.parametrize("complex_", [False, True])
def test_plain_ista_is_the_builtin_ista(complex_):
    p = bh.instances.make("gaussian", seed=2, m=40, n=120, k=5, complex=complex_)
    step = 1.0 / p.norm**2
    builtin = bh.solve(p, "ista", alpha=[0.05, 0.2], max_iter=200, tol=0, step=step)
    mine = bh.solve(p, plain_ista, alpha=[0.05, 0.2], max_iter=200, tol=0, step=step)
    for b, t in zip(builtin, mine, strict=True):
        assert t.algorithm == "plain_ista" and t.iterations == b.iterations == 200
        np.testing.assert_allclose(t.x, b.x, rtol=0, atol=1e-12 * np.abs(b.x).max())
        assert t.products == 2 * t.iterations  # A @ x and A.H @ r, every iteration
        assert t.history["iteration"].tolist() == b.history["iteration"].tolist()
        np.testing.assert_allclose(t.history["err_x_true"], b.history["err_x_true"],
                                   rtol=1e-9)
        np.testing.assert_allclose(t.history["residual"], b.history["residual"], rtol=1e-9)
        assert t.first_reached == b.first_reached


def test_the_practical_stop_is_the_builtins(problem):
    step = 1.0 / problem.norm**2
    (b,) = bh.solve(problem, "ista", alpha=[0.1], max_iter=5000, tol=1e-9, step=step)
    (t,) = bh.solve(problem, plain_ista, alpha=[0.1], max_iter=5000, tol=1e-9, step=step)
    assert b.status == t.status == "converged" and t.iterations == b.iterations < 5000


def test_alpha_above_one_stops_at_once_as_the_builtin(problem):
    """x_1 = 0 for tau > ||A^* y||_inf: the relative change from x_0 = 0 is 0 at once."""
    (b,) = bh.solve(problem, "ista", alpha=[1.5], max_iter=100, tol=1e-10)
    (t,) = bh.solve(problem, plain_ista, alpha=[1.5], max_iter=100, tol=1e-10,
                    step=1.0 / problem.norm**2)
    assert b.iterations == t.iterations == 1 and b.status == t.status == "converged"
    assert not t.x.any() and t.products == 2


def test_exact_answer_and_references_per_tau(problem):
    taus = problem.tau([0.05, 0.3])
    truths = bh.truth.lasso(problem, taus)
    x_lasso = np.stack([t.x for t in truths], axis=1)
    traces = bh.solve(problem, plain_ista, tau=taus, max_iter=20000, tol=1e-13,
                      references={"x_lasso": x_lasso})
    for j, t in enumerate(traces):
        err = np.linalg.norm(t.x - x_lasso[:, j]) / np.linalg.norm(x_lasso[:, j])
        assert err < 1e-6
        assert t.history["err_x_lasso"].iloc[-1] == pytest.approx(err, rel=1e-6)
        assert 0 < t.first_reached["x_lasso"][1e-4] <= t.iterations


def test_set_up_is_inside_seconds(problem):
    t = bh.solve(problem, slow_setup, alpha=0.1)
    assert t.seconds >= 0.3
    assert t.status == "max_iter" and t.iterations == 0  # no callback, no claim


def test_products_it_cannot_see_are_not_counted_or_declared(problem):
    t = bh.solve(problem, raw_uncounted, alpha=0.1, max_iter=30, tol=0)
    assert t.products is None and "np.asarray(A)" in t.info["products_not_counted"]
    d = bh.solve(problem, raw_declared, alpha=0.1, max_iter=30, tol=0)
    assert d.iterations == 30 and d.products == 60


def test_an_operator_problem_is_counted_too():
    p = bh.instances.make("partial_dct", seed=0, m=64, n=256, k=4)
    t = bh.solve(p, plain_ista, alpha=0.1, max_iter=40, tol=0, step=1.0 / p.norm**2)
    assert t.products == 80
    r = bh.solve(p, raw_uncounted, alpha=0.1, max_iter=5, tol=0)
    assert r.products is None


def test_the_claim_is_the_status_and_is_audited(problem):
    t = bh.solve(problem, false_claim, alpha=0.1)
    assert t.status == "converged" and t.iterations == 3 and t.message == "done"
    assert t.info["claims_converged"] is True
    quiet = bh.solve(problem, honest_bp_as_lasso, alpha=0.1, max_iter=7, tol=0)
    assert quiet.status == "max_iter" and quiet.info["claims_converged"] is None


def _returning(value):
    def box(A, y, tau, *, max_iter, callback):
        return value(A) if callable(value) else value
    return bh.method(box, name="bad_box")


@pytest.mark.parametrize(("value", "message"), [
    (lambda A: np.zeros(A.shape[1] - 1), r"method 'bad_box' returned x of shape \(119,\); "
                                         r"expected \(120,\)"),
    (lambda A: np.full(A.shape[1], np.nan), "returned x with 120 non-finite entries"),
    ("x", "returned str; expected x, an array of 120 numbers"),
    (lambda A: bh.Result(np.zeros(A.shape[1]), iterations=-1), "iterations=-1"),
    (lambda A: bh.Result(np.zeros(A.shape[1]), converged="yes"), "converged='yes'"),
])
def test_each_bad_return_is_one_line_naming_the_method(problem, value, message):
    with pytest.raises(bh.errors.SolverError, match=message):
        bh.solve(problem, _returning(value), alpha=0.1)


def test_a_wrong_iterate_in_the_callback_is_named(problem):
    @bh.method
    def short(A, y, tau, *, max_iter, callback):
        callback(np.zeros(3))
        return np.zeros(A.shape[1])

    with pytest.raises(bh.errors.SolverError, match=r"'short' handed callback an iterate "
                                                    r"of shape \(3,\); expected \(120,\)"):
        bh.solve(problem, short, alpha=0.1)


def test_an_exception_of_the_box_names_it(problem):
    @bh.method
    def broken(A, y, tau, *, max_iter, callback):
        return 1 / 0

    with pytest.raises(bh.errors.SolverError, match=r"method 'broken' raised "
                                                    r"ZeroDivisionError at tau = "):
        bh.solve(problem, broken, alpha=0.1)


def test_decorator_errors():
    with pytest.raises(bh.errors.InvalidParameter, match="solves='qp'"):
        bh.method(solves="qp")
    with pytest.raises(bh.errors.InvalidParameter, match="products=-1"):
        bh.method(solves="bp", products=-1)
    with pytest.raises(bh.errors.InvalidParameter, match=r"must take \(A, y, tau\)"):
        bh.method(lambda A, y: None)


def test_settings_are_checked_by_name(problem):
    with pytest.raises(bh.errors.InvalidParameter, match="has no setting 'stpe'"):
        bh.solve(problem, plain_ista, alpha=0.1, stpe=0.1)


def test_tol_without_a_callback_warns(problem):
    with pytest.warns(bh.algorithms.ToleranceWarning, match="neither takes tol nor calls "
                                                           "callback"):
        bh.solve(problem, false_claim, alpha=0.1, tol=1e-12)


def test_a_plain_function_of_the_common_signature_is_accepted(problem):
    def builtin_ista(problem, taus, *, max_iter, tol, references=None):
        return bh.algorithms.ista(problem, taus, max_iter=max_iter, tol=tol,
                                  references=references)

    t = bh.solve(problem, builtin_ista, alpha=0.1, max_iter=10, tol=0)
    assert t.iterations == 10 and t.products == 20


def test_a_hand_built_trace_without_history_is_refused_by_name(problem):
    def hand_built(problem, taus, *, max_iter, tol, references=None):
        return [bh.algorithms.Trace(algorithm="hand", x=np.zeros(problem.n), iterations=1,
                                    status="converged", tau=float(t), alpha=0.0,
                                    history=pd.DataFrame()) for t in taus]

    with pytest.raises(bh.errors.SolverError, match="'hand_built', trace 0: the Trace has no "
                                                    "history"):
        bh.solve(problem, hand_built, alpha=0.1)


def test_a_method_runs_from_a_case_file_and_its_false_claim_is_reported(tmp_path, monkeypatch):
    from benchharness.cli import main

    monkeypatch.setenv("BENCHHARNESS_CACHE", str(tmp_path / "cache"))
    case = tmp_path / "mine.toml"
    case.write_text(f'''
seeds = 1
beta = [0.0]
max_iter = 2000
tol = 1e-10

[[instances]]
family = "gaussian"
m = 30
n = 90
k = 4

[algorithms."{__name__}:plain_ista"]
alpha = [0.1]

[algorithms."{__name__}:false_claim"]
alpha = [0.1]

[algorithms."{__name__}:raw_uncounted"]
alpha = [0.1]
''')
    assert main(["run", str(case), "--out", str(tmp_path / "run")]) == 0
    df = bh.load(tmp_path / "run")
    by = df.set_index(df["algorithm"].astype(str).str.rpartition(":")[2])
    assert bool(by.loc["plain_ista", "solved"]) and by.loc["plain_ista", "products"] > 0
    assert by.loc["plain_ista", "claim_held"] is True or by.loc["plain_ista", "claim_held"]
    assert by.loc["false_claim", "status"] == "converged"
    assert not by.loc["false_claim", "claim_held"]
    assert pd.isna(by.loc["raw_uncounted", "products"])
    report = (tmp_path / "run" / "report.md").read_text()
    assert f"{__name__}:false_claim on " in report and "claims converged" in report
    assert "not counted" in report


@bh.method(solves="lasso")
def scales_in_place(A, y, tau, *, max_iter):
    """Writes into the entries it was handed (numpy lets a read-only view be made
    writeable again when its base is writeable)."""
    M = np.asarray(A)
    M.flags.writeable = True
    M *= 2.0
    return np.zeros(A.shape[1])


def test_a_box_cannot_change_a_for_the_cells_after_it(problem):
    """The entries are handed over in immutable memory: the write fails the box's cell,
    and the problem's A, and ISTA's result on it after, are unchanged."""
    A = problem.A.copy()
    before = bh.solve(problem, "ista", alpha=0.1, max_iter=50, tol=0)
    with pytest.raises(bh.errors.SolverError, match="method 'scales_in_place' raised ValueError"):
        bh.solve(problem, scales_in_place, alpha=0.1, max_iter=5)
    assert np.array_equal(problem.A, A)
    after = bh.solve(problem, "ista", alpha=0.1, max_iter=50, tol=0)
    assert after.status == before.status and np.array_equal(after.x, before.x)


def _keeping(what):
    kept = {}

    @bh.method(solves="lasso", name=f"keeps_{what}")
    def box(A, y, tau, *, max_iter, callback):
        kept.setdefault("A", A)
        kept.setdefault("callback", callback)
        x = np.zeros(A.shape[1])
        for _ in range(max_iter):
            g = kept["A"].H @ (y - kept["A"] @ x) if what == "A" else A.H @ (y - A @ x)
            x = x + 0.1 * g
            if (kept["callback"] if what == "callback" else callback)(x):
                break
        return x

    return box


@pytest.mark.parametrize("what", ["A", "callback"])
def test_the_a_or_callback_of_an_earlier_tau_fails_the_later_call(problem, what):
    """Products with the A of tau 1 made during tau 2 counted on tau 1's finished trace
    (tau 2 said 0 products), and tau 1's callback stopped tau 2 at once (0 iterations):
    now the later call fails, naming the method and the tau whose A it kept."""
    box = _keeping(what)
    first = bh.solve(problem, box, alpha=0.1, max_iter=20, tol=0)  # one tau: fine
    assert first.iterations == 20 and first.products == 40
    with pytest.raises(bh.errors.SolverError,
                       match=f"method 'keeps_{what}' used the A or callback of its call "
                             "at tau = "):
        bh.solve(problem, _keeping(what), alpha=[0.1, 0.2], max_iter=20, tol=0)


@bh.method(solves="lasso", products=1)
def under_declared(A, y, tau, *, max_iter, callback):
    x = np.zeros(A.shape[1])
    for _ in range(max_iter):
        x = x + 0.1 * (A.H @ (y - A @ x))  # two counted products an iteration
        if callback(x):
            break
    return x


@bh.method(solves="lasso", products=2)
def declared_but_silent(A, y, tau, *, max_iter):
    M = np.asarray(A)
    x = np.zeros(M.shape[1])
    for _ in range(max_iter):
        x = x + 0.1 * M.T @ (y - M @ x)
    return x  # no callback, no Result.iterations


def test_declared_products_are_never_below_the_count_and_never_a_guess(problem):
    """products=1 on a box whose A counted 2 an iteration reports the count (not half);
    products=2 on a box that reports no iterations is NA, with the reason (was 0)."""
    under = bh.solve(problem, under_declared, alpha=0.1, max_iter=30, tol=0)
    assert under.iterations == 30 and under.products == 60
    silent = bh.solve(problem, declared_but_silent, alpha=0.1, max_iter=30)
    assert silent.products is None
    assert "reported no iterations" in silent.info["products_not_counted"]


@pytest.mark.parametrize(("returned", "message"), [
    ("complex", "returned x with complex entries; the data are real"),
    ("callback complex", "handed callback an iterate with complex entries"),
    ("callback shape", r"handed callback an iterate of shape \(10, 12\); expected \(120,\)"),
    ("residual shape", r"handed callback a residual of shape \(3,\); expected y - A x"),
    ("info", "returned info=\\[1, 2\\]; expected a mapping"),
    ("exit", r"called sys.exit\(3\) at tau ="),
])
def test_more_bad_returns_are_one_line_naming_the_method(problem, returned, message):
    """Each was accepted before: the imaginary part dropped, a (10, 12) iterate or a
    residual of any shape recorded, a raw TypeError, or the whole run ended."""
    import sys

    @bh.method(solves="lasso", name="odd")
    def odd(A, y, tau, *, max_iter, callback):
        x = np.zeros(A.shape[1])
        if returned == "callback complex":
            callback(x + 1j)
        if returned == "callback shape":
            callback(x.reshape(10, 12))
        if returned == "residual shape":
            callback(x, residual=np.ones(3))
        if returned == "exit":
            sys.exit(3)
        if returned == "info":
            return bh.Result(x, info=[1, 2])
        return x + 5j if returned == "complex" else x

    with pytest.raises(bh.errors.SolverError, match=f"method 'odd' {message}"):
        bh.solve(problem, odd, alpha=0.1, max_iter=5)


def test_complex_zeros_on_real_data_are_real_and_the_harness_keeps_its_info(problem):
    @bh.method(solves="lasso", name="zeros_c")
    def zeros_c(A, y, tau, *, max_iter):
        return bh.Result(np.zeros(A.shape[1], dtype=complex), iterations=1,
                         info={"callback_calls": 999, "mine": 1})

    t = bh.solve(problem, zeros_c, alpha=0.1, max_iter=5)
    assert t.x.dtype == np.float64 and t.info["callback_calls"] == 0 and t.info["mine"] == 1


def test_an_unknown_setting_lists_the_settings_without_a_default_too(problem):
    @bh.method(solves="lasso")
    def needs_step(A, y, tau, *, max_iter, step):
        return np.zeros(A.shape[1])

    with pytest.raises(bh.errors.InvalidParameter,
                       match="has no setting 'stp'; its settings: step$"):
        bh.solve(problem, needs_step, alpha=0.1, stp=0.5)


def test_fewer_iterations_than_iterates_handed_over_is_one_line(problem):
    """Result(iterations=5) after 20 callbacks: the history's rows 1..20 would end with
    a row at iteration 5 (two rows at 5, first_reached lost); now one SolverError."""
    @bh.method(solves="lasso", name="undercounts")
    def undercounts(A, y, tau, *, max_iter, callback):
        x = np.zeros(A.shape[1])
        for _ in range(20):
            x = x + 0.1 * (A.H @ (y - A @ x))
            callback(x)
        return bh.Result(x, iterations=5)

    with pytest.raises(bh.errors.SolverError,
                       match="method 'undercounts' returned iterations=5 after handing "
                             "callback 20 iterates"):
        bh.solve(problem, undercounts, alpha=0.1, max_iter=50, tol=0)
