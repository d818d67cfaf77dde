"""What a method's work is counted in: products of A and A*, iterations, or seconds.

Iterations are not comparable across methods (a line search or a restart does more
products in one, a coordinate-descent epoch is one pass over the columns), products are
(``docs/peers.md``, ``Trace.products``); seconds depend on the machine. The report's
summary and its performance profiles take one of :data:`COSTS` (``--cost``, default
:data:`DEFAULT_COST`): per cell its total (an unsolved cell counted at ``max_iter``
iterations' worth, as qpbenchmark counts one at the time limit) and its cost to reach ε
of the own truth.
"""

from __future__ import annotations

import pandas as pd

from .errors import InvalidParameter
from .geomean import ITERATIONS_SHIFT, SECONDS_SHIFT, penalized_iterations, penalized_seconds
from .schema import iters_own_col, products_own_col

__all__ = ["COSTS", "DEFAULT_COST", "PRODUCTS_SHIFT", "COST_SHIFTS", "COST_UNITS",
           "check_cost", "cost_to_eps", "penalized_cost", "penalized_products"]

COSTS: tuple[str, ...] = ("products", "iterations", "seconds")
#: The command line's default (``report --cost``, and the report ``run`` writes). The
#: library's table and profile functions take ``cost`` too, ``"iterations"`` when not
#: given (what they counted before products existed).
DEFAULT_COST = "products"

#: Shift of the shifted geometric mean of products: ITERATIONS_SHIFT iterations of a
#: method doing the usual two products each.
PRODUCTS_SHIFT = 2 * ITERATIONS_SHIFT
COST_SHIFTS = {"products": PRODUCTS_SHIFT, "iterations": ITERATIONS_SHIFT,
               "seconds": SECONDS_SHIFT}
#: How a table's cells format each cost (``tables.format_value`` kinds).
COST_UNITS = {"products": "iterations", "iterations": "iterations", "seconds": "seconds"}


def check_cost(cost: str) -> str:
    if cost not in COSTS:
        raise InvalidParameter(f"unknown cost {cost!r}; one of {', '.join(COSTS)}")
    return cost


def penalized_products(df: pd.DataFrame) -> pd.Series:
    """``products`` per cell; an unsolved cell counts at ``max_iter`` iterations at its
    products per iteration. NaN where products were not counted (older runs)."""
    solved = df["solved"].astype(bool)
    products = pd.to_numeric(df["products"], errors="coerce").astype(float)
    rate = products / df["iterations"].astype(float).clip(lower=1.0)
    return products.where(solved, rate * df["max_iter"].astype(float))


def penalized_cost(df: pd.DataFrame, cost: str) -> pd.Series:
    """Each cell's total cost, unsolved cells penalized (NaN: not measured)."""
    check_cost(cost)
    if cost == "products":
        return penalized_products(df)
    if cost == "iterations":
        return penalized_iterations(df)
    return penalized_seconds(df)


def cost_to_eps(df: pd.DataFrame, cost: str, eps: float) -> pd.Series:
    """Each cell's cost to reach ``eps`` of its own truth (NaN: not reached).

    products: ``products_own_<eps>``; iterations: ``iters_own_<eps>``; seconds:
    ``iters_own_<eps> * seconds_per_iter``.
    """
    check_cost(cost)
    if cost == "products":
        return pd.to_numeric(df[products_own_col(eps)], errors="coerce").astype(float)
    iters = df[iters_own_col(eps)].astype(float)
    if cost == "iterations":
        return iters
    return iters * df["seconds_per_iter"].astype(float)
