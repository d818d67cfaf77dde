"""References: x_bpdn, one per sigma, measured against every column of a batch."""

from __future__ import annotations

import numpy as np
import pytest

import benchharness as bh
from benchharness.algorithms.references import References, bpdn_reference
from benchharness.errors import InvalidParameter


@pytest.fixture(scope="module")
def problem():
    return bh.instances.make("gaussian", seed=0, m=20, n=60, k=2, beta=0.05)


def test_each_sigma_is_a_history_column_of_every_tau(problem):
    rng = np.random.default_rng(0)
    v1, v2 = rng.standard_normal(problem.n), np.zeros(problem.n)
    traces = bh.solve(problem, "ista", alpha=[0.1, 0.3], max_iter=50,
                      references={"x_bpdn": {0.5: v1, 2.0: v2}})
    for t in traces:
        last = t.history.iloc[-1]
        assert list(t.history.columns[-2:]) == ["err_x_bpdn@0.5", "err_x_bpdn@2.0"]
        assert last["err_x_bpdn@0.5"] == pytest.approx(
            np.linalg.norm(t.x - v1) / np.linalg.norm(v1), rel=1e-12)
        # a zero reference measures the absolute norm, as x_lasso at alpha >= 1
        assert last["err_x_bpdn@2.0"] == pytest.approx(np.linalg.norm(t.x), rel=1e-12)
        assert set(t.first_reached) >= {"x_bpdn@0.5", "x_bpdn@2.0"}
    assert traces[0].history["err_x_bpdn@0.5"].iloc[-1] != traces[1].history[
        "err_x_bpdn@0.5"].iloc[-1]


def test_names_and_what_coerce_accepts(problem):
    assert bpdn_reference(None) == "x_bpdn" and bpdn_reference(1) == "x_bpdn@1.0"
    v = np.ones(problem.n)
    one = References.coerce({"x_bpdn": v}, problem, 1)
    assert one.given()[-1] == "x_bpdn" and one.x_bpdn[0][0] is None
    failed = bh.truth.Truth(kind="bpdn", x=None, objective=np.inf, status="solver_failed")
    assert References.coerce({"x_bpdn": {1.0: failed}}, problem, 1).x_bpdn == ()
    again = References.coerce(References.coerce({"x_bpdn": {1.0: v}}, problem, 1), problem, 1)
    assert again.given()[-1] == "x_bpdn@1.0"


@pytest.mark.parametrize("value, match", [
    ({1.0: np.ones(3)}, r"x_bpdn at sigma 1.0 has shape \(3,\), expected \(60,\)"),
    ({"one": np.ones(60)}, "keyed by sigma, a finite number; got 'one'"),
    ({np.nan: np.ones(60)}, "keyed by sigma"),
    (((1.0, np.ones(60)), (1, np.ones(60))), "gives sigma 1 twice"),
])
def test_bad_bpdn_references_are_one_line(problem, value, match):
    with pytest.raises(InvalidParameter, match=match):
        References.coerce({"x_bpdn": value}, problem, 1)
