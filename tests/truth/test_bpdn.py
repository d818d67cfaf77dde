"""bh.truth.bpdn: against an SOCP written here, SPGL1 at tight tolerances, x = 0 above
||y||, operators checked with their own transform, and wrong sigma scalings caught."""

from __future__ import annotations

import cvxpy as cp
import numpy as np
import pytest
import scipy.fft
import spgl1
from scipy.sparse.linalg import aslinearoperator

import benchharness as bh
from benchharness.errors import InvalidParameter
from benchharness.truth import bpdn_program
from benchharness.truth.bpdn_certificate import check_bpdn
from benchharness.truth.solvers import SolveOutcome, solve_counts

from .conftest import TOL, rel

NOISY = [
    ("real", dict(seed=0, m=30, n=90, k=5, beta=0.05)),
    ("complex", dict(seed=0, m=25, n=75, k=4, beta=0.05, complex=True)),
    ("real-wide", dict(seed=3, m=40, n=300, k=6, beta=0.1)),
]


def _noisy(params: dict) -> tuple[bh.Problem, float]:
    p = bh.instances.make("gaussian", **params)
    return p, float(np.linalg.norm(p.noise))


def _socp_here(A: np.ndarray, y: np.ndarray, sigma: float) -> np.ndarray:
    """BPDN as this test writes it: the squared fit, unscaled data, CVXPY's complex path."""
    x = cp.Variable(A.shape[1], complex=bool(np.iscomplexobj(A)))
    prob = cp.Problem(cp.Minimize(cp.norm1(x)), [cp.sum_squares(A @ x - y) <= sigma ** 2])
    prob.solve(solver=cp.CLARABEL, tol_gap_abs=1e-10, tol_gap_rel=1e-10, tol_feas=1e-10)
    assert x.value is not None
    return np.asarray(x.value)


def _assert_bpdn_optimal(p: bh.Problem, t: bh.truth.Truth, sigma: float) -> None:
    assert t.status == "certified", t.message
    assert t.kind == "bpdn" and t.sigma == sigma
    r = p.y - p.A @ t.x
    # on the constraint's boundary, to round-off (sigma < ||y||) ...
    assert np.linalg.norm(r) == pytest.approx(sigma, rel=1e-12)
    # ... and a LASSO solution at tau = ||A^* r||_inf, recomputed here
    g = p.A.conj().T @ r
    S = np.flatnonzero(t.x)
    tau = float(np.max(np.abs(g)))
    assert t.tau == pytest.approx(tau, rel=1e-10)
    assert np.max(np.abs(g[S] - tau * t.x[S] / np.abs(t.x[S]))) <= 1e-9 * tau
    assert np.max(np.abs(np.delete(g, S))) < tau


@pytest.mark.parametrize("name,params", NOISY, ids=[c[0] for c in NOISY])
def test_bpdn_equals_an_socp_written_here(name, params):
    p, sigma = _noisy(params)
    t = bh.truth.bpdn(p, sigma, cache=False)
    _assert_bpdn_optimal(p, t, sigma)
    ref = _socp_here(p.A, p.y, sigma)
    assert rel(t.x, ref) <= 1e-5  # an interior point's x on cones: ~ sqrt of its gap
    assert t.objective == pytest.approx(np.abs(ref).sum(), rel=1e-8)
    assert t.objective <= np.abs(ref).sum() * (1 + 1e-9)  # nobody beats the truth
    assert t.second_solver == "clarabel" and t.info["second_to_truth"] <= 1e-4


@pytest.mark.parametrize("name,params", NOISY[:2], ids=[c[0] for c in NOISY[:2]])
def test_bpdn_equals_spgl1_at_tight_tolerances(name, params):
    p, sigma = _noisy(params)
    t = bh.truth.bpdn(p, sigma, cache=False)
    # SPGL1 is also the second solver by name: it confirms the same truth
    by_spgl1 = bh.truth.bpdn(p, sigma, cache=False, second_solver="spgl1")
    assert by_spgl1.status == "certified" and by_spgl1.second_solver == "spgl1"
    assert np.array_equal(by_spgl1.x, t.x)
    x, _, _, info = spgl1.spg_bpdn(p.A, p.y, sigma, iscomplex=p.is_complex, opt_tol=1e-12,
                                   bp_tol=1e-12, ls_tol=1e-12, dec_tol=1e-12, iter_lim=50000,
                                   verbosity=0)
    assert info["stat"] in (1, 2, 4)
    assert np.linalg.norm(p.A @ x - p.y) <= sigma * (1 + 1e-8)
    assert rel(t.x, x) <= 1e-4  # a first-order x: ~ the square root of its gap
    assert t.objective == pytest.approx(np.abs(x).sum(), rel=1e-6)


def test_sigma_at_or_above_the_norm_of_y_gives_a_certified_zero():
    p, _ = _noisy(NOISY[0][1])
    ny = float(np.linalg.norm(p.y))
    calls = sum(solve_counts().values())
    for t in bh.truth.bpdn(p, [ny, 2 * ny], cache=False):
        assert t.status == "certified" and t.ok
        assert np.array_equal(t.x, np.zeros(p.n)) and t.objective == 0.0
    assert sum(solve_counts().values()) == calls  # no solver was needed
    just_below = bh.truth.bpdn(p, ny * (1 - 1e-3), cache=False)
    assert just_below.status == "certified", just_below.message
    assert 0 < np.count_nonzero(just_below.x) <= 3


def test_a_sequence_of_sigma_gives_truths_in_its_order():
    p, sigma = _noisy(NOISY[2][1])
    sigmas = [2 * sigma, 0.5 * sigma, sigma]
    ts = bh.truth.bpdn(p, sigmas, cache=False)
    assert [t.sigma for t in ts] == sigmas
    for t, s in zip(ts, sigmas, strict=True):
        _assert_bpdn_optimal(p, t, s)
    # a looser fit needs less l1: the Pareto curve is decreasing
    assert ts[0].objective < ts[2].objective < ts[1].objective
    assert isinstance(bh.truth.bpdn(p, sigma, cache=False), bh.truth.Truth)


@pytest.mark.parametrize("wrong", ["squared", "per_entry"])
def test_a_wrong_sigma_scaling_is_caught(wrong):
    """sigma^2 for sigma, or the per-entry noise level beta ||b|| / sqrt(m) for the norm:
    the truth at the wrong value is refused by the certificate at the right one."""
    p, sigma = _noisy(NOISY[0][1])
    beta, b = p.meta["beta"], p.b
    assert sigma == pytest.approx(beta * np.linalg.norm(b), rel=0.3)  # the noise's norm
    bad_sigma = sigma ** 2 if wrong == "squared" else beta * np.linalg.norm(b) / np.sqrt(p.m)
    right = bh.truth.bpdn(p, sigma, cache=False)
    bad = bh.truth.bpdn(p, bad_sigma, cache=False)
    assert right.status == bad.status == "certified"
    assert rel(bad.x, right.x) > 1e-2
    cert = check_bpdn(p.A, p.y, bad.x, sigma)
    assert not cert.passed and cert.sigma_residual > 1e-2
    assert check_bpdn(p.A, p.y, right.x, sigma).certified


@pytest.mark.parametrize("complex_", [False, True])
def test_operator_bpdn_equals_the_dense_one(complex_):
    p, sigma = _noisy(dict(seed=1, m=30, n=90, k=4, beta=0.05, complex=complex_))
    dense = bh.truth.bpdn(p, sigma, cache=False)
    op = bh.Problem(aslinearoperator(p.A), p.y, x_true=p.x_true)
    t = bh.truth.bpdn(op, sigma, cache=False)
    assert dense.status == t.status == "certified", t.message
    assert t.info["operator"] is True
    assert rel(t.x, dense.x) <= TOL["planted"]


def _assert_optimal_by_the_dct(p: bh.Problem, t: bh.truth.Truth, sigma: float) -> None:
    """BPDN's optimality of a partial DCT's truth, by ``scipy.fft`` (not the operator)."""
    rows = np.asarray(p.meta["rows"])
    r = p.y - scipy.fft.dct(t.x, type=2, norm="ortho")[rows]
    assert np.linalg.norm(r) == pytest.approx(sigma, rel=1e-10)
    full = np.zeros(p.n)
    full[rows] = r
    g = scipy.fft.idct(full, type=2, norm="ortho")
    S = np.flatnonzero(t.x)
    assert np.max(np.abs(g[S] - t.tau * np.sign(t.x[S]))) <= 1e-9 * t.tau
    assert np.max(np.abs(np.delete(g, S))) < t.tau


def test_partial_dct_beyond_the_dense_limit_is_certified_with_its_own_transform():
    p = bh.instances.make("partial_dct", seed=1, m=200, n=2**16, k=5, beta=0.02)
    assert p.is_operator and p.m * p.n > bh.truth.DENSE_LIMIT
    sigma = float(np.linalg.norm(p.noise))
    t = bh.truth.bpdn(p, sigma, cache=False)
    assert t.status == "certified", t.message
    _assert_optimal_by_the_dct(p, t, sigma)


@pytest.mark.parametrize("name,params", NOISY[:2], ids=[c[0] for c in NOISY[:2]])
def test_the_first_order_route_gives_the_interior_points_truth(name, params, monkeypatch):
    p, sigma = _noisy(params)
    by_ipm = bh.truth.bpdn(p, sigma, cache=False)
    # every restricted problem goes to SPGL1, as on a large working set
    monkeypatch.setattr(bpdn_program, "FIRST_ORDER_FROM", 1)
    by_spgl1 = bh.truth.bpdn(p, sigma, cache=False)
    assert by_ipm.second_solver == "clarabel"
    assert by_spgl1.status == "certified", by_spgl1.message
    assert by_spgl1.second_solver == "spgl1"  # direct Clarabel would be the same dense SOCP
    _assert_bpdn_optimal(p, by_spgl1, sigma)
    assert rel(by_spgl1.x, by_ipm.x) <= 1e-12  # both refined to the exact point


def test_the_first_order_route_starts_at_its_size_not_before():
    side = int(np.sqrt(bpdn_program.FIRST_ORDER_FROM))
    assert side * side == bpdn_program.FIRST_ORDER_FROM == 512 * 512  # docs/truth.md's 512²
    assert not bpdn_program.first_order(np.zeros((side - 1, side)))
    assert bpdn_program.first_order(np.zeros((side, side)))


def test_a_failing_first_order_solve_falls_back_to_the_interior_point(monkeypatch):
    p, sigma = _noisy(NOISY[0][1])
    calls: list[int] = []

    class Failing:
        @staticmethod
        def solve_bpdn(B, c, bound, settings):
            calls.append(B.shape[1])
            return SolveOutcome(solver="spgl1", version="", status="failed", message="no")

    monkeypatch.setattr(bpdn_program, "FIRST_ORDER_FROM", 1)
    monkeypatch.setattr(bpdn_program, "spgl1_", Failing)
    t = bh.truth.bpdn(p, sigma, cache=False)
    assert calls  # the first-order route was taken, and failed ...
    _assert_bpdn_optimal(p, t, sigma)  # ... and the interior point still found the truth


@pytest.mark.slow
def test_noisy_partial_dct_at_2e4_by_1e5_with_500_nonzeros_is_certified():
    # the size at which the restricted SOCP took 171 s per solve; the first-order route
    # certifies it in seconds (benchmarks/bench_truth.py --scale)
    p = bh.instances.make("partial_dct", seed=0, m=20_000, n=100_000, k=500, beta=0.02)
    sigma = 0.02 * float(np.linalg.norm(p.b))
    t = bh.truth.bpdn(p, sigma, cache=False)
    assert t.status == "certified", t.message
    assert t.info["working_set"] > 1024 and t.second_solver == "spgl1"
    assert np.count_nonzero(t.x) > 500  # the noise's own columns join the support (k = 500)
    _assert_optimal_by_the_dct(p, t, sigma)


@pytest.mark.filterwarnings("ignore::UserWarning")  # the problem's own range warnings
def test_y_farther_than_sigma_from_the_range_is_infeasible():
    rng = np.random.default_rng(0)
    A = rng.standard_normal((10, 30))
    A[3] = 0.0  # y[3] cannot be fitted
    y = rng.standard_normal(10)
    y[3] = 1.0
    t = bh.truth.bpdn(bh.Problem(A, y), 0.5, cache=False)
    assert t.status == "infeasible" and t.x is None, t.message
    assert "is below min_x ||A x - y|| = 1.000000e+00" in t.message


@pytest.mark.filterwarnings("ignore::UserWarning")  # the problem's own range warnings
@pytest.mark.parametrize("share", [0.9, 1.1])
def test_sigma_on_either_side_of_the_least_residual_of_a_rank_deficient_matrix(share):
    """The paper's imaging matrix has rank 63 of 100: noise leaves y outside its range.
    Built here with rank 12 of 20 and y's part outside the range planted (norm rho):
    below rho no x fits y within sigma (infeasible, not a solver failure); above, the
    truth is certified and fits y to sigma exactly."""
    rng = np.random.default_rng(1)
    U, _ = np.linalg.qr(rng.standard_normal((20, 20)))
    A = U[:, :12] @ rng.standard_normal((12, 60))  # range: the first 12 columns of U
    x0 = np.zeros(60)
    x0[[3, 17, 40]] = [1.0, -2.0, 1.5]
    rho = 0.3
    y = A @ x0 + rho * U[:, 15]  # the planted part, orthogonal to the range
    t = bh.truth.bpdn(bh.Problem(A, y), share * rho, cache=False)
    if share < 1:
        assert t.status == "infeasible" and t.x is None, t.message
        assert f"min_x ||A x - y|| = {rho:.6e}" in t.message
    else:
        assert t.status == "certified", t.message
        assert np.linalg.norm(A @ t.x - y) == pytest.approx(share * rho, rel=1e-6)


@pytest.mark.filterwarnings("ignore::UserWarning")  # the problem's own range warnings
@pytest.mark.parametrize(("below", "route"), [(2e-6, "below min_x ||A x - y||"),
                                              (0.5e-6, "reach y only to")])
def test_sigma_in_the_band_below_the_least_residual_is_infeasible_by_either_route(below,
                                                                                 route):
    """Below the least residual rho by more than 1e-6 ||y|| the truth says infeasible
    before any solve; within that band the solvers are tried and the Farkas test of the
    working sets says it (the same status, another message)."""
    rng = np.random.default_rng(1)
    U, _ = np.linalg.qr(rng.standard_normal((20, 20)))
    A = U[:, :12] @ rng.standard_normal((12, 60))
    x0 = np.zeros(60)
    x0[[3, 17, 40]] = [1.0, -2.0, 1.5]
    y = A @ x0 + 0.3 * U[:, 15]
    p = bh.Problem(A, y)
    t = bh.truth.bpdn(p, p.least_residual - below * float(np.linalg.norm(y)), cache=False)
    assert t.status == "infeasible" and t.x is None and route in t.message, t.message


def test_cached_bpdn_truths_are_not_solved_again(tmp_path):
    p, sigma = _noisy(NOISY[0][1])
    first = bh.truth.bpdn(p, [sigma, 2 * sigma], cache=tmp_path)
    calls = sum(solve_counts().values())
    again = bh.truth.bpdn(p, [sigma, 2 * sigma], cache=tmp_path)
    assert sum(solve_counts().values()) == calls
    for a, b in zip(first, again, strict=True):
        assert a.status == b.status and np.array_equal(a.x, b.x) and b.sigma == a.sigma


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), [1.0, 0.0], "1"])
def test_a_bad_sigma_is_an_invalid_parameter(bad):
    p, _ = _noisy(NOISY[0][1])
    with pytest.raises(InvalidParameter, match="sigma must be"):
        bh.truth.bpdn(p, bad, cache=False)


def _near_the_least_residual(eps: float) -> tuple[np.ndarray, np.ndarray, float, np.ndarray]:
    """A = [e_0, (cos t, sin t, 0)] (t = 0.01), y = A (1, -1) + 0.3 e_2: the least residual
    is rho = 0.3, and on S = {0, 1} with signs s = (1, -1) the LASSO point at tau is
    x(tau) = x_ls - tau G^{-1} s, with ||r(tau)||^2 = rho^2 + tau^2 s^T G^{-1} s. Returns
    (A, y, sigma, x) with sigma = rho (1 + 1e-6) and x the exact BPDN point at
    sigma (1 - eps): feasible, and for eps > 0 above the optimum in l1."""
    t = 1e-2
    A = np.array([[1.0, np.cos(t)], [0.0, np.sin(t)], [0.0, 0.0]])
    s = np.array([1.0, -1.0])
    y = A @ s + np.array([0.0, 0.0, 0.3])
    G = A.T @ A
    q = float(s @ np.linalg.solve(G, s))
    sigma = 0.3 * (1 + 1e-6)
    tau = np.sqrt((sigma * (1 - eps)) ** 2 - 0.3 ** 2) / np.sqrt(q)
    return A, y, sigma, np.linalg.solve(G, A.T @ y - tau * s)


@pytest.mark.parametrize(("eps", "certified"), [(0.0, True), (1e-11, True), (1e-9, False),
                                                (0.9e-6, False)])
def test_the_fit_near_the_least_residual_is_judged_by_the_l1_gap_it_leaves(eps, certified):
    """Near min ||A x - y|| tau is small (2e-6 here) and a fit to 1e-6 of sigma leaves the
    l1 norm open by | ||r||^2 - sigma^2 | / (2 tau): the exact point at sigma (1 - 0.9e-6)
    is 3 % worse in l1 than the optimum and was certified. Now the gap that bound leaves
    must be within tol too: at eps = 1e-11 it is 2e-7 (certified), at 1e-9 2e-5 (not)."""
    A, y, sigma, x = _near_the_least_residual(eps)
    _, _, _, x_star = _near_the_least_residual(0.0)
    cert = check_bpdn(A, y, x, sigma)
    assert cert.sigma_residual <= 1e-6  # every one fits sigma to the tolerance
    assert cert.lasso.passed and cert.lasso.unique  # and is the LASSO minimizer at its tau
    assert cert.certified == certified
    l1, l1_star = np.abs(x).sum(), np.abs(x_star).sum()
    # a bound of the true gap for a feasible x, to the round-off of ||r|| - sigma (~1e-11)
    assert l1 - l1_star <= cert.l1_gap * l1 * (1 + 1e-4) + 1e-14
    if eps == 0.9e-6:
        assert l1 - l1_star > 2e-2 * l1_star
    truth = bh.truth.bpdn(bh.Problem(A, y), sigma, cache=False)
    assert truth.status == "certified" and rel(truth.x, x_star) < 1e-10


@pytest.mark.parametrize(("factor", "statuses"), [
    (1 - 1e-10, {"infeasible"}),  # below the least residual: no point fits
    (1.0, {"certified", "solved_unverified"}),  # the least-squares point only; tau = 0
    (1 + 1e-10, {"certified"}), (1 + 5e-10, {"certified"}), (1 + 2e-9, {"certified"})])
def test_sigma_at_and_just_above_the_least_residual_is_feasible(factor, statuses):
    """sigma = rho (1 + e), rho = min ||A x - y|| = 0.3 on the 3 x 2 problem: within 1e-9
    of rho a working set that already reaches rho was grown along a residual no column
    reduces, and the Farkas test called sigma infeasible; now W's own program is solved
    with the room left (4.5e-5 sigma at e = 1e-9). At sigma = rho itself the feasible
    point is the least-squares one and the certificate (tau > 0) cannot hold."""
    A, y, _, _ = _near_the_least_residual(0.0)
    p = bh.Problem(A, y)
    assert p.least_residual == pytest.approx(0.3, rel=1e-15)
    truth = bh.truth.bpdn(p, p.least_residual * factor, cache=False)
    assert truth.status in statuses, truth.message
    if truth.status != "infeasible":  # the exact point: x(tau*), ||r(tau*)|| = sigma
        eps = 1.0 - factor / (1 + 1e-6)  # _near_the_least_residual's sigma (1 - eps) = ours
        exact = np.array([1.0, -1.0]) if factor == 1.0 else _near_the_least_residual(eps)[3]
        assert rel(truth.x, exact) < 1e-6
