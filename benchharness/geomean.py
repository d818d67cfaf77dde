"""The shifted geometric mean of costs, and the costs of unsolved cells.

How the summary and the tuned-settings tables average iterations and seconds over cells
(qpbenchmark's ``shgeom``): a few large or a few tiny values do not rule the mean, and a
method may not look fast by stopping early on a problem it did not solve.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np
import pandas as pd

from .errors import InvalidParameter

__all__ = ["ITERATIONS_SHIFT", "SECONDS_SHIFT", "shifted_geometric_mean",
           "penalized_iterations", "penalized_seconds"]

#: Shift of the shifted geometric mean of iteration counts (in iterations).
ITERATIONS_SHIFT = 10.0
#: Shift of the shifted geometric mean of seconds: one millisecond, about the cost of
#: the cheapest cells; differences below it are mostly timer noise.
SECONDS_SHIFT = 1e-3


def shifted_geometric_mean(values: Iterable[float], shift: float) -> float:
    """``exp(mean(log(v + shift))) - shift`` of non-negative ``values``.

    The shifted geometric mean of benchmarks for optimization software (qpbenchmark's
    ``shgeom``): unlike the arithmetic mean it is not ruled by a few large values, and
    unlike the geometric mean not by a few tiny ones. Negative or NaN values are refused
    (they are not costs); the shift must be positive. NaN for no values.
    """
    if not (isinstance(shift, (int, float)) and math.isfinite(shift) and shift > 0):
        raise InvalidParameter(f"the shift of a shifted geometric mean must be > 0, got {shift!r}")
    v = np.asarray(list(values), dtype=float)
    if np.isnan(v).any():
        raise InvalidParameter(
            f"cannot compute a shifted geometric mean of NaN ({int(np.isnan(v).sum())} values)"
        )
    if (v < 0).any():
        raise InvalidParameter(
            f"cannot compute a shifted geometric mean of negative values: {v[v < 0].tolist()}"
        )
    if v.size == 0:
        return math.nan
    return float(np.exp(np.mean(np.log(v + shift))) - shift)


def penalized_iterations(df: pd.DataFrame) -> pd.Series:
    """Iterations per cell, with unsolved cells counted at ``max_iter``.

    As qpbenchmark counts an unsolved problem at the time limit: a method may not look
    fast by stopping early on a problem it did not solve.
    """
    solved = df["solved"].astype(bool)
    return df["iterations"].astype(float).where(solved, df["max_iter"].astype(float))


def penalized_seconds(df: pd.DataFrame) -> pd.Series:
    """``seconds_algorithm`` per cell; an unsolved cell counts at ``max_iter`` iterations.

    Unsolved: ``seconds_algorithm * max_iter / max(iterations, 1)``, the time ``max_iter``
    iterations take at the cell's measured rate.
    """
    solved = df["solved"].astype(bool)
    sec = df["seconds_algorithm"].astype(float)
    rate = sec / df["iterations"].astype(float).clip(lower=1.0)
    return sec.where(solved, rate * df["max_iter"].astype(float))

