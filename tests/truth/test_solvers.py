"""The solver backends one by one: answers, dual sign conventions, statuses, the table of
which second solver serves which problem."""

from __future__ import annotations

import cvxpy as cp
import numpy as np
import pytest

import benchharness as bh
from benchharness.errors import InvalidParameter, SolverError
from benchharness.truth.settings import TruthSettings
from benchharness.truth.solvers import clarabel_, cvxpy_, highs_, osqp_, resolve_second

from .conftest import TOL, rel

SETTINGS = TruthSettings()


def _certified(complex_: bool, seed: int = 0):
    return bh.instances.make("certified", seed=seed, m=20, n=60, k=3, complex=complex_)


def _infeasible(complex_: bool):
    rng = np.random.default_rng(0)
    A = rng.standard_normal((8, 24)) + (1j * rng.standard_normal((8, 24)) if complex_ else 0)
    A[2] = 0.0
    return A, np.ones(8, dtype=A.dtype)


@pytest.mark.parametrize("kind,complex_,expected", [
    ("bp", False, "highs"), ("bp", True, "clarabel"),
    ("lasso", False, "osqp"), ("lasso", True, "clarabel"),
])
def test_auto_second_solver_table(kind, complex_, expected):
    assert resolve_second("auto", kind, complex_) == expected
    assert resolve_second("clarabel", kind, complex_) == "clarabel"


@pytest.mark.parametrize("name,kind,complex_", [
    ("highs", "bp", True), ("highs", "lasso", False), ("osqp", "bp", False),
    ("osqp", "lasso", True), ("scs", "bp", False),
])
def test_second_solver_that_does_not_fit_is_refused(name, kind, complex_):
    with pytest.raises(InvalidParameter):
        resolve_second(name, kind, complex_)


@pytest.mark.parametrize("backend,complex_", [
    (highs_.solve_bp, False), (clarabel_.solve_bp, False), (clarabel_.solve_bp, True),
])
def test_bp_backends_solve_and_their_duals_certify(backend, complex_):
    p = _certified(complex_)
    out = backend(p.A, p.y, SETTINGS)
    assert out.status == "optimal" and out.found
    assert rel(out.x, p.x_true) <= (TOL["agree_complex"] if complex_ else TOL["agree_real"])
    # the dual's sign convention: A^* w in d||x||_1, so it proves optimality. (Uniqueness
    # needs a strict dual: a simplex vertex's dual is often degenerate, with |A^* w| = 1
    # off the support; Clarabel's interior-point dual is strict.)
    x_hat, c = bh.truth.heuristic_optimality_check(p.A, p.y, out.x, duals=[out.dual],
                                                   use_lp=False)
    assert c.passed and c.method in ("solver_dual", "least_squares")
    assert c.certified or backend is highs_.solve_bp
    w_check = bh.truth.check_bp(p.A, p.y, p.x_true, w=out.dual,
                                support=np.flatnonzero(p.x_true))
    assert w_check.dual_infeasibility <= 1e-6 and w_check.sign_residual <= 1e-5


@pytest.mark.parametrize("backend,complex_", [
    (highs_.solve_bp, False), (clarabel_.solve_bp, False), (clarabel_.solve_bp, True),
])
def test_bp_backends_report_infeasibility(backend, complex_):
    A, y = _infeasible(complex_)
    out = backend(A, y, SETTINGS)
    assert out.status == "infeasible" and out.x is None


def test_cvxpy_run_maps_infeasible_and_timeout():
    A, y = _infeasible(False)
    x = cp.Variable(A.shape[1])
    prob = cp.Problem(cp.Minimize(cp.norm1(x)), [A @ x == y])
    assert cvxpy_.run(prob, SETTINGS).status == "infeasible"
    p = bh.instances.make("gaussian", seed=0, m=60, n=200, k=5, beta=0.05)
    x = cp.Variable(p.n)
    prob = cp.Problem(cp.Minimize(cp.norm1(x)), [p.A @ x == p.y])
    run = cvxpy_.run(prob, TruthSettings(time_limit=1e-4))
    assert run.status == "timeout" and "time limit" in run.message


@pytest.mark.parametrize("backend,complex_", [
    (osqp_.solve_lasso, False), (clarabel_.solve_lasso, False), (clarabel_.solve_lasso, True),
])
def test_lasso_backends_find_the_planted_minimizer(backend, complex_):
    p = bh.instances.make("certified_lasso", seed=0, m=20, n=60, k=3, lam=0.1,
                          complex=complex_)
    lam = p.meta["lam"]
    [out] = backend(p.A, p.y, np.array([lam]), SETTINGS)
    assert out.status == "optimal"
    tol = TOL["agree_complex"] if complex_ else TOL["agree_real"]
    assert rel(out.x, p.x_true) <= tol


def test_osqp_polishing_lands_on_the_exact_solution():
    """The pitfall: unpolished ADMM is 1e-2..1e-3 off; polished it is the active-set solution."""
    p = bh.instances.make("certified_lasso", seed=3, m=30, n=90, k=5, lam=0.05)
    [out] = osqp_.solve_lasso(p.A, p.y, np.array([p.meta["lam"]]), SETTINGS)
    assert "polishing succeeded" in out.message
    assert rel(out.x, p.x_true) <= 1e-10


@pytest.mark.parametrize("start", ["exact", "zero", "wrong_support", "flipped_signs"])
def test_osqp_warm_start_moves_only_where_admm_begins(start):
    """A wrong start costs OSQP iterations, never the answer: it checks its own optimality."""
    p = bh.instances.make("certified_lasso", seed=3, m=30, n=90, k=5, lam=0.05)
    x = p.x_true
    S = np.flatnonzero(x)
    x0 = {"exact": x, "zero": np.zeros_like(x),
          "wrong_support": np.roll(x, 7),  # same values on 5 wrong columns
          "flipped_signs": np.where(np.isin(np.arange(x.size), S[:2]), -x, x)}[start]
    [out] = osqp_.solve_lasso(p.A, p.y, np.array([p.meta["lam"]]), SETTINGS, starts=[x0])
    assert out.status == "optimal", out.message
    assert rel(out.x, p.x_true) <= 1e-10


def test_osqp_solves_taus_far_apart_in_one_call():
    """Regression: one OSQP setup shared by all taus kept the cost scaling of the first, and
    alpha = 0.5 after alpha = 0.001 ended 'solved inaccurate' after 20,000 iterations."""
    p = bh.instances.make("gaussian", seed=0, m=60, n=200, k=6, beta=0.05)
    taus = p.tau([0.001, 0.5])
    truths = bh.truth.lasso(p, taus, cache=False)
    assert [t.status for t in truths] == ["certified", "certified"]
    outs = osqp_.solve_lasso(p.A, p.y, np.asarray(taus), SETTINGS, starts=[t.x for t in truths])
    for o, t in zip(outs, truths, strict=True):
        assert o.status == "optimal" and "polishing succeeded" in o.message, o.message
        assert o.iterations < 1000  # 25 measured
        assert rel(o.x, t.x) <= 1e-10


def test_osqp_time_limit_is_a_status():
    p = bh.instances.make("gaussian", seed=0, m=60, n=200, k=5, beta=0.05)
    outs = osqp_.solve_lasso(p.A, p.y, np.array([0.1, 0.2]) * p.tau_max,
                             TruthSettings(time_limit=1e-6))
    assert [o.status for o in outs] == ["timeout", "timeout"]


def test_highs_refuses_complex_data():
    p = _certified(True)
    with pytest.raises(TypeError):
        highs_.solve_bp(p.A, p.y, SETTINGS)


@pytest.mark.parametrize("call", [
    lambda A, y: highs_.solve_bp(A, y, SETTINGS),
    lambda A, y: clarabel_.solve_bp(A, y, SETTINGS),
    lambda A, y: osqp_.solve_lasso(A, y, np.array([0.1]), SETTINGS),
    lambda A, y: clarabel_.solve_lasso(A, y, np.array([0.1]), SETTINGS),
], ids=["highs", "clarabel-bp", "osqp", "clarabel-lasso"])
def test_data_a_solver_refuses_is_a_wrapped_solver_error(call):
    A = np.random.default_rng(0).standard_normal((5, 12))
    with pytest.raises(SolverError) as info:
        call(A, np.ones(4))  # y of the wrong length: a bug in the caller, not a status
    assert info.value.__cause__ is not None
