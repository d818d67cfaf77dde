"""The product counter: every route to A counts, the values are those of A itself, and the
traces of the built-ins add up to the counter, which agrees with an operator that counts
its own applications (an independent tally kept in the test)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy.sparse.linalg import LinearOperator

import benchharness as bh
from benchharness.algorithms import batch as batch_module
from benchharness.algorithms import fista, gelma, ista
from benchharness.algorithms.products import adjoint_y, counter_of, counting


class TallyOperator(LinearOperator):
    """A dense matrix as an operator that counts the columns it is applied to."""

    def __init__(self, M: np.ndarray) -> None:
        super().__init__(dtype=M.dtype, shape=M.shape)
        self.M = M
        self.calls = 0

    def _matvec(self, x):
        self.calls += 1
        return self.M @ x

    def _rmatvec(self, r):
        self.calls += 1
        return self.M.conj().T @ r

    def _matmat(self, X):
        self.calls += X.shape[1]
        return self.M @ X

    def _rmatmat(self, R):
        self.calls += R.shape[1]
        return self.M.conj().T @ R


def _dense(seed=0, m=30, n=80, cplx=False):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((m, n)) / np.sqrt(m)
    if cplx:
        A = A + 1j * rng.standard_normal((m, n)) / np.sqrt(m)
    x = np.zeros(n, dtype=A.dtype)
    x[rng.choice(n, 4, replace=False)] = rng.standard_normal(4)
    return A, x


@pytest.mark.parametrize("cplx", [False, True])
def test_dense_view_counts_every_product_and_keeps_the_values(cplx):
    A, x = _dense(cplx=cplx)
    p = bh.Problem(A, A @ x, x_true=x)
    view, c = counting(p)
    X = np.random.default_rng(1).standard_normal((80, 3))
    R = np.random.default_rng(2).standard_normal((30, 5))
    AH = A.conj().T
    checks = [
        (lambda: view.matvec(X[:, 0]), A @ X[:, 0], 1),
        (lambda: view.matvec(X), A @ X, 3),
        (lambda: view.rmatvec(R), p.rmatvec(R), 5),
        (lambda: view.A @ X, A @ X, 3),
        (lambda: view.A.T @ R, A.T @ R, 5),
        (lambda: view.A.conj().T @ R, AH @ R, 5),
        (lambda: view.AH @ R[:, 0], p.AH @ R[:, 0], 1),
        (lambda: R.T @ view.A, R.T @ A, 5),           # five row vectors times A: A^T r
        (lambda: np.dot(view.A, X), A @ X, 3),
        (lambda: view.A.dot(X[:, 1]), A @ X[:, 1], 1),
        (lambda: np.matmul(view.A, X), A @ X, 3),
        (lambda: view.A.matmat(X), A @ X, 3),
        (lambda: view.A.rmatvec(R[:, 0]), AH @ R[:, 0], 1),
    ]
    for fn, expected, cols in checks:
        before = c.products
        out = fn()
        assert c.products - before == cols
        assert type(out) is np.ndarray
        np.testing.assert_array_equal(out, expected)
    # column access is not a product; products of a slice are products of A_S
    before = c.products
    S = view.A[:, [1, 5, 7]]
    np.testing.assert_array_equal(S @ X[:3], A[:, [1, 5, 7]] @ X[:3])
    np.testing.assert_array_equal(np.abs(view.A), np.abs(A))
    assert c.products == before
    assert c.forward + c.adjoint == c.products


def test_operator_view_counts_and_forwards_columns():
    p = bh.instances.make("partial_dct", seed=0, m=64, n=256, k=5)
    view, c = counting(p)
    assert view.is_operator and counter_of(view) is c and counter_of(p) is None
    X = np.random.default_rng(0).standard_normal((256, 4))
    np.testing.assert_array_equal(view.A.matmat(X), p.A.matmat(X))
    np.testing.assert_array_equal(view.A @ X[:, 0], p.A @ X[:, 0])
    np.testing.assert_array_equal(view.A.H @ view.y, p.A.rmatvec(p.y))
    assert (c.forward, c.adjoint) == (5, 1)
    np.testing.assert_array_equal(view.A.columns(np.array([3, 9])),
                                  p.A.columns(np.array([3, 9])))
    assert c.products == 6
    # shared facts are the original's and cost nothing on the view
    assert view.norm == p.norm and view.tau_max == p.tau_max and c.products == 6
    assert counting(view) == (view, c)  # never counted twice


def test_the_cached_adjoint_counts_each_use():
    A, x = _dense()
    p = bh.Problem(A, A @ x, x_true=x)
    view, c = counting(p)
    g = adjoint_y(view, 4)
    np.testing.assert_array_equal(g, A.T @ p.y)
    assert c.products == 4
    assert adjoint_y(view) is g and c.products == 5


METHODS = {"gelma": gelma, "ista": ista, "fista": fista}


@pytest.mark.parametrize(("name", "step_rule"), [("gelma", None), ("gelma", "whole_matrix"),
                                                 ("ista", None), ("fista", None)])
def test_traces_add_up_to_the_counter_and_to_the_operators_own_tally(name, step_rule,
                                                                     monkeypatch):
    uses = []  # columns started from the kept A^* y (the operator sees none of them)

    def tallied(problem, columns=1):
        uses.append(columns)
        return adjoint_y(problem, columns)

    monkeypatch.setattr(batch_module, "adjoint_y", tallied)
    A, x = _dense(seed=3, m=40, n=120)
    op = TallyOperator(A)
    p = bh.Problem(op, op @ x, x_true=x, meta={"norm": float(np.linalg.norm(A, 2))})
    taus = p.tau(np.array([0.05, 0.3, 0.9, 1.5]))
    adjoint_y(p)  # the shared facts, computed by the harness before the run
    assert p.norm > 0
    op.calls = 0
    view, c = counting(p)
    settings = {"step_rule": step_rule} if step_rule else {}
    traces = METHODS[name](view, taus, max_iter=60, tol=1e-9, **settings)
    assert sum(t.products for t in traces) == c.products
    # the operator saw every product but the uses of the kept A^* y (one per column at
    # least: every column starts from it)
    assert c.products == op.calls + sum(uses) and sum(uses) >= len(taus)
    for t in traces:
        if name == "gelma" and step_rule is None:
            # two per iteration, plus one adjoint per step redone for a grown support
            assert t.products >= 2 * t.iterations
        else:
            assert t.products == 2 * t.iterations, (name, t.alpha)


def test_a_diverged_column_paid_for_the_iterate_it_rejected():
    A, x = _dense(seed=4)
    p = bh.Problem(A, A @ x, x_true=x)
    with pytest.warns(bh.algorithms.StepSizeWarning):
        (t,) = ista(p, p.tau([0.1]), max_iter=500, tol=0, step=2.5 / p.norm**2)
    assert t.status == "diverged"
    assert t.products == 2 * (t.iterations + 1) == 2 * t.info["diverged_at"]


def plain_plugin(problem, taus, *, max_iter, tol, references=None, rng=None):
    """A plugin that knows nothing of counting: three products, and it draws from rng."""
    problem.matvec(np.zeros((problem.n, 2)))
    problem.rmatvec(problem.y)
    row = pd.DataFrame([dict.fromkeys(bh.algorithms.HISTORY_COLUMNS, 0.0)])
    return [bh.algorithms.Trace(algorithm="plain", x=rng.standard_normal(problem.n),
                                iterations=1, status="max_iter", tau=float(t), alpha=0.0,
                                history=row) for t in taus]


plain_plugin.solves = "lasso"  # type: ignore[attr-defined]


def test_solve_counts_a_plugin_that_does_not_and_passes_it_rng(monkeypatch):
    A, x = _dense()
    p = bh.Problem(A, A @ x, x_true=x)
    ref = f"{__name__}:plain_plugin"
    traces = bh.solve(p, ref, alpha=[0.1, 0.2], max_iter=5, rng=7)
    assert [t.products for t in traces] == [2, 1]  # 3 shared by two traces, rest first
    again = bh.solve(p, ref, alpha=[0.1, 0.2], max_iter=5, rng=7)
    np.testing.assert_array_equal(traces[0].x, again[0].x)
    default = bh.solve(p, ref, alpha=[0.1, 0.2], max_iter=5)
    np.testing.assert_array_equal(
        default[0].x, np.random.default_rng(0).standard_normal(p.n))
    with pytest.raises(bh.errors.InvalidParameter, match="rng must be"):
        bh.solve(p, ref, alpha=0.1, rng="seven")


def test_solve_traces_carry_the_builtins_products():
    A, x = _dense()
    p = bh.Problem(A, A @ x, x_true=x)
    t = bh.solve(p, "ista", alpha=0.2, max_iter=40, tol=0)
    assert t.iterations == 40 and t.products == 80
