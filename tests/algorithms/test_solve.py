"""``bh.solve``: alpha or tau, scalar or batch, references, settings, plugins."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import benchharness as bh
from benchharness.algorithms import References, Trace
from benchharness.errors import InvalidParameter, SolverError

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_scalar_alpha_gives_one_trace_with_that_alpha(gaussian):
    p = gaussian.problem
    t = bh.solve(p, "gelma", alpha=20, max_iter=300)
    assert isinstance(t, Trace)
    assert t.alpha == 20.0 and t.algorithm == "gelma"
    assert t.tau == pytest.approx(20 * p.tau_max)
    assert t.iterations <= 300 and t.status in ("converged", "max_iter")


def test_sequence_gives_a_batch_in_order(gaussian):
    p = gaussian.problem
    ts = bh.solve(p, "fista", alpha=[0.5, 0.05, 0.2], max_iter=50, tol=0)
    assert [t.alpha for t in ts] == [0.5, 0.05, 0.2]
    alone = bh.solve(p, "fista", alpha=0.05, max_iter=50, tol=0)
    np.testing.assert_allclose(ts[1].x, alone.x, rtol=0, atol=1e-12)


def test_tau_instead_of_alpha(gaussian):
    p = gaussian.problem
    t = bh.solve(p, "ista", tau=0.5 * p.tau_max, max_iter=20, tol=0)
    assert t.tau == pytest.approx(0.5 * p.tau_max)
    assert t.alpha == pytest.approx(0.5)
    assert t.iterations == 20 and t.status == "max_iter"  # tol = 0: no practical stop


@pytest.mark.parametrize("kwargs, message", [
    (dict(), "exactly one of alpha and tau"),
    (dict(alpha=1.0, tau=1.0), "exactly one of alpha and tau"),
    (dict(alpha=-1.0), "positive"),
    (dict(alpha=[]), "non-empty"),
    (dict(tau=[[1.0]]), "1-D"),
    (dict(alpha="x"), "number"),
    (dict(alpha=1.0, dtt=0.1), "no setting 'dtt'"),
    (dict(alpha=1.0, max_iter=0), "max_iter must be a positive integer"),
    (dict(alpha=1.0, tol=-1.0), "tol must be a number >= 0"),
])
def test_bad_arguments_are_refused(gaussian, kwargs, message):
    with pytest.raises(InvalidParameter, match=message):
        bh.solve(gaussian.problem, "gelma", **kwargs)


def test_references_as_dict_or_dataclass_and_x_true_from_the_problem(gaussian):
    p = gaussian.problem
    a = bh.solve(p, "gelma", alpha=2, max_iter=400, tol=0, references={"x_bp": gaussian.x_bp})
    b = bh.solve(p, "gelma", alpha=2, max_iter=400, tol=0,
                 references=References(x_bp=gaussian.x_bp))
    assert set(a.first_reached) == {"x_true", "x_bp"}
    assert a.first_reached == b.first_reached
    assert a.history["err_x_lasso"].isna().all()
    none = bh.solve(p, "gelma", alpha=2, max_iter=5, tol=0)
    assert set(none.first_reached) <= {"x_true"}
    assert none.history["err_x_bp"].isna().all()


def test_lasso_reference_accepts_truth_objects(gaussian):
    p = gaussian.problem
    truths = bh.truth.lasso(p, p.tau(np.asarray(gaussian.alphas[:2])))
    ts = bh.solve(p, "fista", alpha=list(gaussian.alphas[:2]), max_iter=2000, tol=0,
                  references={"x_lasso": truths})
    assert all(1e-6 in t.first_reached["x_lasso"] for t in ts)


@pytest.mark.parametrize("refs, message", [
    ({"x_bp": np.zeros(5)}, r"x_bp has shape \(5,\)"),
    ({"x_lasso": np.zeros((200, 3))}, r"x_lasso has shape \(200, 3\), expected \(200, 2\)"),
    ({"x_best": np.zeros(200)}, "unknown reference"),
    ([1, 2], "must be a References, a dict or None"),
])
def test_malformed_references_are_refused(gaussian, refs, message):
    with pytest.raises(InvalidParameter, match=message):
        bh.solve(gaussian.problem, "ista", alpha=[0.1, 0.2], references=refs, max_iter=2)


def test_plugin_by_reference_and_its_settings(monkeypatch, gaussian):
    monkeypatch.syspath_prepend(str(EXAMPLES))
    t = bh.solve(gaussian.problem, "fista_restart:fista_restart", alpha=0.2, max_iter=500,
                 restart="function")
    assert t.algorithm == "fista_restart" and t.info["restart"] == "function"


def test_a_plugin_returning_garbage_is_a_solver_error(monkeypatch, tmp_path, gaussian):
    (tmp_path / "garbage_plugin.py").write_text(
        "def method(problem, taus, *, max_iter=10, tol=0.0, references=None):\n"
        "    return None\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(SolverError, match="must return a list of 1 Trace"):
        bh.solve(gaussian.problem, "garbage_plugin:method", alpha=0.5)


# -- errors that say what to do (issue 15.10) --------------------------------------------------
def test_solve_on_bare_arrays_says_how_to_wrap_them(gaussian):
    with pytest.raises(InvalidParameter, match=r"^expected a benchharness.Problem, got numpy."
                                               r"ndarray; wrap the data: bh.Problem\(A, y\)$"):
        bh.solve(gaussian.problem.A, "gelma", alpha=2)


@pytest.mark.parametrize("alpha", ["2", ["2", 3], True, [1.0, False]],
                         ids=["str", "str-in-list", "bool", "bool-in-list"])
def test_alpha_must_be_numbers_as_in_a_case_file(gaussian, alpha):
    with pytest.raises(InvalidParameter, match="alpha must be a number or a sequence of numbers"):
        bh.solve(gaussian.problem, "gelma", alpha=alpha, max_iter=5)
    assert bh.solve(gaussian.problem, "gelma", alpha=np.float32(2), max_iter=5).iterations == 5
