"""The claims table: a method that says converged while far from its truth is named."""

from __future__ import annotations

import math

import pandas as pd

from benchharness.claims import claims_table, false_claims


def test_false_claims_are_counted_and_named(make_row):
    rows = [
        make_row(cell_id="a", algorithm="spgl1_bp", instance="array_imaging[x]",
                 family="array_imaging", status="converged", solved=False, err_own=1.0),
        make_row(cell_id="b", algorithm="spgl1_bp", instance="array_imaging[x]",
                 family="array_imaging", status="converged", solved=True, err_own=1e-9,
                 settings="opt_tol=1e-12"),
        make_row(cell_id="c", algorithm="gelma", family="array_imaging",
                 instance="array_imaging[x]", status="max_iter", solved=False, err_own=0.5),
        make_row(cell_id="d", algorithm="sklearn_lasso", family="array_imaging",
                 instance="array_imaging[x]", status="unsupported", solved=False,
                 err_own=math.nan),
    ]
    df = pd.DataFrame(rows)
    assert list(false_claims(df)["cell_id"]) == ["a"]  # max_iter is no claim
    t = claims_table(df)
    assert t is not None
    spgl1 = t.data.loc[("array_imaging", "spgl1_bp", "defaults")]
    assert (spgl1["claims converged"], spgl1["reached own truth"]) == (1.0, 0.0)
    assert (spgl1["false claims"], spgl1["worst false claim"]) == (1.0, 1.0)
    tight = t.data.loc[("array_imaging", "spgl1_bp", "opt_tol=1e-12")]
    assert tight["false claims"] == 0 and tight["reached own truth"] == 1.0
    gelma = t.data.loc[("array_imaging", "gelma", "defaults")]
    assert gelma["claims converged"] == 0 and gelma["false claims"] == 0
    skl = t.data.loc[("array_imaging", "sklearn_lasso", "defaults")]
    assert skl["not run"] == 1 and math.isnan(skl["claims converged"])
    assert "spgl1_bp on array_imaging[x] (defaults, α=2): claims converged, error 1" in t.note
    assert "gelma on" not in t.note


def test_no_cells_no_table():
    assert claims_table(pd.DataFrame()) is None
