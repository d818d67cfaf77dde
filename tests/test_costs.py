"""The costs the summary and the profiles count: products, iterations, seconds, by hand."""

from __future__ import annotations

import math

import pandas as pd
import pytest

from benchharness.costs import COSTS, check_cost, cost_to_eps, penalized_cost
from benchharness.errors import InvalidParameter
from benchharness.profiles import performance_ratios
from benchharness.tables import summary_table


def _rows(make_row):
    # two algorithms on one problem (same alpha): a reaches 1e-2 in 10 iterations at 5
    # products each, b in 40 iterations at 1 product each (a coordinate-descent-like count)
    a = make_row(cell_id="a", algorithm="fista", own_truth="x_lasso", iterations=100,
                 products=500, seconds_per_iter=1e-3, **{"iters_own_1e-02": 10.0,
                                                          "products_own_1e-02": 50.0})
    b = make_row(cell_id="b", algorithm="sklearn_lasso", own_truth="x_lasso", iterations=100,
                 products=100, seconds_per_iter=1e-4, **{"iters_own_1e-02": 40.0,
                                                          "products_own_1e-02": 40.0})
    return pd.DataFrame([a, b])


def test_cost_to_eps_by_hand(make_row):
    df = _rows(make_row)
    assert cost_to_eps(df, "products", 1e-2).tolist() == [50.0, 40.0]
    assert cost_to_eps(df, "iterations", 1e-2).tolist() == [10.0, 40.0]
    assert cost_to_eps(df, "seconds", 1e-2).tolist() == pytest.approx([1e-2, 4e-3])


def test_the_cost_decides_who_is_best(make_row):
    df = _rows(make_row)
    by_iterations = performance_ratios(df, 1e-2, cost="iterations")
    by_products = performance_ratios(df, 1e-2, cost="products")
    assert by_iterations.iloc[0].tolist() == [1.0, 4.0]        # fista, sklearn_lasso
    assert by_products.iloc[0].tolist() == pytest.approx([1.25, 1.0])


def test_unsolved_products_count_at_max_iter(make_row):
    df = pd.DataFrame([make_row(iterations=100, products=300, max_iter=1000, solved=False),
                       make_row(cell_id="c1", iterations=100, products=300, solved=True)])
    assert penalized_cost(df, "products").tolist() == [3000.0, 300.0]


def test_summary_column_follows_the_cost(make_row):
    df = _rows(make_row)
    products = summary_table(df, cost="products").data
    assert "products (sgm)" in products and "seconds (sgm)" in products
    assert "iterations (sgm)" not in products
    assert products.loc["fista", "products (sgm)"] == pytest.approx(500.0)
    assert list(summary_table(df, cost="seconds").data.filter(like="sgm").columns) == [
        "seconds (sgm)"]


def test_products_missing_in_old_runs_are_left_out(make_row):
    df = pd.DataFrame([make_row(products=pd.NA)])
    assert math.isnan(penalized_cost(df, "products").iloc[0])
    assert math.isnan(summary_table(df, cost="products").data["products (sgm)"].iloc[0])


def test_unknown_cost():
    assert set(COSTS) == {"products", "iterations", "seconds"}
    with pytest.raises(InvalidParameter, match="unknown cost"):
        check_cost("flops")
