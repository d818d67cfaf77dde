"""The gate's thresholds: defaults, a case's ``[compare]`` table, overrides, bad values."""

import math

import pytest

from benchharness.compare import (
    Thresholds,
    thresholds_from_case,
)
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
