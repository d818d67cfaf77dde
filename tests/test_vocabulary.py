"""The vocabulary's values are the strings the results table and the docs have always used."""

from __future__ import annotations

import re
from pathlib import Path

import pandas as pd
import pytest

import benchharness as bh
from benchharness.algorithms.trace import TRACE_STATUSES
from benchharness.schema import CATEGORY_DOMAINS, RESULT_COLUMNS
from benchharness.store import RunFolder
from benchharness.truth.result import TRUTH_STATUSES
from benchharness.vocabulary import (
    FAILING_STATUSES,
    NOT_COMPUTED,
    CellStatus,
    Objective,
    RunStatus,
    TraceStatus,
    TruthStatus,
)

DOC = Path(__file__).resolve().parent.parent / "docs" / "results.md"


def _documented_values(column: str) -> set[str]:
    """The backticked words of ``column``'s definition in docs/results.md."""
    line = next(ln for ln in DOC.read_text(encoding="utf-8").splitlines()
                if ln.startswith(f"| `{column}` |"))
    definition = line.split("|")[4]
    return set(re.findall(r"`([a-z_]+)`", definition))


def test_the_statuses_are_todays_strings():
    assert tuple(TraceStatus) == TRACE_STATUSES
    assert tuple(TruthStatus) == TRUTH_STATUSES
    assert set(TraceStatus) < set(CellStatus)
    assert CellStatus.TIMEOUT == "timeout" and NOT_COMPUTED == "not_computed"


def test_the_documented_status_values_are_the_schema_domains():
    for column in ("status", "bp_status"):
        documented = _documented_values(column)
        domain = set(CATEGORY_DOMAINS[column])
        assert domain <= documented  # every value is documented ...
        assert documented - domain <= set(RESULT_COLUMNS)  # ... and nothing else but columns


def test_every_domain_is_of_a_category_column():
    for column in CATEGORY_DOMAINS:
        assert RESULT_COLUMNS[column] == "category"


def test_objective_accepts_the_recorders_old_word_for_basis_pursuit():
    assert Objective("l1") is Objective.BP
    assert Objective("bp") is Objective.BP
    assert Objective("lasso") is Objective.LASSO
    with pytest.raises(ValueError, match="'l2'"):
        Objective("l2")


def test_failing_statuses_are_cell_statuses():
    assert {str(s) for s in FAILING_STATUSES} == {"failed", "timeout", "diverged"}
    assert pd.Series(["converged", "timeout"]).isin(FAILING_STATUSES).tolist() == [False, True]


def test_an_enum_value_is_stored_and_loaded_as_its_plain_string(tmp_path, make_row):
    run = RunFolder(tmp_path / "run")
    history = pd.DataFrame({"iteration": [1], "err_x_true": [0.5], "err_x_bp": [0.5],
                            "err_x_lasso": [float("nan")], "err_own": [0.5],
                            "residual": [0.2], "objective": [3.0], "support_size": [4]})
    run.write_cell(make_row(status=CellStatus.MAX_ITER, bp_status=TruthStatus.CERTIFIED),
                   history)
    run.finalize()
    run.write_manifest({"status": "complete"})
    df = bh.load(run.path)
    assert df["status"].tolist() == ["max_iter"]
    assert type(df["status"].iloc[0]) is str
    assert df["bp_status"].iloc[0] == TruthStatus.CERTIFIED


def test_run_statuses_are_the_manifests(tmp_path, make_row):
    run = RunFolder(tmp_path / "run")
    run.write_manifest({"status": RunStatus.RUNNING})
    assert run.read_manifest()["status"] == "running" and not run.is_complete()
    run.write_cell(make_row())
    run.finalize()
    run.write_manifest({"status": RunStatus.COMPLETE})
    assert run.is_complete()
    assert bh.load(run.path).attrs["status"] == "complete"
    assert type(bh.load(run.path).attrs["status"]) is str
