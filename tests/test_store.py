
import numpy as np
import pandas as pd
import pytest

import benchharness as bh
from benchharness.errors import InvalidRun
from benchharness.schema import HISTORY_TABLE_COLUMNS, RESULT_COLUMNS
from benchharness.store import PartialRunWarning, RunFolder


def _history(n=5):
    k = np.arange(1, n + 1)
    return pd.DataFrame({"iteration": k, "err_x_true": 1.0 / k, "err_x_bp": 1.0 / k,
                         "err_x_lasso": np.nan, "err_own": 1.0 / k, "residual": 0.1 / k,
                         "objective": 2.0 + 1.0 / k, "support_size": np.full(n, 3)})


def _folder(tmp_path, make_row, n=3, finalize=True):
    run = RunFolder(tmp_path / "run-a")
    run.write_manifest({"status": "running", "case": "hand"})
    for i in range(n):
        run.write_cell(make_row(cell_id=f"c{i}", run="run-a", seed=n - i), _history(4 + i))
    if finalize:
        run.finalize()
        run.write_manifest({"status": "complete", "case": "hand"})
    return run


def test_load_has_exactly_the_schema_and_sorted_rows(tmp_path, make_row):
    run = _folder(tmp_path, make_row)
    df = bh.load(run.path)
    assert list(df.columns) == list(RESULT_COLUMNS)
    for name, dtype in RESULT_COLUMNS.items():
        assert str(df[name].dtype) == dtype, name
    assert list(df["seed"]) == [1, 2, 3]  # sorted by key, not by write order
    hist = bh.load_history(run.path)
    assert list(hist.columns) == list(HISTORY_TABLE_COLUMNS)
    assert len(hist) == 4 + 5 + 6


def test_loaded_frame_round_trips_through_parquet(tmp_path, make_row):
    df = bh.load(_folder(tmp_path, make_row).path)
    f = tmp_path / "again.parquet"
    df.to_parquet(f)
    pd.testing.assert_frame_equal(pd.read_parquet(f), df)


def test_several_runs_concatenate_with_run_column(tmp_path, make_row):
    a = _folder(tmp_path / "a", make_row)
    b = _folder(tmp_path / "b", make_row, n=2)
    df = bh.load([a.path, b.path])
    assert len(df) == 5
    assert str(df["run"].dtype) == "category"
    assert len(bh.load_history([a.path, b.path])) == 15 + 9


def test_partial_run_loads_finished_cells(tmp_path, make_row):
    run = _folder(tmp_path, make_row, finalize=False)
    (run.cells_dir / ".c9.json.123.tmp").write_text('{"cell_id": "c9", "trunc')  # killed mid-write
    with pytest.warns(PartialRunWarning):
        assert sorted(bh.load(run.path)["cell_id"]) == ["c0", "c1", "c2"]
    assert set(run.finished_rows()) == {"c0", "c1", "c2"}


def test_loading_an_unfinished_run_warns_and_says_so_in_attrs(tmp_path, make_row):
    """Issue 15.10: partial rows are never returned silently."""
    run = _folder(tmp_path, make_row, finalize=False)
    run.write_manifest({"status": "interrupted", "case": "hand", "cells": 5})
    with pytest.warns(PartialRunWarning, match=r"the run is interrupted, not complete: 3 of 5 "
                                                r"cells finished.* run --resume "):
        df = bh.load(run.path)
    assert df.attrs["status"] == "interrupted"
    complete = _folder(tmp_path / "b", make_row)
    assert bh.load(complete.path).attrs["status"] == "complete"
    with pytest.warns(PartialRunWarning):
        both = bh.load([complete.path, run.path])
    assert both.attrs["status"] == {str(complete.path): "complete", str(run.path): "interrupted"}


@pytest.mark.parametrize("make", [lambda p: None, lambda p: p.mkdir()], ids=["absent", "empty"])
def test_load_and_load_history_word_a_missing_folder_alike(tmp_path, make):
    path = tmp_path / "nope"
    make(path)
    messages = []
    for loader in (bh.load, bh.load_history):
        with pytest.raises(InvalidRun) as exc:
            loader(path)
        messages.append(str(exc.value))
    assert messages[0] == messages[1]


def test_not_a_run_folder(tmp_path):
    with pytest.raises(InvalidRun, match="no such run folder"):
        bh.load(tmp_path / "nope")
    (tmp_path / "empty").mkdir()
    with pytest.raises(InvalidRun, match="not a run folder"):
        bh.load(tmp_path / "empty")


def test_results_missing_columns_is_invalid(tmp_path, make_row):
    run = _folder(tmp_path, make_row)
    df = pd.read_parquet(run.path / "results.parquet").drop(columns=["err_own"])
    df.to_parquet(run.path / "results.parquet")
    with pytest.raises(InvalidRun, match="missing columns err_own"):
        bh.load(run.path)


def test_manifest_keeps_the_text_of_values_json_cannot_encode(tmp_path):
    from pathlib import PurePosixPath

    run = RunFolder(tmp_path / "run")
    run.write_manifest({"where": PurePosixPath("a/b"), "n": np.int64(3), "v": np.arange(2)})
    assert run.read_manifest() == {"where": "a/b", "n": 3, "v": [0, 1]}


def test_a_status_outside_the_vocabulary_is_refused(tmp_path, make_row):
    run = _folder(tmp_path, make_row)
    df = pd.read_parquet(run.path / "results.parquet")
    df["status"] = df["status"].astype(str).replace("converged", "done")
    df.to_parquet(run.path / "results.parquet")
    with pytest.raises(InvalidRun, match="column status holds 'done', not one of converged"):
        bh.load(run.path)
