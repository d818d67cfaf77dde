"""Exact LASSO truths: planted minimizers, zero above tau_max, KKT on a tau grid, LARS and
OSQP vs Clarabel, one canonicalization for all tau, and statuses instead of exceptions."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest

import benchharness as bh
from benchharness.errors import InvalidParameter

from .conftest import TOL, rel

CERTIFIED_LASSO = [
    dict(m=m, n=n, k=k, complex=c, dynamic_range=d, lam=lam)
    for (m, n, k), c, d, lam in itertools.product(
        [(20, 60, 4), (30, 90, 6)], (False, True), ("low", "high"), (0.05, 0.5)
    )
]


def _id(params: dict) -> str:
    c = "complex" if params["complex"] else "real"
    return f"{c}-{params['m']}x{params['n']}-{params['dynamic_range']}-lam{params['lam']}"


def _kkt(p: bh.Problem, x: np.ndarray, tau: float) -> tuple[float, float]:
    """Independent KKT check: (max |g_S - tau sign(x_S)| / tau, max |g_off| / tau)."""
    g = p.A.conj().T @ (p.y - p.A @ x)
    S = np.flatnonzero(x)
    on = np.abs(g[S] - tau * x[S] / np.abs(x[S])).max() / tau if S.size else 0.0
    off = np.abs(np.delete(g, S)).max() / tau
    return float(on), float(off)


@pytest.mark.parametrize("params", CERTIFIED_LASSO, ids=_id)
def test_certified_lasso_truth_is_the_planted_minimizer(params):
    p = bh.instances.make("certified_lasso", seed=0, **params)
    [t] = bh.truth.lasso(p, [p.meta["lam"]], cache=False)
    assert t.status == "certified", t.message
    assert t.kind == "lasso" and t.tau == p.meta["lam"]
    assert rel(t.x, p.x_true) <= TOL["planted"]
    assert np.array_equal(np.flatnonzero(t.x), np.asarray(p.meta["support"]))


@pytest.mark.parametrize("complex_", [False, True])
@pytest.mark.parametrize("alpha", [1.0, 1.5, 10.0])
def test_tau_at_or_above_tau_max_gives_exactly_zero(alpha, complex_):
    p = bh.instances.make("gaussian", seed=4, m=20, n=60, k=3, beta=0.05, complex=complex_)
    [t] = bh.truth.lasso(p, [p.tau(alpha)], cache=False)
    assert t.status == "certified", t.message
    assert not np.any(t.x)
    assert t.objective == pytest.approx(0.5 * np.linalg.norm(p.y) ** 2, rel=1e-15)
    assert t.certificate["kkt_residual"] == 0.0


@pytest.mark.parametrize("complex_", [False, True])
def test_kkt_holds_on_a_tau_grid(complex_):
    p = bh.instances.make("gaussian", seed=5, m=25, n=75, k=4, beta=0.05, complex=complex_)
    alphas = [0.001, 0.01, 0.05, 0.2, 0.5, 0.9]
    truths = bh.truth.lasso(p, p.tau(alphas), cache=False)
    assert [t.tau for t in truths] == list(p.tau(alphas))
    for t in truths:
        assert t.status == "certified", t.message
        on, off = _kkt(p, t.x, t.tau)
        assert on <= TOL["kkt"]
        assert off < 1
        assert t.certificate["kkt_residual"] <= TOL["kkt"]
    # the path shrinks: the l1 norm decreases with tau
    l1 = [np.abs(t.x).sum() for t in truths]
    assert all(a > b for a, b in itertools.pairwise(l1))


@pytest.mark.parametrize("second", ["auto", "osqp"])
@pytest.mark.parametrize("seed,matrix", [(0, "gaussian"), (1, "bernoulli")])
def test_the_second_solver_agrees_with_clarabel_on_real_lasso(seed, matrix, second):
    p = bh.instances.make(matrix, seed=seed, m=30, n=90, k=5, beta=0.05)
    for t in bh.truth.lasso(p, p.tau([0.01, 0.1, 0.5]), cache=False, second_solver=second):
        assert t.status == "certified", t.message
        assert t.second_solver == ("lars" if second == "auto" else "osqp")
        assert t.info["certified_from"] == "primary"
        assert t.solver_distance <= TOL["agree_real"]
        assert t.info["second_to_truth"] <= TOL["agree_real"]


def test_direct_clarabel_is_the_complex_second_solver():
    p = bh.instances.make("gaussian", seed=2, m=20, n=60, k=3, beta=0.05, complex=True)
    for t in bh.truth.lasso(p, p.tau([0.05, 0.5]), cache=False):
        assert t.status == "certified", t.message
        assert t.second_solver == "clarabel"
        assert t.solver_distance <= TOL["agree_complex"]


def test_batch_equals_one_tau_at_a_time():
    p = bh.instances.make("gaussian", seed=6, m=20, n=60, k=3, beta=0.05)
    taus = p.tau([0.02, 0.2, 0.6])
    batch = bh.truth.lasso(p, taus, cache=False)
    for t, tau in zip(batch, taus, strict=True):
        [single] = bh.truth.lasso(p, [tau], cache=False)
        assert single.status == t.status == "certified"
        assert rel(t.x, single.x) <= TOL["kkt"]


def test_the_parameter_program_is_canonicalized_once():
    p = bh.instances.make("gaussian", seed=7, m=15, n=45, k=3, beta=0.05)
    prog = bh.truth.LassoProgram(p.A, p.y)
    assert prog.problem.is_dpp()
    settings = bh.truth.TruthSettings()
    first = prog.solve(0.5 * p.tau_max, settings)
    compiled = prog.problem._cache.param_prog  # CVXPY's parameter -> data map
    second = prog.solve(0.1 * p.tau_max, settings)
    assert first.found and second.found
    assert compiled is not None and prog.problem._cache.param_prog is compiled
    # the re-solve is the LASSO at the new tau, not a stale answer
    assert rel(first.x, second.x) > 1e-3


@pytest.mark.parametrize("taus", [[0.0], [-1.0], [np.nan], [], [np.inf]])
def test_bad_taus_raise_invalid_parameter(taus):
    p = bh.instances.make("gaussian", seed=0, m=10, n=30, k=2)
    with pytest.raises(InvalidParameter):
        bh.truth.lasso(p, taus)


def test_time_limit_gives_timeout_for_every_tau():
    p = bh.instances.make("gaussian", seed=0, m=60, n=200, k=5, beta=0.05)
    truths = bh.truth.lasso(p, p.tau([0.1, 0.5]), time_limit=1e-4, cache=False)
    assert [t.status for t in truths] == ["timeout", "timeout"]
    assert all(t.x is None and t.objective == float("inf") for t in truths)


def test_large_operator_on_all_columns_is_a_status_for_every_tau():
    p = bh.instances.make("partial_dct", seed=0, m=100, n=2**16, k=4)
    truths = bh.truth.lasso(p, [0.1, 0.2], cache=False, working_set=False)
    assert [t.status for t in truths] == ["solver_failed", "solver_failed"]
    assert all("LinearOperator" in t.message for t in truths)


def test_small_operator_lasso_is_densified():
    p = bh.instances.make("partial_dct", seed=1, m=30, n=96, k=3, beta=0.05)
    [t] = bh.truth.lasso(p, [p.tau(0.1)], cache=False)
    assert t.status == "certified", t.message
    on, off = _kkt(bh.Problem(p.dense(), p.y), t.x, t.tau)
    assert on <= TOL["kkt"] and off < 1


@pytest.mark.slow
def test_noisy_imaging_lasso_is_certified():
    """Where BP is numerically infeasible (noise on a rank-deficient A), LASSO is the truth."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        p = bh.instances.make("array_imaging", seed=0, beta=0.05)
    [t] = bh.truth.lasso(p, [p.tau(0.05)], cache=False)
    assert t.status == "certified", t.message
    on, off = _kkt(p, t.x, t.tau)
    assert on <= TOL["kkt"] and off < 1


# -- working sets -------------------------------------------------------------------------------
@pytest.mark.parametrize("complex_", [False, True])
def test_working_set_truth_equals_the_full_truth(complex_):
    # n = 300 > 64 columns: the working set starts smaller than A and has to grow
    p = bh.instances.make("gaussian", seed=8, m=30, n=300, k=4, beta=0.05, complex=complex_)
    taus = p.tau([0.005, 0.05, 0.3])
    ws = bh.truth.lasso(p, taus, cache=False)
    full = bh.truth.lasso(p, taus, cache=False, working_set=False)
    for a, b in zip(ws, full, strict=True):
        assert a.status == b.status == "certified", (a.message, b.message)
        assert rel(a.x, b.x) <= TOL["kkt"]
        assert b.info["working_set"] == p.n
    assert ws[0].info["working_set"] < p.n  # ... and it did save columns
    assert any(t.info["working_set_rounds"] > 1 for t in ws)


def test_working_set_grows_until_kkt_holds_everywhere():
    from benchharness.truth import working_set
    from benchharness.truth.conditioning import condition

    p = bh.instances.make("certified_lasso", seed=9, m=25, n=120, k=5, lam=0.05)
    c = condition(p.A, p.y, compress=True)
    tau = c.tau_in(p.meta["lam"])
    [run] = working_set.solve_lasso(c.A, c.y, np.array([tau]), bh.truth.TruthSettings(),
                                    initial_size=3)  # far too small on purpose
    assert run.rounds > 1 and run.programs >= 1
    assert set(p.meta["support"]) <= set(run.columns)
    x = c.x_out(run.outcome.x)
    assert rel(x, p.x_true) <= 1e-6  # the raw interior-point answer, before refinement
    g = np.abs(c.A.T @ (c.y - c.A @ run.outcome.x)) / tau
    assert g.max() <= 1 + 1e-6  # KKT holds on every column, not just the working set


def test_one_failing_tau_is_a_status_and_the_others_are_solved(monkeypatch):
    from benchharness.truth.solvers import cvxpy_

    real_run = cvxpy_.run
    calls = []

    def second_call_fails(prob, settings, **kw):
        calls.append(1)
        if len(calls) == 2:  # taus are solved from the largest down: the middle one
            return cvxpy_.CvxpyRun("failed", 0.0, 0.0, 0.0, -1, "injected: numerical error")
        return real_run(prob, settings, **kw)

    monkeypatch.setattr(cvxpy_, "run", second_call_fails)
    p = bh.instances.make("gaussian", seed=3, m=20, n=60, k=3, beta=0.05)
    truths = bh.truth.lasso(p, p.tau([0.05, 0.2, 0.6]), cache=False)
    assert [t.status for t in truths] == ["certified", "solver_failed", "certified"]
    assert truths[1].x is None and "injected" in truths[1].message
    assert len(calls) == 3


def test_a_bad_tau_is_shown_as_a_plain_number():
    p = bh.instances.make("gaussian", seed=0, m=20, n=50, k=2)
    with pytest.raises(InvalidParameter, match=r"got -1\.0$"):
        bh.truth.lasso(p, [-1.0])


def test_one_lars_path_gives_soft_thresholding_on_an_orthonormal_design():
    """A^T A = I: the LASSO solution is soft thresholding of A^T y at tau, at every tau
    read off the one path (between its kinks, at a kink, above ||A^T y||_inf)."""
    from benchharness.truth.solvers import lars_

    rng = np.random.default_rng(5)
    A = np.linalg.qr(rng.standard_normal((30, 10)))[0]
    y = rng.standard_normal(30)
    g = A.T @ y
    taus = np.r_[np.sort(np.abs(g))[[2, 5]], 0.3 * np.abs(g).max(), 1e-3, 2 * np.abs(g).max()]
    outs = lars_.solve_lasso(A, y, taus, bh.truth.TruthSettings())
    for tau, out in zip(taus, outs, strict=True):
        assert out.found and out.solver == "lars"
        soft = np.sign(g) * np.maximum(np.abs(g) - tau, 0)
        np.testing.assert_allclose(out.x, soft, rtol=0, atol=1e-12)
    assert outs[0].seconds > 0 and all(o.seconds == 0 for o in outs[1:])  # one path


def test_a_truth_refined_from_the_second_solver_needs_the_primary_close(monkeypatch):
    """When only the LARS x refines to a certificate, the primary must still be within
    1e-4 of that truth: here its x is made 1e-2 off, and the status says so."""
    from benchharness.truth import lasso_truth
    from benchharness.truth.lasso_certificate import lasso_optimality_check as real

    p = bh.instances.make("gaussian", seed=3, m=30, n=90, k=4, beta=0.05)
    [good] = bh.truth.lasso(p, p.tau([0.05]), cache=False)
    assert good.status == "certified" and good.info["certified_from"] == "primary"
    calls = []

    def primary_fails_first(A, y, x, tau, **kw):
        calls.append(1)
        x_hat, cert = real(A, y, x, tau, **kw)
        if len(calls) == 1:  # the primary's x: pretend its refinement failed
            cert = dataclasses.replace(cert, passed=False, unique=False)
        return x_hat, cert

    monkeypatch.setattr(lasso_truth, "lasso_optimality_check", primary_fails_first)
    [t] = bh.truth.lasso(p, p.tau([0.05]), cache=False)
    assert t.info["certified_from"] == "second" and t.status == "certified", t.message
    assert rel(t.x, good.x) <= TOL["planted"]
    far = dataclasses.replace(t, info={**t.info, "primary_to_truth": 1e-2})
    off = lasso_truth._primary_confirms(far)
    assert off.status == "disagreement" and "primary's x is 1.00e-02" in off.message
