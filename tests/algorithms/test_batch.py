"""A batch of k taus equals k separate runs, to round-off; finished columns leave the batch."""

from __future__ import annotations

import numpy as np
import pytest

import benchharness as bh
from benchharness.algorithms import TauBatch, fista, gelma, ista

METHODS = {"gelma": gelma, "ista": ista, "fista": fista}
ALPHAS = {"gelma": (0.5, 2.0, 20.0, 200.0), "ista": (0.05, 0.2, 0.5, 2.0),
          "fista": (0.05, 0.2, 0.5, 2.0)}


@pytest.mark.parametrize("name", METHODS)
@pytest.mark.parametrize("case", ["gaussian", "certified_complex"])
def test_batched_equals_sequential_without_stop(name, case, request):
    c = request.getfixturevalue(case)
    p, fn = c.problem, METHODS[name]
    taus = p.tau(np.asarray(ALPHAS[name]))
    batch = fn(p, taus, max_iter=300, tol=0, references={"x_bp": c.x_bp})
    for j, tau in enumerate(taus):
        (alone,) = fn(p, [tau], max_iter=300, tol=0, references={"x_bp": c.x_bp})
        t = batch[j]
        scale = max(np.abs(alone.x).max(), 1e-300)
        np.testing.assert_allclose(t.x, alone.x, rtol=0, atol=1e-10 * scale)
        assert t.iterations == alone.iterations == 300
        np.testing.assert_allclose(t.history["err_x_bp"], alone.history["err_x_bp"],
                                   rtol=1e-8, atol=1e-13)
        assert t.history["iteration"].tolist() == alone.history["iteration"].tolist()


@pytest.mark.parametrize("name", METHODS)
def test_columns_stop_on_their_own_and_match_separate_runs(name, gaussian):
    p, fn = gaussian.problem, METHODS[name]
    taus = p.tau(np.asarray(ALPHAS[name]))
    batch = fn(p, taus, max_iter=4000, tol=1e-9)
    iters = [t.iterations for t in batch]
    assert len(set(iters)) > 1  # they did stop at different iterations
    for j, tau in enumerate(taus):
        (alone,) = fn(p, [tau], max_iter=4000, tol=1e-9)
        assert batch[j].status == alone.status == "converged"
        assert abs(batch[j].iterations - alone.iterations) <= 1
        scale = np.abs(alone.x).max() if np.any(alone.x) else 1.0
        np.testing.assert_allclose(batch[j].x, alone.x, rtol=0, atol=1e-8 * scale)
        assert batch[j].history["iteration"].iloc[-1] == batch[j].iterations


def test_each_trace_gets_its_share_of_the_time_and_the_batch_facts(gaussian):
    p = gaussian.problem
    traces = fista(p, p.tau([0.05, 2.0]), max_iter=500, tol=1e-10)
    assert traces[1].iterations == 1 < traces[0].iterations
    assert traces[0].seconds > traces[1].seconds > 0  # the second left the batch early
    for t in traces:
        assert t.info["batch_size"] == 2
        assert t.info["seconds_batch"] == pytest.approx(sum(u.seconds for u in traces))


def test_a_given_delta_judges_as_the_one_formed_from_the_iterates(gaussian):
    """``observe(..., delta=X - X_prev)`` (FISTA's) stops and records exactly as without."""
    p = gaussian.problem
    runs = []
    for give in (False, True):
        batch = TauBatch(p, p.tau([0.1, 0.3, 0.6]), algorithm="test", objective="lasso",
                         max_iter=200, tol=1e-6, references=None)
        target = np.random.default_rng(5).standard_normal((p.n, 3))
        rate = np.asarray([0.5, 0.7, 0.9])  # three speeds: the columns stop apart
        X = X_prev = batch.zeros(p.n)
        while True:
            R = p.y[:, None] - p.matvec(X)
            keep = batch.observe(X, R, X_prev, delta=X - X_prev if give else None)
            if batch.done:
                break
            if keep is not None:
                X, target, rate = X[:, keep], target[:, keep], rate[keep]
            X_prev, X = X, target + rate * (X - target)
        runs.append(batch.traces())
    without, given = runs
    assert len({t.iterations for t in without}) == 3
    for s, t in zip(without, given, strict=True):
        assert (s.iterations, s.status) == (t.iterations, t.status) != (200, "max_iter")
        np.testing.assert_array_equal(s.x, t.x)
        np.testing.assert_array_equal(s.history.to_numpy(float), t.history.to_numpy(float))


@pytest.mark.parametrize("complex_", [False, True])
def test_trace_dual_gives_a_certified_bound_gelma_makes_tight(complex_):
    """Trace.dual: GeLMA's z + r is a BP dual at its limit, so the weak-duality bound
    Re(y^* w) / ||A^* w||_inf reaches ||x_bp||_1; every method's bound stays below it."""
    from benchharness.truth import lower_bound

    p = bh.instances.make("certified", seed=0, m=40, n=120, k=5, complex=complex_)
    opt = float(np.sum(np.abs(p.x_true)))  # certified: x_true is the unique BP solution
    for name, alphas in (("gelma", [2, 20]), ("ista", [0.01]), ("fista", [0.01])):
        for t in bh.solve(p, name, alpha=alphas, max_iter=3000, tol=1e-12):
            assert t.dual is not None and t.dual.shape == (p.m,)
            lb = lower_bound(p.A, p.y, t.dual)
            assert lb <= opt * (1 + 1e-12), (name, t.alpha)
            if name == "gelma":
                assert lb == pytest.approx(opt, rel=1e-8), t.alpha
            else:  # y - A x of a LASSO solution: a valid, looser bound
                assert lb > 0.99 * opt


def _batch_method(make_state, step):
    """A TauBatch method whose live state and step are the test's."""
    from benchharness.algorithms import TauBatch

    def run(problem, taus, *, max_iter, tol, references=None):
        batch = TauBatch(problem, taus, algorithm="mine", objective="lasso",
                         max_iter=max_iter, tol=tol, references=references)
        s = make_state(batch)
        for R in batch.steps(s):
            s.X = step(s, R)
        return batch.traces()
    return run


def test_live_refuses_a_state_that_is_not_per_column_naming_it():
    p = bh.instances.make("gaussian", seed=0, m=20, n=50, k=3)
    shared = _batch_method(lambda b: b.live(X=b.zeros(p.n), M=np.eye(p.n)),
                           lambda s, R: s.X)
    with pytest.raises(bh.errors.InvalidParameter,
                       match=r"'mine': live state 'M' has shape \(50, 50\); every array "
                             r"of the live state has the 2 live columns"):
        shared(p, p.tau([0.1, 0.2]), max_iter=5, tol=0)


def test_a_one_dimensional_iterate_is_named():
    p = bh.instances.make("gaussian", seed=0, m=20, n=50, k=3)
    flat = _batch_method(lambda b: b.live(X=b.zeros(p.n)), lambda s, R: np.zeros(p.n))
    with pytest.raises(bh.errors.SolverError,
                       match=r"'mine' assigned s.X of shape \(50,\); the iterate is \(50, 2\)"):
        flat(p, p.tau([0.1, 0.2]), max_iter=5, tol=0)
    with pytest.raises(bh.errors.InvalidParameter, match=r"the iterate X must be an \(n, live\)"):
        _batch_method(lambda b: b.live(X=np.zeros(p.n)), lambda s, R: s.X)(
            p, p.tau([0.1]), max_iter=5, tol=0)
