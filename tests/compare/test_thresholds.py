"""The gate's thresholds: defaults, a case's ``[compare]`` table, overrides, bad values."""

import math

import pytest

from benchharness.compare import (
    Thresholds,
    thresholds_from_case,
)
from benchharness.compare.thresholds import check_threshold
from benchharness.errors import InvalidCase, InvalidParameter


def test_case_table_sets_thresholds_and_overrides_win():
    t = thresholds_from_case({"err_factor": 1000, "iter_slack": 0, "gate_time": 2})
    assert (t.err_factor, t.iter_slack, t.gate_time, t.iter_share) == (1000.0, 0, 2.0, 0.1)
    t2 = t.with_overrides({"err_factor": 10.0, "iter_share": None})
    assert (t2.err_factor, t2.iter_slack, t2.iter_share) == (10.0, 0, 0.1)


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ({"err_fator": 3}, "unknown compare threshold 'err_fator'; known: err_factor"),
        ({"err_factor": 0.5}, "err_factor must be a number >= 1, got 0.5"),
        ({"err_factor": "10"}, "err_factor must be a number >= 1, got '10'"),
        ({"iter_slack": 1.5}, "iter_slack must be a whole number >= 0"),
        ({"gate_time": True}, "gate_time must be a ratio >= 1, got True"),
        ({"err_floor": math.nan}, "err_floor must be a number >= 0"),
        ({"iter_share": -0.1}, "iter_share must be a number >= 0"),
    ],
)
def test_bad_compare_table_says_what_is_wrong(table, message):
    with pytest.raises(InvalidCase) as info:
        thresholds_from_case(table, source="case smoke")
    assert str(info.value).startswith("case smoke: [compare]: ")
    assert message in str(info.value)


def test_thresholds_check_their_values():
    with pytest.raises(InvalidParameter, match="time_floor"):
        Thresholds(time_floor=-1.0)


def test_an_unknown_threshold_is_answered_with_every_known_name():
    with pytest.raises(InvalidParameter) as info:
        check_threshold("err_fator", 3)
    assert str(info.value) == ("unknown compare threshold 'err_fator'; known: err_factor, "
                               "err_floor, iter_share, iter_slack, gate_time, time_floor")


@pytest.mark.parametrize(("key", "value", "kind"), [
    ("iter_slack", 3.0, int), ("iter_slack", 3, int),
    ("err_factor", 3, float), ("gate_time", 2, float), ("time_floor", 0, float),
])
def test_iteration_slack_is_a_whole_number_and_every_other_threshold_a_float(key, value, kind):
    checked = check_threshold(key, value)
    assert type(checked) is kind and checked == value


def test_gate_time_may_be_unset_but_not_below_one():
    assert Thresholds().gate_time is None and Thresholds().time_limit(5.0) is None
    with pytest.raises(InvalidParameter, match="gate_time must be a ratio >= 1, got 0.5"):
        Thresholds(gate_time=0.5)


def test_a_compare_entry_that_is_not_a_table_is_named_with_its_source():
    with pytest.raises(InvalidCase) as info:
        thresholds_from_case([("err_factor", 3)])
    assert str(info.value) == "case: [compare] must be a table, got [('err_factor', 3)]"
    with pytest.raises(InvalidCase, match=r"^case: \[compare\]: compare threshold err_factor"):
        thresholds_from_case({"err_factor": 0.5})
