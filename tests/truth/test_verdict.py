"""truth.verdict: each rule of the verdict on both sides of its line, with outcomes and
certificates made by hand (the rules, not the solvers, are under test)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from benchharness.truth.lasso_certificate import LassoCertificate
from benchharness.truth.result import TruthStatus
from benchharness.truth.settings import TruthSettings
from benchharness.truth.solvers import SolveOutcome
from benchharness.truth.verdict import decide, distance

SETTINGS = TruthSettings(agree_rtol=1e-6)
SCALE = 1024.0  # a power of two: the distances below are exact in floating point
X = np.array([1.0, 0.0])


def _cert(passed=True, unique=True):
    return LassoCertificate(kkt_residual=0.0 if passed else 1.0, duality_gap=0.0,
                            off_support_max=0.5, passed=passed, unique=unique, tol=1e-6,
                            support=np.array([0]))


def _outcome(status="optimal", solver="clarabel"):
    return SolveOutcome(solver=solver, version="1", status=status, seconds=0.5)


def _decide(*, x_primary=X, x_second=X, x_refined=X, certificate=None, primary="optimal",
            second="optimal"):
    return decide("lasso", primary=_outcome(primary), second=_outcome(second, "osqp"),
                  x_primary=x_primary, x_second=x_second, x_refined=x_refined,
                  certificate=_cert() if certificate is None else certificate,
                  objective=lambda x: float(np.abs(x).sum()), settings=SETTINGS, scale=SCALE,
                  tau=0.5)


def _at(d):
    """A point at distance exactly d from X (with the scale as the denominator)."""
    return np.array([1.0, d * SCALE])


def test_distance_by_hand():
    assert distance(np.array([3.0, 0.0]), np.array([0.0, 4.0]), 1.0) == 1.25  # 5 / max(3, 4, 1)
    assert distance(np.array([3.0, 0.0]), np.array([0.0, 4.0]), 10.0) == 0.5  # the floor
    assert distance(np.array([0.0, 4.0]), np.array([3.0, 0.0]), 1.0) == 1.25  # either x sets it
    assert distance(X, _at(1e-6), SCALE) == 1e-6
    assert distance(np.zeros(2), np.zeros(2), 0.0) == 0.0  # no division by zero


@pytest.mark.parametrize(("status", "expected"), [
    ("timeout", TruthStatus.TIMEOUT), ("infeasible", TruthStatus.INFEASIBLE),
    ("failed", TruthStatus.SOLVER_FAILED), ("inaccurate", TruthStatus.SOLVER_FAILED),
])
def test_rule_1_a_primary_without_a_point_decides_after_its_own_status(status, expected):
    t = _decide(x_primary=None, certificate=None, primary=status)
    assert t.status == expected and t.x is None and t.objective == math.inf


def test_rule_2_the_second_solver_at_the_tolerance_agrees_and_one_ulp_beyond_disagrees():
    at = _decide(x_second=_at(SETTINGS.agree_rtol))
    assert at.status == TruthStatus.CERTIFIED
    assert at.info["second_to_truth"] == SETTINGS.agree_rtol
    beyond = _decide(x_second=_at(math.nextafter(SETTINGS.agree_rtol, 1.0)))
    assert beyond.status == TruthStatus.DISAGREEMENT
    assert "osqp is" in beyond.message


def test_rule_2_compares_the_second_solver_with_the_truth_not_with_the_primary():
    """The primary's raw x is far from both; the refined (certified) x is the truth."""
    raw = _at(1e-3)
    t = _decide(x_primary=raw, x_refined=X, x_second=X)
    assert t.status == TruthStatus.CERTIFIED and np.array_equal(t.x, X)
    assert t.solver_distance == pytest.approx(1e-3) and t.info["primary_to_truth"] > 0
    # when the certificate failed the truth is the primary's x, and then the second disagrees
    t = _decide(x_primary=raw, x_refined=X, x_second=X, certificate=_cert(passed=False))
    assert t.status == TruthStatus.DISAGREEMENT and np.array_equal(t.x, raw)


def test_rule_2_comes_before_rule_3():
    t = _decide(x_second=_at(1e-3), certificate=_cert(passed=False))
    assert t.status == TruthStatus.DISAGREEMENT


@pytest.mark.parametrize(("passed", "unique"), [(True, False), (False, False)])
def test_rule_3_an_uncertified_point_is_solved_unverified(passed, unique):
    t = _decide(certificate=_cert(passed=passed, unique=unique))
    assert t.status == TruthStatus.SOLVED_UNVERIFIED


@pytest.mark.parametrize("second", ["failed", "timeout"])
def test_rule_4_one_opinion_however_certified_is_solved_unverified(second):
    t = _decide(x_second=None, second=second)
    assert t.status == TruthStatus.SOLVED_UNVERIFIED
    assert "gave no answer" in t.message and math.isnan(t.solver_distance)


def test_rule_5_certified_and_confirmed():
    t = _decide()
    assert t.status == TruthStatus.CERTIFIED
    assert t.objective == 1.0 and t.tau == 0.5
    assert t.info["primary_status"] == "optimal" and t.info["second_status"] == "optimal"
    assert t.certificate["kkt_residual"] == 0.0


def test_a_failure_records_both_solvers_and_its_reason():
    primary = SolveOutcome(solver="cvxpy-clarabel", version="0.11", status="timeout", seconds=2.5,
                           message="time limit 1 s")
    second = SolveOutcome(solver="lars", version="1.9", status="optimal", seconds=0.25)
    t = decide("bp", primary=primary, second=second, x_primary=None, x_second=np.zeros(2),
               x_refined=X, certificate=None, objective=lambda x: 0.0, settings=SETTINGS,
               scale=SCALE, tau=None, info={"rank": 2})
    assert (t.kind, t.status, t.tau, t.x, t.objective) == ("bp", TruthStatus.TIMEOUT, None,
                                                           None, math.inf)
    assert (t.solver, t.solver_version, t.seconds) == ("cvxpy-clarabel", "0.11", 2.5)
    assert (t.second_solver, t.second_solver_version, t.second_seconds) == ("lars", "1.9", 0.25)
    assert t.message == "time limit 1 s"
    assert t.info == {"rank": 2, "primary_status": "timeout", "second_status": "optimal"}
    # without a message of its own the primary's name and status say what happened
    quiet = SolveOutcome(solver="cvxpy-clarabel", version="0.11", status="failed")
    t = decide("lasso", primary=quiet, second=second, x_primary=None, x_second=None,
               x_refined=X, certificate=None, objective=lambda x: 0.0, settings=SETTINGS,
               scale=SCALE, tau=0.25)
    assert t.message == "cvxpy-clarabel: failed" and t.tau == 0.25 and t.kind == "lasso"


def test_a_failure_without_outcomes_has_empty_names_and_no_times():
    from benchharness.truth.verdict import failure

    t = failure("bp", TruthStatus.SOLVER_FAILED, "too large")
    assert (t.solver, t.solver_version, t.second_solver, t.second_solver_version) == ("",) * 4
    assert math.isnan(t.seconds) and math.isnan(t.second_seconds)
    assert t.info == {} and t.message == "too large" and t.objective == math.inf


def test_a_decided_truth_records_both_solvers():
    primary = SolveOutcome(solver="cvxpy-clarabel", version="0.11", status="optimal", seconds=2.5)
    second = SolveOutcome(solver="osqp", version="1.1", status="optimal", seconds=0.25)
    t = decide("lasso", primary=primary, second=second, x_primary=X, x_second=X, x_refined=X,
               certificate=_cert(), objective=lambda x: 3.0, settings=SETTINGS, scale=SCALE,
               tau=0.5)
    assert (t.kind, t.objective, t.solver, t.solver_version, t.seconds) == (
        "lasso", 3.0, "cvxpy-clarabel", "0.11", 2.5)
    assert (t.second_solver, t.second_solver_version, t.second_seconds) == ("osqp", "1.1", 0.25)
    assert t.solver_distance == 0.0 and t.info["second_to_truth"] == 0.0
    assert set(t.certificate) == {"kkt_residual", "duality_gap", "off_support_max",
                                  "support_size"}


@pytest.mark.parametrize("is_complex", [False, True])
def test_the_agreement_line_of_the_data_kind_on_both_sides(is_complex):
    """Complex data (and BPDN's second solver) agree to 1e-4, real data to 1e-6
    (TruthSettings.for_data): at the line certified, one ulp past it a disagreement."""
    settings = TruthSettings.for_data(is_complex=is_complex)
    line = 1e-4 if is_complex else 1e-6
    assert settings.agree_rtol == line

    def judged(d):
        return decide("lasso", primary=_outcome(), second=_outcome(solver="osqp"),
                      x_primary=X, x_second=_at(d), x_refined=X, certificate=_cert(),
                      objective=lambda x: float(np.abs(x).sum()), settings=settings,
                      scale=SCALE, tau=0.5)

    assert judged(line).status == TruthStatus.CERTIFIED
    assert judged(math.nextafter(line, 1.0)).status == TruthStatus.DISAGREEMENT
