"""Exact BP truths: planted certified solutions, two solvers, the paper's imaging matrix,
operators, and the statuses of everything that can go wrong."""

from __future__ import annotations

import itertools
import warnings

import cvxpy as cp
import numpy as np
import pytest
from scipy.sparse.linalg import aslinearoperator

import benchharness as bh
from benchharness.errors import InvalidParameter
from benchharness.truth.conditioning import condition
from benchharness.truth.solvers import cvxpy_

from .conftest import TOL, full_bp_program, rel

# 24 certified instances: real and complex, three sizes, both dynamic ranges, two seeds.
SIZES = [(20, 60, 4), (30, 90, 6), (40, 120, 8)]
CERTIFIED = [
    dict(m=m, n=n, k=k, complex=c, dynamic_range=d, seed=s)
    for (m, n, k), c, d, s in itertools.product(SIZES, (False, True), ("low", "high"), (0, 1))
]


def _id(params: dict) -> str:
    c = "complex" if params["complex"] else "real"
    size = f"{params['m']}x{params['n']}k{params['k']}"
    return f"{c}-{size}-{params['dynamic_range']}-s{params['seed']}"


@pytest.mark.parametrize("params", CERTIFIED, ids=_id)
def test_certified_instance_gives_planted_solution(params):
    params = dict(params)
    seed = params.pop("seed")
    p = bh.instances.make("certified", seed=seed, **params)
    t = bh.truth.basis_pursuit(p, cache=False)
    assert t.status == "certified", t.message
    assert t.kind == "bp" and t.ok and t.found
    assert rel(t.x, p.x_true) <= TOL["planted"]
    assert t.objective == pytest.approx(np.abs(p.x_true).sum(), rel=TOL["planted"])
    agree = TOL["agree_complex"] if params["complex"] else TOL["agree_real"]
    assert t.solver_distance <= agree
    assert t.solver == "cvxpy-clarabel"
    assert t.second_solver == ("clarabel" if params["complex"] else "lars")
    assert t.solver_version and t.second_solver_version
    assert t.seconds > 0 and t.second_seconds > 0
    assert t.certificate["primal_residual"] <= TOL["kkt"]
    assert t.certificate["off_support_max"] < 1
    # the lower bound is certified: it cannot exceed the optimum
    assert t.certificate["lower_bound"] <= t.objective * (1 + TOL["kkt"])


@pytest.mark.parametrize("seed,matrix", [(0, "gaussian"), (1, "gaussian"), (2, "bernoulli")])
def test_highs_agrees_with_clarabel_on_noisy_real_bp(seed, matrix):
    # Noisy data: the BP solution is not the planted x and has a full support of ~m.
    p = bh.instances.make(matrix, seed=seed, m=30, n=90, k=5, beta=0.05)
    t = bh.truth.basis_pursuit(p, cache=False, second_solver="highs")
    assert t.status == "certified", t.message
    assert t.second_solver == "highs"
    assert t.solver_distance <= TOL["agree_real"]
    assert t.info["second_to_truth"] <= TOL["agree_real"]
    # an independent re-check of feasibility at round-off
    assert np.linalg.norm(p.A @ t.x - p.y) <= TOL["kkt"] * np.linalg.norm(p.y)


@pytest.mark.parametrize("seed", [0, 1])
def test_direct_clarabel_agrees_on_noisy_complex_bp(seed):
    p = bh.instances.make("gaussian", seed=seed, m=25, n=75, k=4, beta=0.05, complex=True)
    t = bh.truth.basis_pursuit(p, cache=False)
    assert t.status == "certified", t.message
    assert t.second_solver == "clarabel"
    assert t.solver_distance <= TOL["agree_complex"]


@pytest.mark.slow
def test_array_imaging_is_certified_after_compression(imaging):
    p, t = imaging
    assert t.status == "certified", t.message
    assert rel(t.x, p.x_true) <= TOL["planted"]
    # the conditioning was automatic and is recorded
    assert t.info["compressed"] is True
    assert t.info["compressed_rows"] == p.rank < p.m
    # ||A||_2 from the SVD the problem already holds, exact to round-off
    assert t.info["norm_A"] == pytest.approx(p.singular_values[0], rel=1e-12)
    assert t.info["scale_A"] == pytest.approx(1 / p.singular_values[0], rel=1e-12)


@pytest.mark.slow
def test_array_imaging_certified_where_least_squares_certificate_fails(imaging):
    p, t = imaging
    ls = bh.truth.check_bp(p.A, p.y, p.x_true)  # w = A_S (A_S^* A_S)^{-1} sign(x_S)
    assert ls.off_support_max > 1 and not ls.passed  # the measured pitfall: 1.02-1.21
    assert t.info["certificate_method"] != "least_squares"
    assert t.certificate["off_support_max"] < 1


@pytest.mark.slow
def test_uncompressed_imaging_fails_in_clarabel(imaging):
    """The pitfall the compression exists for: the scaled rows are numerically dependent."""
    p, _ = imaging
    U, s = p.range_basis(0.0), p.singular_values
    raw = condition(p.A, p.y, compress=False, svd=(U, s[: U.shape[1]]))
    prob, _, _ = full_bp_program(raw.A, raw.y)
    assert cvxpy_.run(prob, bh.truth.TruthSettings()).status == "failed"


@pytest.mark.parametrize("gamma", [1e-7, 1e5])
def test_scalar_scaling_of_the_data_does_not_change_the_truth(gamma):
    p = bh.instances.make("certified", seed=3, m=30, n=90, k=6)
    q = bh.Problem(gamma * p.A, gamma * p.y)
    t = bh.truth.basis_pursuit(q, cache=False)
    assert t.status == "certified", t.message
    assert rel(t.x, p.x_true) <= TOL["planted"]


def test_small_operator_is_densified_and_certified():
    p = bh.instances.make("partial_dct", seed=0, m=40, n=128, k=4)
    assert p.is_operator
    t = bh.truth.basis_pursuit(p, cache=False)
    assert t.status == "certified", t.message
    assert rel(t.x, p.x_true) <= TOL["planted"]


def test_infeasible_operator_data():
    rng = np.random.default_rng(0)
    A = rng.standard_normal((10, 30))
    A[3] = 0.0  # row 3 is empty: y[3] != 0 cannot be matched
    y = rng.standard_normal(10)
    p = bh.Problem(aslinearoperator(A), y)  # an operator: Problem does not check the range
    t = bh.truth.basis_pursuit(p, cache=False)
    assert t.status == "infeasible"
    assert t.x is None and t.objective == float("inf")
    assert "outside the range" in t.message


def test_noisy_data_on_the_rank_deficient_imaging_matrix_is_numerically_infeasible():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        p = bh.instances.make("array_imaging", seed=0, beta=0.05)
    t = bh.truth.basis_pursuit(p, cache=False)
    assert t.status == "infeasible"
    assert t.x is None
    assert "numerically infeasible" in t.message
    assert t.info["range_residual"] > 1e-3


def test_time_limit_gives_timeout_status():
    p = bh.instances.make("gaussian", seed=0, m=60, n=200, k=5, beta=0.05)
    t = bh.truth.basis_pursuit(p, time_limit=1e-4, cache=False)
    assert t.status == "timeout"
    assert t.x is None and t.objective == float("inf")
    assert "time limit" in t.message


def test_solver_error_becomes_solver_failed(monkeypatch):
    def boom(self, *args, **kwargs):
        raise cp.error.SolverError("injected failure")

    monkeypatch.setattr(cp.Problem, "solve", boom)
    p = bh.instances.make("gaussian", seed=0, m=10, n=30, k=2)
    t = bh.truth.basis_pursuit(p, cache=False)
    assert t.status == "solver_failed"
    assert t.x is None and "injected failure" in t.message


def test_zero_data_gives_zero_solution():
    rng = np.random.default_rng(0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        p = bh.Problem(rng.standard_normal((10, 30)), np.zeros(10))
    t = bh.truth.basis_pursuit(p, cache=False)
    assert t.status == "certified", t.message
    assert not np.any(t.x) and t.objective == 0.0


@pytest.mark.parametrize("kwargs", [
    dict(solver="gurobi"), dict(second_solver="osqp"), dict(second_solver="nope"),
    dict(tol=0.0), dict(time_limit=-1.0), dict(cache=3.5),
])
def test_bad_settings_raise_invalid_parameter(kwargs):
    p = bh.instances.make("gaussian", seed=0, m=10, n=30, k=2)
    with pytest.raises(InvalidParameter):
        bh.truth.basis_pursuit(p, **kwargs)


def test_highs_is_refused_for_complex_bp():
    p = bh.instances.make("gaussian", seed=0, m=10, n=30, k=2, complex=True)
    with pytest.raises(InvalidParameter, match="cannot solve complex BP"):
        bh.truth.basis_pursuit(p, second_solver="highs")


def test_non_unique_bp_is_never_certified():
    # Columns 0 and 1 are equal: every x = (t, 1 - t, 0, ...) with t in [0, 1] is optimal.
    rng = np.random.default_rng(5)
    A = rng.standard_normal((8, 24))
    A[:, 1] = A[:, 0]
    p = bh.Problem(A, A[:, 0].copy())
    t = bh.truth.basis_pursuit(p, cache=False)
    # Either the refinement keeps the interior point's middle of the optimal segment,
    # which the simplex's vertex then contradicts, or it lands on a vertex itself, whose
    # certificate cannot prove uniqueness: both are reported, neither is certified.
    assert t.status in {"disagreement", "solved_unverified"}, t.message
    assert t.status != "solved_unverified" or "uniqueness not certified" in t.message
    assert not t.ok
    assert t.objective == pytest.approx(1.0, rel=1e-8)  # the optimal value is still right
    assert t.info["unique"] is False  # A_S with S = {0, 1} is not injective


def test_a_second_solver_that_disagrees_gives_disagreement(monkeypatch):
    from dataclasses import replace

    from benchharness.truth.solvers import highs_

    real = highs_.solve_bp

    def off_by_1e_3(A, y, settings):
        out = real(A, y, settings)
        return replace(out, x=out.x * (1 + 1e-3))

    monkeypatch.setattr(highs_, "solve_bp", off_by_1e_3)
    p = bh.instances.make("certified", seed=0, m=20, n=60, k=3)
    t = bh.truth.basis_pursuit(p, cache=False, second_solver="highs")
    assert t.status == "disagreement"
    assert t.info["second_to_truth"] == pytest.approx(1e-3, rel=1e-3)
    assert rel(t.x, p.x_true) <= TOL["planted"]  # the certified x is still returned


def test_an_array_instead_of_a_problem_says_how_to_wrap_it():
    with pytest.raises(InvalidParameter, match=r"expected a benchharness\.Problem.*bh\.Problem"):
        bh.truth.basis_pursuit(np.eye(3))
    with pytest.raises(InvalidParameter, match=r"expected a benchharness\.Problem"):
        bh.truth.lasso(np.eye(3), [1.0])


@pytest.mark.filterwarnings("ignore::UserWarning")  # the problem's own range warnings
@pytest.mark.parametrize(("d", "status"), [(0.0, "certified"), (5e-7, "certified"),
                                           (9e-7, "certified"), (1.1e-6, "infeasible"),
                                           (2e-6, "infeasible")])
def test_data_off_the_numerical_range_on_both_sides_of_its_tolerance(d, status):
    """A = U diag(1, .8, .6, .4, .2, 1e-12) V^T (6 x 20): its last direction is in the
    exact range and out of the numerical one. y = b + d ||b|| u_6: up to 1e-6 of ||y||
    off the numerical range is noise, and the truth solves the projected data (x_true to
    round-off, the residual d); past it the data are numerically infeasible."""
    rng = np.random.default_rng(0)
    U = np.linalg.qr(rng.standard_normal((6, 6)))[0]
    V = np.linalg.qr(rng.standard_normal((20, 6)))[0]
    A = U @ np.diag([1, .8, .6, .4, .2, 1e-12]) @ V.T
    x0 = np.zeros(20)
    x0[[2, 11]] = [1.0, -0.7]
    b = A @ x0
    y = b + d * np.linalg.norm(b) * U[:, 5]
    t = bh.truth.basis_pursuit(bh.Problem(A, y), cache=False)
    assert t.status == status, t.message
    if status == "certified":
        assert rel(t.x, x0) < 1e-14
        assert np.linalg.norm(A @ t.x - y) / np.linalg.norm(y) == pytest.approx(d, abs=1e-15)
    else:
        assert t.x is None and "numerically infeasible" in t.message
