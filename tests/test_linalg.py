"""The numerical core against independent references: explicit adjoints, SVDs, hand values."""

import warnings

import numpy as np
import pytest
from scipy.sparse.linalg import aslinearoperator

import benchharness as bh
from benchharness import linalg
from benchharness.errors import BasisPursuitWarning, SolverError
from benchharness.linalg import NORM_RTOL, NormWarning, gram_norm

from .tolerances import TOL


def _A(m=4, n=8, seed=0):
    return np.random.default_rng(seed).standard_normal((m, n))


@pytest.mark.parametrize("cplx", [False, True])
@pytest.mark.parametrize("k", [None, 3])
def test_products_equal_the_explicit_conjugate_transpose_dense_operator_and_stored(cplx, k):
    A = _A(6, 10, 1) + (1j * _A(6, 10, 2) if cplx else 0)
    rng = np.random.default_rng(3)
    shape_x, shape_r = ((10,), (6,)) if k is None else ((10, k), (6, k))
    x = rng.standard_normal(shape_x) + (1j * rng.standard_normal(shape_x) if cplx else 0)
    r = rng.standard_normal(shape_r) + (1j * rng.standard_normal(shape_r) if cplx else 0)
    AH = np.conj(A).T.copy()
    op = aslinearoperator(A)
    tol = dict(rtol=0, atol=TOL["roundoff"])  # the entries are O(1)
    for M in (A, op):
        assert np.allclose(linalg.matvec(M, x), A @ x, **tol)
        assert np.allclose(linalg.rmatvec(M, r), AH @ r, **tol)
    assert np.allclose(linalg.rmatvec(A, r, AH=AH), AH @ r, **tol)
    p = bh.Problem(A, A @ np.ones(10))
    assert np.allclose(p.rmatvec(r), AH @ r, **tol)
    assert np.allclose(p.matvec(x), A @ x, **tol)


def test_columns_of_an_operator_are_the_dense_columns_in_blocks(monkeypatch):
    A = _A(5, 40, 4)
    S = np.array([39, 0, 7, 7, 21])
    monkeypatch.setattr(linalg, "_BLOCK", 80)  # two columns of the identity per product
    assert np.array_equal(linalg.columns(aslinearoperator(A), S), A[:, S])
    assert np.array_equal(linalg.columns(A, S), A[:, S])


def test_rcond_triangular_against_the_1_norm_condition_number():
    R = np.triu(_A(5, 5, 5)) + 5 * np.eye(5)
    exact = 1.0 / np.linalg.cond(R, 1)
    assert exact / 5 <= linalg.rcond_triangular(R) <= 5 * exact  # an estimate, within k
    assert linalg.rcond_triangular(np.diag([1.0, 0.0])) == 0.0
    assert linalg.rcond_triangular(np.zeros((0, 0))) == 1.0


def test_range_residuals_and_bp_infeasibility_on_a_hand_made_range():
    # A = diag(1, 1e-12) padded: the exact range is both axes, the numerical one the first
    A = np.array([[1.0, 0.0, 0.0], [0.0, 1e-12, 0.0]])
    U, s = linalg.thin_svd(A)
    assert np.allclose(s, [1.0, 1e-12])
    y = np.array([3.0, 4.0])
    exact, numerical = linalg.range_residuals(U, s, y, 3)
    zero = pytest.approx(0.0, abs=TOL["ulp"])
    assert exact == zero and numerical == pytest.approx(0.8)
    assert linalg.bp_infeasibility(U, s, y, 3) == (zero, None)
    B = np.array([[1.0, 2.0, 3.0], [2.0, 4.0, 6.0]])  # rank one: range spanned by (1, 2)
    U, s = linalg.thin_svd(B)
    d, reason = linalg.bp_infeasibility(U, s, np.array([2.0, -1.0]), 3, "b (the noise-free data)")
    assert d == pytest.approx(1.0)
    assert reason is not None and reason.startswith("b (the noise-free data) is outside the range")
    assert "A x = b has no solution, basis pursuit is infeasible" in reason


def _rank_deficient_data(distance, cplx=False, seed=0):
    """A 6 x 12 matrix of rank 3 and y at a given relative distance from its range."""
    rng = np.random.default_rng(seed)

    def draw(*shape):
        z = rng.standard_normal(shape)
        return z + 1j * rng.standard_normal(shape) if cplx else z

    A = draw(6, 3) @ draw(3, 12)
    b = A @ np.where(np.arange(12) < 2, 1.0, 0.0)
    U = np.linalg.svd(A)[0]
    u = U[:, 5]  # a unit vector orthogonal to the range
    t = distance / np.sqrt(1.0 - distance**2) * np.linalg.norm(b)  # ||y - P y|| / ||y|| = distance
    return A, b + t * u


@pytest.mark.parametrize("cplx", [False, True])
@pytest.mark.parametrize(("distance", "infeasible"), [
    (2e-6, True), (1.1e-6, True),  # just outside: above the tolerance of 1e-6
    (9e-7, False), (5e-7, False), (0.0, False),  # just inside: round-off and tiny noise
])
def test_feasibility_on_both_sides_of_its_tolerance(cplx, distance, infeasible):
    """The rule draws its line at a relative distance of 1e-6 (``FEASIBILITY_RTOL``): a y a
    few 1e-6 outside the range is infeasible, one a few 1e-7 outside is noise."""
    A, y = _rank_deficient_data(distance, cplx)
    U, s = linalg.thin_svd(A)
    d, reason = linalg.bp_infeasibility(U, s, y, A.shape[1])
    assert d == pytest.approx(distance, rel=1e-6, abs=1e-12)
    assert (reason is not None) is infeasible
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        p = bh.Problem(A, y)
    warned = [w for w in caught if issubclass(w.category, BasisPursuitWarning)]
    assert (p.bp_infeasible is not None) is infeasible and bool(warned) is infeasible


def test_problem_and_the_bp_truth_say_infeasibility_in_the_same_words():
    A = np.array([[1.0, 2.0, 3.0, 1.0], [2.0, 4.0, 6.0, 2.0]])
    with pytest.warns(Warning):
        p = bh.Problem(A, np.array([2.0, -1.0]))
    t = bh.truth.basis_pursuit(p, cache=False)
    assert t.status == "infeasible" and p.bp_infeasible is not None
    assert p.bp_infeasible in t.message


@pytest.mark.parametrize("cplx", [False, True])
def test_largest_margin_dual_beats_the_least_squares_one_and_meets_a_direct_program(cplx):
    import cvxpy as cp

    rng = np.random.default_rng(7)
    m, n, k = 12, 40, 4
    A = rng.standard_normal((m, n)) + (1j * rng.standard_normal((m, n)) if cplx else 0)
    A /= np.linalg.norm(A, axis=0)
    S = np.arange(k)
    s = np.exp(2j * np.pi * rng.random(k)) if cplx else rng.choice([-1.0, 1.0], k)
    Q, R = np.linalg.qr(A[:, S], mode="complete")
    w0 = Q[:, :k] @ np.linalg.solve(R[:k].conj().T, s)
    off = np.arange(k, n)
    w = linalg.largest_margin_dual(A[:, off], w0, Q[:, k:])
    # the constraint, to round-off
    np.testing.assert_allclose(A[:, S].conj().T @ w, s, rtol=0, atol=TOL["kkt"])
    t = float(np.max(np.abs(A[:, off].conj().T @ w)))
    assert t <= float(np.max(np.abs(A[:, off].conj().T @ w0))) + 1e-9
    # the same program written directly in w, solved by CVXPY + Clarabel
    v = cp.Variable(m, complex=cplx)
    AH = A.conj().T
    direct = cp.Problem(cp.Minimize(cp.norm_inf(AH[off] @ v)), [AH[S] @ v == s])
    direct.solve(solver=cp.CLARABEL)
    assert t == pytest.approx(direct.value, rel=TOL["independent"])


def test_largest_margin_dual_failure_is_a_solver_error(monkeypatch):
    class Failed:
        status, x, message = 4, None, "numerical trouble"

    calls = []

    def failing_linprog(*args, **kwargs):
        calls.append(kwargs.get("method"))
        return Failed()

    monkeypatch.setattr(linalg, "linprog", failing_linprog)
    A = _A(4, 9, 8)
    Q = np.linalg.qr(A[:, :2], mode="complete")[0]
    with pytest.raises(SolverError, match="certificate LP: numerical trouble"):
        linalg.largest_margin_dual(A[:, 2:], Q[:, 0], Q[:, 2:])
    assert calls == ["highs"]  # the one LP, by HiGHS, and its failure is the error


def _spectrum(m, n, s, seed, cplx=False):
    """An m x n matrix with singular values s (descending), random singular vectors."""
    rng = np.random.default_rng(seed)

    def orth(rows, cols):
        M = rng.standard_normal((rows, cols)) + (1j * rng.standard_normal((rows, cols))
                                                 if cplx else 0)
        return np.linalg.qr(M)[0]

    r = len(s)
    return (orth(m, r) * np.asarray(s)) @ orth(n, r).conj().T


# generic operators without a stated norm: Gaussian, clustered top singular values,
# all equal (the partial-transform case), rank-deficient, a wide range, tall (A^* A side)
OPERATORS = [
    ("gaussian", lambda: _A(120, 500, seed=5)),
    ("gaussian-complex", lambda: _A(80, 300, seed=6) + 1j * _A(80, 300, seed=7)),
    ("clustered", lambda: _spectrum(150, 400, np.r_[1.0, 1 - 1e-4, 1 - 2e-4,
                                                    np.linspace(0.9, 0.1, 147)], 8)),
    ("all-equal", lambda: _spectrum(60, 200, np.full(60, 3.0), 9)),
    ("rank-deficient", lambda: _spectrum(90, 200, np.r_[5.0, 2.0, np.full(8, 1.0)], 10, True)),
    ("wide-range", lambda: _spectrum(50, 120, np.geomspace(1e-3, 1e-9, 50), 11)),
    ("tall", lambda: _A(400, 90, seed=12)),
]


@pytest.mark.parametrize(("name", "make"), OPERATORS, ids=[o[0] for o in OPERATORS])
def test_operator_norm_within_its_stated_tolerance_of_the_svd(name, make):
    A = make()
    exact = np.linalg.svd(A, compute_uv=False)[0]
    op = aslinearoperator(A)
    est = gram_norm(op.matvec, op.rmatvec, A.shape, A.dtype)
    assert est.method == "lanczos" and est.rtol <= NORM_RTOL
    assert est.value <= exact * (1 + 1e-14)  # a Rayleigh quotient: never above
    assert abs(est.value - exact) <= est.rtol * exact


@pytest.mark.parametrize(("name", "make"), OPERATORS[:3], ids=[o[0] for o in OPERATORS[:3]])
def test_power_fallback_states_a_bound_that_holds(name, make):
    A = make()
    exact = np.linalg.svd(A, compute_uv=False)[0]
    op = aslinearoperator(A)
    with pytest.warns(NormWarning, match="known only to a relative"):
        est = gram_norm(op.matvec, op.rmatvec, A.shape, A.dtype, max_steps=3, cycles=1,
                        power_steps=200)
    assert est.rtol > NORM_RTOL and est.products == 2 * (3 + 200)
    assert est.value <= exact * (1 + 1e-14)
    assert abs(est.value - exact) <= est.rtol * exact


def test_norm_that_cannot_be_found_is_a_solver_error():
    A = _spectrum(150, 400, np.r_[1.0, np.full(149, 0.99)], 13)
    op = aslinearoperator(A)
    with pytest.raises(SolverError, match=r"\|\|A\|\|_2 not found: after 4 products"), \
            pytest.warns(NormWarning):
        gram_norm(op.matvec, op.rmatvec, A.shape, A.dtype, max_steps=1, cycles=1,
                  power_steps=1)


# -- the range's two cuts, each on both sides, with U and s given by hand --------------------
_EPS = np.finfo(float).eps


def _axes(m, k):
    return np.eye(m)[:, :k]


def test_the_exact_range_cuts_at_max_m_n_eps_s1_also_for_a_tall_matrix():
    """m = 200 > n = 2: the exact cut is 200 eps s_1 (max(m, n), not n), so a singular value
    of 150 eps s_1 is outside the exact range and y along its vector is all outside."""
    U, y = _axes(200, 2), np.eye(200)[1]
    assert linalg.range_residuals(U, np.array([1.0, 150 * _EPS]), y, 2) == (1.0, 1.0)
    assert linalg.range_residuals(U, np.array([1.0, 250 * _EPS]), y, 2)[0] == 0.0


def test_the_numerical_range_cuts_at_rtol_times_s1_and_excludes_the_cut_itself():
    U, y = _axes(3, 2), np.array([0.0, 1.0, 0.0])
    rtol = linalg.RANK_RTOL
    # s_2 = rtol s_1 exactly (s_1 = 2): on the cut, so outside the numerical range
    assert linalg.range_residuals(U, np.array([2.0, 2.0 * rtol]), y, 4) == (0.0, 1.0)
    # s_2 = rtol s_1 / 2 (s_1 = 2): below the cut rtol s_1, though above rtol / s_1
    assert linalg.range_residuals(U, np.array([2.0, rtol]), y, 4) == (0.0, 1.0)
    assert linalg.range_residuals(U, np.array([2.0, 4.0 * rtol]), y, 4) == (0.0, 0.0)


@pytest.mark.parametrize(("y", "expected"), [
    (np.zeros(3), (0.0, 0.0)),  # y = 0 is in every range
    (np.array([0.0, 0.0, 1.0]), (1.0, 1.0)),  # unit norm, all outside
    (np.array([0.0, 0.0, 0.5]), (1.0, 1.0)),
])
def test_range_residuals_of_zero_and_of_unit_data_by_hand(y, expected):
    assert linalg.range_residuals(_axes(3, 2), np.array([1.0, 0.5]), y, 4) == expected


def test_thin_svd_of_a_tall_matrix_has_min_m_n_left_vectors():
    A = np.random.default_rng(0).standard_normal((7, 3))
    U, s = linalg.thin_svd(A)
    assert U.shape == (7, 3) and s.shape == (3,)
    assert np.allclose(U * s @ np.linalg.svd(A)[2], A, atol=1e-12)
    # and its range residuals run on it: y = A z lies in the range
    assert linalg.range_residuals(U, s, A @ np.ones(3), 3)[0] < 1e-14


def test_feasibility_at_exactly_its_tolerance_and_one_ulp_above(monkeypatch):
    """The line drawn with the computed distance itself: ``distance <= FEASIBILITY_RTOL``
    is feasible, the next float up is not; the default name is y."""
    A, y = _rank_deficient_data(1e-6)
    U, s = linalg.thin_svd(A)
    d = linalg.range_residuals(U, s, y, A.shape[1])[0]
    monkeypatch.setattr(linalg, "FEASIBILITY_RTOL", d)
    assert linalg.bp_infeasibility(U, s, y, A.shape[1]) == (d, None)
    monkeypatch.setattr(linalg, "FEASIBILITY_RTOL", float(np.nextafter(d, 0.0)))
    _, reason = linalg.bp_infeasibility(U, s, y, A.shape[1])
    assert reason is not None and reason.startswith("y is outside the range of A (relative ")
    assert reason.endswith("A x = y has no solution, basis pursuit is infeasible")
