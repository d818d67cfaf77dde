"""docs/results.md documents exactly the columns a loaded frame has, with their dtypes."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import benchharness as bh
from benchharness.schema import HISTORY_TABLE_COLUMNS, RESULT_COLUMNS
from benchharness.store import RunFolder

DOC = Path(__file__).resolve().parent.parent / "docs" / "results.md"
ROW = re.compile(r"^\|\s*`(?P<name>[^`]+)`\s*\|\s*`(?P<dtype>[^`]+)`\s*\|(?P<unit>[^|]*)\|"
                 r"(?P<definition>.+)\|\s*$")


def documented(section: str) -> dict[str, tuple[str, str, str]]:
    """name -> (dtype, unit, definition) from the table under ``## <section>``."""
    text = DOC.read_text(encoding="utf-8")
    match = re.search(rf"^## {re.escape(section)}\n(.*?)(?=^## |\Z)", text, re.S | re.M)
    assert match, f"docs/results.md has no section '## {section}'"
    out: dict[str, tuple[str, str, str]] = {}
    for line in match.group(1).splitlines():
        row = ROW.match(line)
        if row:
            name = row["name"]
            assert name not in out, f"{name} documented twice"
            out[name] = (row["dtype"], row["unit"].strip(), row["definition"].strip())
    return out


@pytest.fixture
def loaded(tmp_path, make_row):
    run = RunFolder(tmp_path / "run")
    history = pd.DataFrame({"iteration": [1, 2], "err_x_true": [0.5, 0.1],
                            "err_x_bp": [0.5, 0.1], "err_x_lasso": [np.nan, np.nan],
                            "err_own": [0.5, 0.1], "residual": [0.2, 0.01],
                            "objective": [3.0, 2.5], "support_size": [4, 5]})
    run.write_cell(make_row(cell_id="c0"), history)
    run.write_cell(make_row(cell_id="c1", has_x_true=False, true_support=None, found=None,
                            missed=None, ghosts=None, exact_support=None), history)
    run.finalize()
    run.write_manifest({"status": "complete"})
    return bh.load(run.path), bh.load_history(run.path)


@pytest.mark.parametrize(("section", "schema", "which"), [
    ("results.parquet", RESULT_COLUMNS, 0),
    ("history.parquet", HISTORY_TABLE_COLUMNS, 1),
])
def test_documented_columns_are_exactly_the_loaded_ones(loaded, section, schema, which):
    doc = documented(section)
    frame = loaded[which]
    assert list(doc) == list(frame.columns)  # every column documented, in order, no other
    for name, (dtype, unit, definition) in doc.items():
        assert str(frame[name].dtype) == dtype, f"{name}: documented {dtype}, loaded " \
                                                f"{frame[name].dtype}"
        assert unit and definition, f"{name}: unit and definition must be given"
    assert {k: v[0] for k, v in doc.items()} == schema


def test_nullable_support_columns_load_as_documented(loaded):
    results, _ = loaded
    row = results.set_index("cell_id").loc["c1"]
    assert row["missed"] is pd.NA and row["exact_support"] is pd.NA
    assert bool(results.set_index("cell_id").loc["c0", "exact_support"]) is True


def test_doc_example_runs(tmp_path, make_row, monkeypatch):
    """The pandas example of docs/results.md, on a real run folder."""
    text = DOC.read_text(encoding="utf-8")
    code = re.search(r"## With pandas\n\n```python\n(.*?)```", text, re.S).group(1)
    run = RunFolder(tmp_path / "reports" / "default-20260101T000000Z")
    for i, (alg, alpha, beta) in enumerate([("gelma", 2.0, 0.0), ("gelma", 2.0, 0.1),
                                            ("fista", 0.1, 0.0)]):
        run.write_cell(make_row(cell_id=f"c{i}", algorithm=alg, alpha=alpha, beta=beta),
                       pd.DataFrame({"iteration": [1], "err_x_true": [0.1], "err_x_bp": [0.1],
                                     "err_x_lasso": [np.nan], "err_own": [0.1],
                                     "residual": [0.1], "objective": [1.0],
                                     "support_size": [3]}))
    run.finalize()
    run.write_manifest({"status": "complete"})
    for other in ("run-a", "run-b"):
        folder = RunFolder(tmp_path / "reports" / other)
        folder.write_cell(make_row(cell_id="c0", run=other))
        folder.finalize()
        folder.write_manifest({"status": "complete"})
    monkeypatch.chdir(tmp_path)
    scope: dict = {"print": lambda *a, **k: None}
    exec(compile(code, str(DOC), "exec"), scope)
    assert len(scope["df"]) == 3 and set(scope["both"]["run"]) == {"run-a", "run-b"}
    assert len(scope["curves"]) == 3
