"""BP truths on coherent dictionaries: the whole problem solved at once when column
generation would price in most columns (truth/bp_whole.py, ``WHOLE_SHARE``).

The dictionaries are built here from scipy.fft: ``[D^T | I]`` (the orthonormal DCT and
the spikes, Sparco 003's at 64 x 128) and ``[F^* | I]`` (the unitary DFT, complex), and
each truth is compared with an LP (real) or an SOCP (complex) written in the test.
"""

from __future__ import annotations

import cvxpy as cp
import numpy as np
import pytest
import scipy.fft as sfft
from scipy.optimize import linprog

import benchharness as bh
from benchharness.truth import bp_whole, column_generation
from benchharness.truth.settings import TruthSettings
from benchharness.truth.solvers import SolveOutcome, clarabel_

from .conftest import TOL, rel

M = 64


def _dictionary(complex_: bool) -> np.ndarray:
    eye = np.eye(M)
    if complex_:
        B = sfft.ifft(eye, axis=0, norm="ortho")  # F^*: the inverse unitary DFT
    else:
        B = sfft.idct(eye, axis=0, norm="ortho")  # D^T: the inverse orthonormal DCT
    return np.hstack([B, eye])


def _signal(complex_: bool, seed: int = 0) -> np.ndarray:
    """Two cosine (or sinusoid) coefficients and 8 spikes, as Sparco 003 and 004 draw them."""
    rng = np.random.default_rng(seed)
    x = np.zeros(2 * M, dtype=complex if complex_ else float)
    x[[3, 9]] = [4.0, 2.0]
    spikes = M + rng.choice(M, 8, replace=False)
    x[spikes] = rng.standard_normal(8)
    if complex_:
        x[spikes] *= np.exp(2j * np.pi * rng.random(8))
    return x


def _lp_bp(A: np.ndarray, y: np.ndarray) -> float:
    """``min 1^T (u + v) s.t. A u - A v = y, u, v >= 0`` by HiGHS: ``||x_bp||_1``."""
    n = A.shape[1]
    res = linprog(np.ones(2 * n), A_eq=np.hstack([A, -A]), b_eq=y, bounds=(0, None),
                  method="highs")
    assert res.status == 0, res.message
    return float(res.fun)


def _socp_bp(A: np.ndarray, y: np.ndarray) -> float:
    """``min sum_j t_j s.t. A x = y, |x_j| <= t_j`` by CVXPY + Clarabel: ``||x_bp||_1``."""
    x = cp.Variable(A.shape[1], complex=True)
    t = cp.Variable(A.shape[1])
    prob = cp.Problem(cp.Minimize(cp.sum(t)), [A @ x == y, cp.abs(x) <= t])
    prob.solve(solver=cp.CLARABEL, tol_gap_abs=1e-10, tol_gap_rel=1e-10, tol_feas=1e-10)
    assert prob.status == cp.OPTIMAL, prob.status
    return float(prob.value)


@pytest.mark.parametrize("complex_", [False, True], ids=["dct-spikes", "dft-spikes"])
def test_coherent_dictionary_solved_whole_equals_the_program_in_the_test(complex_, monkeypatch):
    A = _dictionary(complex_)
    x0 = _signal(complex_)
    y = A @ x0
    reference = _socp_bp(A, y) if complex_ else _lp_bp(A, y)
    p = bh.Problem(A, y)
    # a start that column generation must grow along Farkas vectors (real data would
    # start from the LARS support, already final)
    start = np.array([0, 1])
    by_columns = bh.truth.basis_pursuit(p, cache=False, initial_columns=start)
    # at 64 x 128 the whole problem is below WHOLE_MIN_ENTRIES: column generation's route
    assert by_columns.info["whole_problem_after"] is None
    monkeypatch.setattr(bp_whole, "WHOLE_MIN_ENTRIES", 0)
    t = bh.truth.basis_pursuit(p, cache=False, initial_columns=start)
    assert t.status == "certified", t.message
    assert t.info["whole_problem_after"] is not None and t.info["working_set"] == p.n
    assert "whole" in t.info["restricted_forms"]
    assert t.solver == clarabel_.NAME  # BP's dual by Clarabel, not through CVXPY
    assert t.objective == pytest.approx(reference, rel=1e-8)
    assert t.objective == pytest.approx(by_columns.objective, rel=1e-12)
    assert rel(t.x, by_columns.x) <= TOL["planted"]
    assert rel(t.x, x0) <= TOL["planted"]  # this x0 is recovered: the unique solution
    assert t.info["unique"]
    if complex_:
        # the second solver saw the support, the columns at |a_j^* w| near 1, and as
        # many again (a real dense A has its LARS path on all columns already)
        assert 2 * np.count_nonzero(x0) <= t.info["second_working_set"] < p.n
    agree = TOL["agree_complex"] if complex_ else TOL["agree_real"]
    assert t.second_solver == ("clarabel" if complex_ else "lars")
    assert t.solver_distance <= agree


@pytest.mark.parametrize("complex_", [False, True], ids=["real", "complex"])
def test_dual_program_gives_x_and_a_strictly_complementary_w(complex_):
    A = _dictionary(complex_)
    x0 = _signal(complex_, seed=1)
    y = A @ x0
    out = clarabel_.solve_bp_dual(A, y, TruthSettings.for_data(is_complex=complex_))
    assert out.status in ("optimal", "inaccurate") and out.x is not None
    assert out.dual is not None
    g = np.abs(A.conj().T @ out.dual)
    support = np.abs(x0) > 0
    # x from the cone multipliers: A x = y and ||x||_1 = Re(y^* w) (no duality gap)
    assert np.linalg.norm(A @ out.x - y) <= 1e-8 * np.linalg.norm(y)
    assert np.abs(out.x).sum() == pytest.approx(np.vdot(y, out.dual).real, rel=1e-8)
    assert rel(out.x, x0) <= 1e-6
    # w: feasible, equal to sign(x) on the support, below 1 off it (interior point)
    assert g.max() <= 1 + 1e-9
    s = x0[support] / np.abs(x0[support])
    # interior-point phases on second-order cones are accurate to the square root of the
    # barrier parameter (settings.AGREE_RTOL_COMPLEX): 5e-6 measured here
    assert np.abs((A.conj().T @ out.dual)[support] - s).max() <= (1e-4 if complex_ else 1e-6)
    assert g[~support].max() < 1 - 1e-3


def test_whole_route_falls_back_to_the_restricted_solve(monkeypatch):
    """A whole-problem solve that fails leaves CVXPY + Clarabel on the same W."""
    A = _dictionary(False)
    y = A @ _signal(False)
    monkeypatch.setattr(bp_whole, "WHOLE_MIN_ENTRIES", 0)
    failed = SolveOutcome(solver="clarabel", version="", status="failed",
                          message="clarabel: NumericalError (dual)")
    monkeypatch.setattr(column_generation, "solve_whole", lambda A, y, s: failed)
    t = bh.truth.basis_pursuit(bh.Problem(A, y), cache=False,
                               initial_columns=np.array([0, 1]))
    assert t.status == "certified", t.message
    assert t.info["whole_problem_failure"] == "clarabel: NumericalError (dual)"
    assert t.solver == "cvxpy-clarabel"
    assert t.objective == pytest.approx(_lp_bp(A, y), rel=1e-8)


@pytest.mark.slow
def test_sparco_001_certified_whole():
    """Sparco 001 ([DFT, normalized Heaviside], complex 1024 x 2048): its BP value,
    215.43586, is that of a CVXPY + Clarabel SOCP on the whole problem (to 8e-8)."""
    p = bh.instances.make("sparco", problem=1)
    t = bh.truth.basis_pursuit(p, cache=False)
    assert t.status == "certified", t.message
    assert t.info["whole_problem_after"] is not None
    assert t.objective == pytest.approx(215.43586, abs=5e-6)
    assert np.count_nonzero(t.x) == 4 and t.info["unique"]
