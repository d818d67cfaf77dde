"""Column generation for BP: equal to the full-size solve, repaired from bad working sets,
the LARS second solver, operators without a dense solve, the stored certificate."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy.sparse.linalg import aslinearoperator

import benchharness as bh
from benchharness.errors import InvalidParameter
from benchharness.truth import bp_one_point, bp_restricted, bp_truth, column_generation
from benchharness.truth.settings import DEFAULT_TOL, TruthSettings
from benchharness.truth.solvers import lars_

from .conftest import TOL, full_bp, rel

# (name, family, params): real and complex, noiseless (planted certificate) and noisy
# (the BP solution has about m nonzeros, 2m - 1 for complex data).
CASES = [
    ("real-noiseless", "certified", dict(seed=0, m=30, n=90, k=6)),
    ("complex-noiseless", "certified", dict(seed=1, m=30, n=90, k=6, complex=True)),
    ("real-noisy", "gaussian", dict(seed=0, m=30, n=90, k=5, beta=0.05)),
    ("complex-noisy", "gaussian", dict(seed=0, m=25, n=75, k=4, beta=0.05, complex=True)),
    ("bernoulli-noisy", "bernoulli", dict(seed=2, m=30, n=90, k=5, beta=0.05)),
]


def _make(family: str, params: dict) -> bh.Problem:
    return bh.instances.make(family, **params)


def _assert_equal_to_full(t: bh.truth.Truth, full) -> None:
    assert t.status == "certified", t.message
    assert full.certified, full.message
    assert rel(t.x, full.x) <= TOL["planted"]
    assert t.objective == pytest.approx(full.objective, rel=TOL["planted"])


@pytest.mark.parametrize("name,family,params", CASES, ids=[c[0] for c in CASES])
def test_column_generation_equals_the_full_solve(name, family, params):
    p = _make(family, params)
    t = bh.truth.basis_pursuit(p, cache=False)
    full = full_bp(p)
    _assert_equal_to_full(t, full)
    assert t.info["working_set_end"] == "converged"
    assert t.info["working_set"] <= p.n
    # weak duality: the final restricted dual is feasible on all columns and its bound
    # meets the objective
    assert t.info["max_violation"] <= column_generation.PRICE_TOL
    assert t.info["cg_lower_bound"] == pytest.approx(t.objective, rel=1e-6)
    cplx = params.get("complex", False)
    assert t.second_solver == ("clarabel" if cplx else "lars")
    assert t.solver_distance <= (TOL["agree_complex"] if cplx else TOL["agree_real"])
    if family == "certified":
        assert rel(t.x, p.x_true) <= TOL["planted"]


@pytest.mark.slow
def test_column_generation_equals_the_full_solve_on_the_rank_deficient_imaging_matrix(imaging):
    p, t = imaging  # the session's truth: method "cg" by default
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        full = full_bp(p)
    _assert_equal_to_full(t, full)
    assert t.info["compressed"] is True
    assert t.info["working_set"] < p.n
    assert rel(t.x, p.x_true) <= TOL["planted"]


def test_an_infeasible_first_working_set_is_repaired():
    # Noisy data need rank A_W = m: three columns cannot reach y.
    p = bh.instances.make("gaussian", seed=0, m=30, n=90, k=5, beta=0.05)
    full = full_bp(p)
    t = bh.truth.basis_pursuit(p, cache=False, initial_columns=np.array([0, 1, 2]))
    _assert_equal_to_full(t, full)
    assert t.info["initial"] == "given" and t.info["initial_size"] == 3
    assert t.info["feasibility_rounds"] >= 1


@pytest.mark.parametrize("complex_", [False, True])
def test_a_first_working_set_missing_a_solution_column_converges_to_the_same_answer(complex_):
    p = bh.instances.make("certified", seed=4, m=30, n=90, k=6, complex=complex_)
    S = np.flatnonzero(p.x_true)
    # the support without its largest entry, plus columns that are not in it
    drop = S[np.argmax(np.abs(p.x_true[S]))]
    others = np.setdiff1d(np.arange(p.n), S)[:40]
    start = np.union1d(np.setdiff1d(S, [drop]), others)
    t = bh.truth.basis_pursuit(p, cache=False, initial_columns=start)
    assert t.status == "certified", t.message
    assert rel(t.x, p.x_true) <= TOL["planted"]
    assert t.info["working_set_rounds"] >= 2  # the missing column had to be priced in
    assert t.x[drop] != 0


def test_bad_initial_columns_raise_invalid_parameter():
    p = bh.instances.make("gaussian", seed=0, m=10, n=30, k=2)
    for bad in (np.array([0, 30]), np.array([[1, 2]]), np.array([0.5])):
        with pytest.raises(InvalidParameter, match="initial_columns"):
            bh.truth.basis_pursuit(p, cache=False, initial_columns=bad)


def test_column_generation_reports_infeasible_data_by_a_farkas_vector():
    # A of rank 7 in R^8 (row 3 is zero) and y with y[3] != 0: no working set can reach y,
    # and the residual of every restricted least squares is orthogonal to all columns.
    rng = np.random.default_rng(0)
    A = rng.standard_normal((8, 40))
    A[3] = 0.0
    y = rng.standard_normal(8)
    A, y = A / np.linalg.norm(A, 2), y / np.linalg.norm(y)
    run = column_generation.solve_bp(lambda idx: A[:, idx], lambda w: w @ A, y, 40,
                                     TruthSettings(), initial=np.array([0, 1]))
    assert run.outcome.status == "infeasible" and run.outcome.x is None
    assert run.feasibility_rounds >= 1
    assert "outside the range" in run.outcome.message


@pytest.mark.parametrize("form_case", ["range", "null"])
def test_restricted_dual_is_a_dual_of_the_restricted_problem(form_case):
    # range form: |W| < m (noiseless); null-space form: |W| a little above m (noisy)
    rng = np.random.default_rng(1)
    m, k = 20, (12 if form_case == "range" else 26)
    AW = rng.standard_normal((m, k)) / np.sqrt(m)
    x0 = np.zeros(k)
    x0[:3] = [1.0, -2.0, 0.5]
    y = AW @ x0 if form_case == "range" else rng.standard_normal(m)
    sys = bp_restricted.restrict(AW, y)
    assert sys.form == form_case and sys.feasible
    out, w = column_generation.solve_restricted(sys, TruthSettings())
    assert out.found and w is not None
    g = AW.T @ w
    assert np.max(np.abs(g)) <= 1 + 1e-7  # dual feasible on W
    assert float(y @ w) == pytest.approx(np.abs(out.x).sum(), rel=1e-7)  # no gap
    assert np.linalg.norm(AW @ out.x - y) <= 1e-8 * np.linalg.norm(y)


@pytest.mark.parametrize("beta", [0.0, 0.05])
def test_lars_reaches_the_bp_solution_and_agrees_with_the_primary(beta):
    p = bh.instances.make("gaussian", seed=3, m=40, n=120, k=5, beta=beta)
    full = full_bp(p)
    assert full.certified, full.message
    out = lars_.solve_bp(p.A, p.y, TruthSettings())
    assert out.found and out.solver == "lars" and out.iterations > 0
    assert rel(out.x, full.x) <= TOL["agree_real"]
    t = bh.truth.basis_pursuit(p, cache=False)
    assert t.status == "certified" and t.second_solver == "lars"
    assert t.info["second_to_truth"] <= TOL["agree_real"]
    assert t.info["initial"] == "lars support"


def test_lars_refuses_complex_data():
    p = bh.instances.make("gaussian", seed=0, m=10, n=30, k=2, complex=True)
    with pytest.raises(TypeError, match="real problems only"):
        lars_.solve_bp(p.A, p.y, TruthSettings())


def test_a_lars_that_disagrees_gives_disagreement(monkeypatch):
    from dataclasses import replace

    real = lars_.solve_bp

    def off_by_1e_3(A, y, settings):
        out = real(A, y, settings)
        return replace(out, x=out.x * (1 + 1e-3))

    monkeypatch.setattr(lars_, "solve_bp", off_by_1e_3)
    p = bh.instances.make("certified", seed=0, m=20, n=60, k=3)
    t = bh.truth.basis_pursuit(p, cache=False)
    assert t.status == "disagreement"
    assert t.info["second_to_truth"] == pytest.approx(1e-3, rel=1e-3)
    assert rel(t.x, p.x_true) <= TOL["planted"]


@pytest.mark.parametrize("beta,complex_", [(0.0, False), (0.05, False), (0.0, True)])
def test_operator_truth_without_a_dense_solve_equals_the_dense_truth(monkeypatch, beta,
                                                                     complex_):
    p = bh.instances.make("gaussian", seed=0, m=30, n=90, k=4, beta=beta, complex=complex_)
    dense = bh.truth.basis_pursuit(p, cache=False)
    op = bh.Problem(aslinearoperator(p.A), p.y, x_true=p.x_true)
    calls = []
    real_dense = bh.Problem.dense

    def no_dense(self):
        calls.append(1)
        return real_dense(self)

    # operator path: no SVD, no densifying (as for an operator too large for either)
    monkeypatch.setattr(bp_truth, "SVD_WORK", 0)
    monkeypatch.setattr(bh.Problem, "dense", no_dense)
    t = bh.truth.basis_pursuit(op, cache=False)
    assert not calls
    assert t.status == "certified", t.message
    assert rel(t.x, dense.x) <= TOL["planted"]
    assert t.info["working_set"] < p.n


def test_partial_dct_beyond_the_dense_limit_is_certified():
    p = bh.instances.make("partial_dct", seed=0, m=100, n=2**16, k=4)
    assert p.is_operator and p.m * p.n > bh.truth.DENSE_LIMIT
    t = bh.truth.basis_pursuit(p, cache=False)
    assert t.status == "certified", t.message
    assert rel(t.x, p.x_true) <= TOL["planted"]
    assert t.info["working_set"] < 1000


def test_stored_certificate_is_a_candidate_only_for_its_own_data():
    p = bh.instances.make("certified", seed=0, m=30, n=90, k=5)
    w = bp_truth._stored_certificate(p)
    assert w is not None
    # one product proves it: A_S^* w = sign(x_S) and |A^* w| < 1 off S
    cert = bh.truth.check_bp(p.A, p.y, p.x_true, w=w)
    assert cert.certified
    noisy = bh.instances.make("certified", seed=0, m=30, n=90, k=5, beta=0.05)
    assert bp_truth._stored_certificate(noisy) is None  # it is about b, not y
    # a wrong stored w is checked, not trusted
    bad = bh.Problem(p.A, p.y, x_true=p.x_true, meta={**p.meta, "certificate_w": 3 * w})
    assert not bh.truth.check_bp(p.A, p.y, p.x_true, w=3 * w).passed
    t = bh.truth.basis_pursuit(bad, cache=False)
    assert t.status == "certified" and t.info["stored_certificate"] is True
    assert t.certificate["dual_infeasibility"] <= TOL["cert"]


def test_operator_with_stored_certificate_is_certified(monkeypatch):
    p = bh.instances.make("certified", seed=2, m=30, n=90, k=5)
    op = bh.Problem(aslinearoperator(p.A), p.y, x_true=p.x_true, meta=p.meta)
    monkeypatch.setattr(bp_truth, "SVD_WORK", 0)
    t = bh.truth.basis_pursuit(op, cache=False)
    assert t.status == "certified", t.message
    assert t.info["stored_certificate"] is True
    assert rel(t.x, p.x_true) <= TOL["planted"]


@pytest.mark.parametrize("complex_", [False, True])
def test_lasso_on_an_operator_without_a_dense_solve_equals_the_dense_truth(monkeypatch,
                                                                          complex_):
    from benchharness.truth import lasso_truth

    p = bh.instances.make("gaussian", seed=1, m=30, n=90, k=4, beta=0.05, complex=complex_)
    taus = p.tau([0.02, 0.3])
    dense = bh.truth.lasso(p, taus, cache=False)
    op = bh.Problem(aslinearoperator(p.A), p.y, x_true=p.x_true)
    monkeypatch.setattr(lasso_truth, "DENSE_LIMIT", 0)  # as for an operator too large
    ts = bh.truth.lasso(op, taus, cache=False)
    for t, d in zip(ts, dense, strict=True):
        assert d.status == "certified", d.message
        assert t.status == "certified", t.message
        assert t.info["operator"] is True and t.info["working_set"] < p.n
        assert np.linalg.norm(t.x - d.x) <= TOL["planted"] * np.linalg.norm(d.x)


def test_lasso_on_partial_dct_beyond_the_dense_limit_is_certified():
    p = bh.instances.make("partial_dct", seed=1, m=100, n=2**16, k=4, beta=0.01)
    assert p.m * p.n > bh.truth.DENSE_LIMIT
    full = bh.truth.lasso(p, p.tau([0.1]), cache=False, working_set=False)
    assert full[0].status == "solver_failed" and "working_set=True" in full[0].message
    ts = bh.truth.lasso(p, p.tau([0.05, 0.5]), cache=False)
    for t in ts:
        assert t.status == "certified", t.message
        assert t.certificate["kkt_residual"] <= TOL["kkt"]
        # recomputed here with the operator: A^*(y - A x) in tau d||x||_1
        g = p.rmatvec(p.y - p.matvec(t.x))
        S = np.flatnonzero(t.x)
        assert np.max(np.abs(g[S] - t.tau * np.sign(t.x[S]))) <= 1e-9 * t.tau
        assert np.max(np.abs(np.delete(g, S))) < t.tau


def test_a_lars_that_cannot_run_is_a_status_not_a_crash(monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "sklearn.linear_model", None)  # import fails
    p = bh.instances.make("certified", seed=1, m=20, n=60, k=3)
    t = bh.truth.basis_pursuit(p, cache=False)
    # the primary still finds and certifies x, but one opinion is not a cross-validation
    assert t.status == "solved_unverified"
    assert "scikit-learn" in t.message and t.info["second_status"] == "failed"
    assert t.info["initial"] != "lars support"
    assert rel(t.x, p.x_true) <= TOL["planted"]


def test_a_working_set_beyond_the_block_limit_is_a_status(monkeypatch):
    from benchharness.truth import restricted

    # noisy data need |W| >= m; allow only 20 columns of 30 rows
    p = bh.instances.make("gaussian", seed=0, m=30, n=90, k=5, beta=0.05)
    monkeypatch.setattr(restricted, "MAX_ENTRIES", 30 * 20)
    t = bh.truth.basis_pursuit(p, cache=False, initial_columns=np.arange(10))
    assert t.status == "solver_failed" and t.x is None
    assert "no dense restricted solve" in t.message
    assert t.info["working_set_end"] == "too_large"
    [lt] = bh.truth.lasso(p, p.tau([1e-3]), cache=False)
    assert lt.status == "solver_failed" and "no dense restricted solve" in lt.message


def test_a_guessed_working_set_prices_loosely_and_ends_at_the_truths_tolerance():
    p = _make("certified", dict(seed=1, m=30, n=90, k=6, complex=True))
    t = bh.truth.basis_pursuit(p, cache=False)
    full = full_bp(p)
    _assert_equal_to_full(t, full)
    tols = t.info["restricted_tolerances"]
    assert tols[0] == column_generation.LOOSE_TOL and tols[-1] == DEFAULT_TOL
    real = bh.truth.basis_pursuit(_make("certified", dict(seed=0, m=30, n=90, k=6)), cache=False)
    assert real.info["initial"] == "lars support"
    assert set(real.info["restricted_tolerances"]) == {DEFAULT_TOL}  # tight at once


def test_a_loose_dual_that_prices_nothing_in_cannot_end_the_loop(monkeypatch):
    # Loose solves hand back a zero dual: nothing violates it, so only the confirmation
    # at the truth's tolerance can show the missing columns.
    p = _make("certified", dict(seed=1, m=30, n=90, k=6, complex=True))
    full = full_bp(p)
    real_solve = column_generation.solve_restricted

    def blind_when_loose(sys, settings):
        out, w = real_solve(sys, settings)
        if settings.tol == column_generation.LOOSE_TOL and w is not None:
            w = 0.0 * w
        return out, w

    monkeypatch.setattr(column_generation, "solve_restricted", blind_when_loose)
    S = np.flatnonzero(full.x)
    # 40 columns span C^30 (feasible) but miss one column of the solution
    W0 = np.setdiff1d(np.arange(p.n), S[:1])[:40]
    t = bh.truth.basis_pursuit(p, cache=False, initial_columns=W0)
    _assert_equal_to_full(t, full)
    tols = t.info["restricted_tolerances"]
    assert tols[-1] == DEFAULT_TOL and tols.count(DEFAULT_TOL) >= 2  # a confirmation found more


# -- a restricted problem with one feasible point, in closed form -------------------------------
@pytest.mark.parametrize("complex_", [False, True])
def test_one_feasible_point_in_closed_form_with_an_optimal_restricted_dual(complex_):
    """W of full column rank with y in its range: x = B^{-1} c is the restricted BP's
    only feasible point, and the dual returned is optimal for W (a subgradient on W,
    Re(y^* w) = ||x||_1), checked here on A_W itself."""
    rng = np.random.default_rng(4)
    m, k = 60, 25
    AW = rng.standard_normal((m, k)) + (1j * rng.standard_normal((m, k)) if complex_ else 0)
    xw = np.zeros(k, dtype=AW.dtype)
    xw[[1, 7, 19]] = [1.5, -2.0, 0.7]
    y = AW @ xw
    sys = bp_restricted.restrict(AW, y)
    assert sys.form == "range" and sys.rank == k
    old = bp_one_point.ONE_POINT_FROM
    bp_one_point.ONE_POINT_FROM = 1
    try:
        settings = TruthSettings.for_data(is_complex=complex_)
        out, w = column_generation.solve_restricted(sys, settings)
    finally:
        bp_one_point.ONE_POINT_FROM = old
    assert out.solver == "closed_form" and out.found
    assert np.allclose(out.x, xw, atol=1e-12)
    g = AW.conj().T @ w
    assert np.max(np.abs(g)) <= 1 + 1e-12  # dual feasible on W
    S = [1, 7, 19]
    assert np.allclose(g[S], xw[S] / np.abs(xw[S]), atol=1e-12)  # a subgradient at x
    assert np.real(np.vdot(y, w)) == pytest.approx(np.abs(xw).sum(), rel=1e-12)  # no gap


def test_below_one_point_from_the_restricted_solve_is_clarabels():
    rng = np.random.default_rng(4)
    AW = rng.standard_normal((60, 25))
    sys = bp_restricted.restrict(AW, AW[:, 3].copy())
    out, _ = column_generation.solve_restricted(sys, TruthSettings.for_data(is_complex=False))
    assert out.solver != "closed_form" and out.found


@pytest.mark.parametrize("matrix", ["gaussian", "partial_dct"])
def test_the_truth_through_closed_form_restricted_solves_equals_clarabels(matrix, monkeypatch):
    """(Complex data start from a W spanning the range, |W| >= m: no one-point system.)"""
    p = bh.instances.make("certified", seed=5, m=80, n=300, k=8, matrix=matrix)
    ref = bh.truth.basis_pursuit(p, cache=False)
    monkeypatch.setattr(bp_one_point, "ONE_POINT_FROM", 1)
    t = bh.truth.basis_pursuit(p, cache=False)
    assert ref.status == t.status == "certified", (ref.message, t.message)
    assert t.solver == "closed_form" and ref.solver == "cvxpy-clarabel"
    assert np.linalg.norm(t.x - ref.x) <= 1e-8 * np.linalg.norm(ref.x)
    assert np.linalg.norm(t.x - p.x_true) <= 1e-8 * np.linalg.norm(p.x_true)
