"""The shifted geometric mean and the costs of unsolved cells, against hand-computed values."""

from __future__ import annotations

import math

import pandas as pd
import pytest

from benchharness import geomean
from benchharness.errors import InvalidParameter

NAN = math.nan


def test_shifted_geometric_mean_refuses_negative_and_states_shift():
    assert geomean.shifted_geometric_mean([10, 70], 10) == pytest.approx(30.0)  # sqrt(20*80)-10
    assert geomean.shifted_geometric_mean([5.0], 1.0) == pytest.approx(5.0)
    assert math.isnan(geomean.shifted_geometric_mean([], 10))
    with pytest.raises(InvalidParameter, match="negative values"):
        geomean.shifted_geometric_mean([1.0, -2.0], 10)
    with pytest.raises(InvalidParameter, match="NaN"):
        geomean.shifted_geometric_mean([1.0, NAN], 10)
    with pytest.raises(InvalidParameter, match="shift"):
        geomean.shifted_geometric_mean([1.0], 0.0)
    assert (geomean.ITERATIONS_SHIFT, geomean.SECONDS_SHIFT) == (10.0, 1e-3)


def test_unsolved_cells_cost_max_iter_iterations_at_their_measured_rate():
    df = pd.DataFrame({"solved": [True, False], "iterations": [40, 100],
                       "max_iter": [1000, 1000], "seconds_algorithm": [0.4, 0.5]})
    assert geomean.penalized_iterations(df).tolist() == [40.0, 1000.0]
    # unsolved: 0.5 s for 100 iterations, so 5 s for 1000
    assert geomean.penalized_seconds(df).tolist() == pytest.approx([0.4, 5.0])
