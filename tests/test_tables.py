"""The tuned view: a method's defaults against its best setting, on hand-made rows."""

from __future__ import annotations

import pandas as pd
import pytest

from benchharness.geomean import ITERATIONS_SHIFT, shifted_geometric_mean
from benchharness.tables import tuned_table


def _rows(settings, iterations, solved, alphas=(2.0, 20.0), family="gaussian"):
    return [dict(family=family, algorithm="gelma", settings=settings, instance="g",
                 seed=0, beta=0.0, alpha=a, iterations=i, max_iter=1000, solved=s)
            for a, i, s in zip(alphas, iterations, solved, strict=True)]


def test_default_against_the_best_setting_over_common_problems():
    df = pd.DataFrame(
        _rows("", [300, 500], [True, True])
        + _rows("dt=0.9", [100, 200], [True, True])
        + _rows("dt=0.25", [50, 2000], [True, False])  # unsolved: counted at max_iter
        + _rows("dt=0.5", [10], [True], alphas=(200.0,)))  # no common problem: ignored
    t = tuned_table(df)
    data = t.data.reset_index()
    assert data[["role", "settings"]].values.tolist() == [["default", "defaults"],
                                                          ["tuned", "dt=0.9"]]
    default = shifted_geometric_mean([300, 500], ITERATIONS_SHIFT)
    tuned = shifted_geometric_mean([100, 200], ITERATIONS_SHIFT)
    assert data["iterations (sgm)"].tolist() == pytest.approx([default, tuned])
    assert data["default / tuned"].tolist() == pytest.approx([default / tuned, 1.0])
    assert "default / tuned" in t.display().columns


def test_no_table_when_no_method_ran_two_settings():
    assert tuned_table(pd.DataFrame(_rows("", [300, 500], [True, True]))) is None
    df = pd.DataFrame(_rows("dt=0.9", [100, 200], [True, True]) + _rows("", [1, 1], [True, True],
                                                                        family="bernoulli"))
    assert tuned_table(df) is None


def test_a_setting_run_on_other_problems_is_left_out_not_the_whole_method():
    """Before, one such setting emptied the intersection and the method had no table."""
    from benchharness.tables import _common_problems

    a, b, c = {(1,), (2,)}, {(2,), (3,)}, {(4,)}
    assert _common_problems({"defaults": a, "x": b, "y": c}) == ({(2,)}, ["defaults", "x"])
    # without defaults the setting with most problems leads
    assert _common_problems({"x": b | {(5,)}, "y": c, "z": b}) == (b, ["x", "z"])
    df = pd.DataFrame(_rows("dt=0.9", [100, 200], [True, True])
                      + _rows("dt=0.5", [10], [True], alphas=(200.0,)))
    assert tuned_table(df) is None  # one setting left: nothing to compare
