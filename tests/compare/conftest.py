"""Fixtures of the gate's tests: hand-made cells, as run folders or as in-memory sides.

``gate.rows()`` are five cells of case ``hand`` built from conftest's default row (a
converged, certified GeLMA cell), each edited in one respect (:data:`CELLS`).
"""

import math
from types import SimpleNamespace

import pandas as pd
import pytest

from benchharness.compare import BASELINE_COLUMNS
from benchharness.compare.baseline import Side
from benchharness.schema import iters_own_col
from benchharness.store import RunFolder

I8 = iters_own_col(1e-8)

#: cell id -> overrides of conftest's default row
CELLS = {
    "c0": {"alpha": 2.0},
    "c1": {"alpha": 5.0},
    "c2": {"algorithm": "fista", "alpha": 0.1, "own_truth": "x_lasso", "status": "max_iter"},
    "c3": {"algorithm": "ista", "alpha": 0.1, "own_truth": "x_lasso",
           "truth_status": "solved_unverified"},
    "c4": {"seed": 1, I8: math.nan},
}


def _write_run(path, rows, *, status="complete", case="hand", **manifest):
    folder = RunFolder(path)
    folder.write_manifest({"status": "running", "case": case, **manifest})
    for row in rows:
        folder.write_cell(row)
    if status == "complete":
        folder.finalize()
    folder.write_manifest({"status": status, "case": case, **manifest})
    return folder.path


def _side(rows, case="hand"):
    """An in-memory side of a comparison, straight from hand-made rows."""
    frame = pd.DataFrame(rows)[list(BASELINE_COLUMNS)]
    return Side("mem", case, frame, True, {})


def _flagged(result):
    return {c.cell.cell_id: [(f.check, f.column) for f in c.regressions] for c in result.failed}


@pytest.fixture
def gate(make_row):
    """``rows(case=, run=, cells=)``, ``write_run(path, rows, status=, case=, **manifest)``,
    ``side(rows, case=)``, ``flagged(result)`` (cell id -> its regressions) and ``CELLS``."""

    def rows(case="hand", run="run-a", cells=CELLS):
        return [make_row(cell_id=cid, case=case, run=run, **o) for cid, o in cells.items()]

    return SimpleNamespace(rows=rows, write_run=_write_run, side=_side, flagged=_flagged,
                           CELLS=CELLS)


@pytest.fixture
def run_dir(tmp_path, gate):
    return gate.write_run(tmp_path / "run-a", gate.rows())
