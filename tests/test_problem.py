import numpy as np
import pytest
from scipy.sparse.linalg import LinearOperator, aslinearoperator

import benchharness as bh
from benchharness.errors import BasisPursuitWarning, InvalidParameter, InvalidProblem
from benchharness.problem import NORM_RTOL, NormEstimate, RankDeficiencyWarning, check_taus

from .tolerances import TOL


def _A(m=4, n=8, seed=0):
    return np.random.default_rng(seed).standard_normal((m, n))


@pytest.mark.parametrize(
    ("A", "y", "message"),
    [
        (_A(), np.ones(5), "shape mismatch"),
        (np.where(np.eye(4, 8) > 0, np.nan, _A()), np.ones(4), "non-finite"),
        (_A(), np.array([1.0, np.inf, 0, 0]), "non-finite"),
        (np.hstack([_A(4, 7), np.zeros((4, 1))]), np.ones(4), "zero column"),
        (_A(), np.array([]), "empty"),
        (_A()[None], np.ones(4), "2-D"),
        (np.ones(8), np.ones(4), "2-D"),
    ],
    ids=["shape", "nan-A", "inf-y", "zero-col", "empty-y", "3d", "1d"],
)
def test_validation_errors_say_what_is_wrong(A, y, message):
    with pytest.raises(InvalidProblem, match=message):
        bh.Problem(A, y)


def test_x_true_length_checked():
    with pytest.raises(InvalidProblem, match="x_true has length 3, expected 8"):
        bh.Problem(_A(), np.ones(4), x_true=np.ones(3))


def test_rank_deficient_but_consistent_is_a_warning_and_recorded():
    A = _A(2, 8)
    A = np.vstack([A, A[0] + A[1], A[0] - A[1]])  # rank 2, 4 rows
    x = np.zeros(8)
    x[3] = 1.0
    with pytest.warns(RankDeficiencyWarning, match="2 of 4"):
        p = bh.Problem(A, A @ x, x_true=x)
    assert p.rank == 2
    assert p.range_basis().shape == (4, 2)


@pytest.mark.parametrize("cplx", [False, True])
def test_norm_matches_svd_by_every_route(cplx):
    A = _A(30, 70, seed=3) + (1j * _A(30, 70, seed=4) if cplx else 0)
    exact = np.linalg.svd(A, compute_uv=False)[0]
    p = bh.Problem(A, A @ np.ones(70))
    assert p.norm == pytest.approx(exact, rel=TOL["norm"])  # from the SVD done at construction
    assert p.norm_estimate.method == "svd"
    gram_route = bh.Problem(A, A @ np.ones(70))
    gram_route.__dict__.pop("_svd")  # as for a dense A too large for the eager SVD
    assert gram_route.norm == pytest.approx(exact, rel=TOL["norm"])
    assert gram_route.norm_estimate.method == "gram_eigh"
    op = bh.Problem(aslinearoperator(A), A @ np.ones(70), meta={"family": "op"})
    est = op.norm_estimate
    assert est.method == "lanczos" and 0 < est.products <= 2 * 30
    assert abs(est.value - exact) <= est.rtol * exact and est.rtol <= NORM_RTOL
    assert op.norm == est.value


def test_stated_norm_is_used_and_checked():
    # ||A||_2 = 2 exactly: orthonormal rows scaled by the singular values 2, 1.5 ... 0.5
    Q = np.linalg.qr(_A(100, 40, seed=14))[0].T
    A = np.r_[2.0, np.linspace(1.5, 0.5, 39)][:, None] * Q
    y = A @ np.ones(100)
    p = bh.Problem(aslinearoperator(A), y, meta={"norm": 2.0})
    assert p.norm_estimate == NormEstimate(2.0, "stated", 0.0, 1)
    with pytest.raises(InvalidProblem, match=r"meta\['norm'\] = 0.5 is wrong"):
        _ = bh.Problem(aslinearoperator(A), y, meta={"norm": 0.5}).norm
    for bad in (-1.0, float("nan"), "1", True):
        with pytest.raises(InvalidProblem, match="must be a positive number"):
            _ = bh.Problem(aslinearoperator(A), y, meta={"norm": bad}).norm


def test_non_finite_products_are_an_invalid_problem():
    A = _A(20, 50, seed=15)
    bad = LinearOperator(A.shape, matvec=lambda x: np.full(20, np.nan),
                         rmatvec=lambda r: A.T @ r, dtype=np.float64)
    p = bh.Problem(bad, np.ones(20))
    with pytest.raises(InvalidProblem, match="A returned non-finite values"):
        _ = p.norm


def test_tau_is_alpha_times_max_abs_adjoint_data():
    A = _A() + 1j * _A(seed=1)
    y = np.array([1.0, -2.0, 0.5j, 3.0])
    p = bh.Problem(A, y)
    expected = np.max(np.abs(A.conj().T @ y))
    assert p.tau(2.5) == pytest.approx(2.5 * expected, rel=TOL["roundoff"])
    np.testing.assert_allclose(p.tau([0.5, 20]), [0.5 * expected, 20 * expected],
                               rtol=TOL["roundoff"])


def test_products_use_conjugate_transpose():
    A = _A() + 1j * _A(seed=1)
    p = bh.Problem(A, np.ones(4))
    r = np.arange(4) + 1j
    np.testing.assert_allclose(p.rmatvec(r), A.conj().T @ r, rtol=TOL["roundoff"])
    X = np.ones((8, 3))
    np.testing.assert_allclose(p.matvec(X), A @ X, rtol=TOL["roundoff"])


def test_hash_is_content_based():
    A = _A()
    y = np.ones(4)
    h1 = bh.Problem(A, y).hash
    assert bh.Problem(A.copy(), y.copy()).hash == h1
    y2 = y.copy()
    y2[0] += 1e-12
    assert bh.Problem(A, y2).hash != h1
    assert bh.Problem(A.astype(complex), y).hash != h1


def test_feasibility_is_checked_on_the_noise_free_data_when_given():
    A = _A(2, 8)
    A = np.vstack([A, A[0] + A[1]])  # rank 2: y must satisfy y[2] = y[0] + y[1]
    x = np.zeros(8)
    x[1] = 1.0
    b = A @ x
    e = np.array([0.0, 0.0, 0.1])
    with pytest.warns(RankDeficiencyWarning):
        p = bh.Problem(A, b + e, x_true=x, b=b, noise=e)
    assert p.outside_range > 0.01
    assert p.bp_infeasible is None  # b is in the range: the noise is a stated perturbation
    with pytest.warns(BasisPursuitWarning, match="y is outside the range"):
        assert "y is outside the range" in bh.Problem(A, b + e).bp_infeasible
    with pytest.warns(BasisPursuitWarning, match="b .the noise-free data. is outside"):
        bh.Problem(A, b + e, b=b + e)


# -- a user's own data: measured (noisy, no b) and tall (m >= n) -- facts, not errors -------
def test_measured_noisy_data_is_a_problem_whose_bp_is_infeasible():
    """The paper's Fig. 4 setting on one's own measurements: y with noise and no b."""
    A = np.ones((4, 1)) * _A(1, 8)  # rank 1: almost every y is outside its range
    y = np.array([1.0, 2.0, 3.0, 4.0])
    with pytest.warns(BasisPursuitWarning, match=r"y is outside the range of A .* the BP "
                                                  r"truth is recorded as infeasible") as rec:
        p = bh.Problem(A, y)
    assert rec[0].filename == __file__  # attributed to the caller, not to dataclass code
    assert p.bp_infeasible.startswith("y is outside the range of A (relative distance")
    t = bh.truth.basis_pursuit(p)
    assert t.status == "infeasible" and t.x is None
    (lasso,) = bh.truth.lasso(p, p.tau([0.1]))
    assert lasso.status in ("certified", "solved_unverified") and lasso.x is not None


def test_tall_data_is_a_problem_with_its_unique_bp_solution():
    """m >= n (regression data such as scikit-learn's diabetes set, 442 x 10)."""
    rng = np.random.default_rng(3)
    A = rng.standard_normal((442, 10))
    x = np.zeros(10)
    x[[1, 4]] = [1.0, -2.0]
    with pytest.warns(BasisPursuitWarning, match=r"442 x 10 \(m >= n\)"):
        p = bh.Problem(A, A @ x, x_true=x)
    assert p.bp_infeasible is None
    t = bh.truth.basis_pursuit(p)  # full column rank: the unique solution of A x = y
    assert t.status == "certified"
    # elementwise, zero entries included: TOL['planted'] bounds the norm only, which at
    # ||x|| = sqrt(5) would allow 2e-9 on a zero entry
    np.testing.assert_allclose(t.x, x, rtol=0, atol=1e-10)
    with pytest.warns(BasisPursuitWarning):
        noisy = bh.Problem(A, A @ x + 0.1 * rng.standard_normal(442))
    assert "outside the range" in noisy.bp_infeasible
    assert bh.truth.basis_pursuit(noisy).status == "infeasible"
    trace = bh.solve(noisy, "fista", alpha=0.1, max_iter=2000, tol=1e-10)
    assert trace.status == "converged"


def test_rank_deficiency_warning_names_the_caller():
    A = _A(2, 8)
    A = np.vstack([A, A[0] + A[1]])
    with pytest.warns(RankDeficiencyWarning) as rec:
        bh.Problem(A, A @ np.ones(8))
    assert rec[0].filename == __file__


def test_check_taus_keeps_positive_floats_and_shows_the_first_bad_one():
    assert check_taus([0.5, 2]).tolist() == [0.5, 2.0]
    for bad, shown in (([1.0, 0.0], "got 0.0$"), ([np.inf], "got inf$"), ([2, -1], "got -1.0$")):
        with pytest.raises(InvalidParameter, match=shown):
            check_taus(bad)
    for bad in ([], [[1.0]], [1 + 1j]):
        with pytest.raises(InvalidParameter, match="taus must be"):
            check_taus(bad)


def test_old_import_paths_still_work():
    import benchharness.algorithms.batch as batch
    import benchharness.linalg as core
    from benchharness import problem

    assert problem.gram_norm is core.gram_norm and problem.RANK_RTOL == core.RANK_RTOL
    assert callable(batch.check_taus)
