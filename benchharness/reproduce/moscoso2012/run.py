"""A finished moscoso2012 run folder as the reproduction reads it, and how it picks cells.

Everything comes from the folder: rows, histories, the final iterates the runner stored,
and the case text its manifest keeps. A run that lacks what is asked for is a
:class:`~benchharness.errors.StaleRun` with one line saying what is missing.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ...errors import StaleRun
from .settings import FRESH

__all__ = ["Run", "open_run", "base", "one", "iterates", "history_of", "first_below",
           "value_at", "err_column", "rel"]


@dataclass
class Run:
    """A finished moscoso2012 run folder: rows, history, the case's algorithm tables."""

    path: Path
    rows: pd.DataFrame
    history: pd.DataFrame
    functions: dict[str, tuple[str, dict[str, Any], float]]  # label -> (function, settings, tol)
    support_threshold: float
    seconds: dict[str, float] = field(default_factory=dict)
    solutions: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)


def _case_tables(path: Path) -> tuple[dict[str, tuple[str, dict[str, Any], float]], float]:
    """label -> (function, settings, tol) and the support threshold, from the case text
    the run's manifest keeps."""
    from ... import case as case_mod
    from ...errors import InvalidRun
    from ...store import RunFolder

    manifest = RunFolder(path).read_manifest()
    text = manifest.get("case_text")
    if not isinstance(text, str):
        raise InvalidRun(f"{path}: the manifest holds no case_text")
    parsed = case_mod.parse_case(text, name=str(manifest.get("case", "moscoso2012")),
                                 source=str(path / "manifest.json"),
                                 base_dir=str(manifest.get("case_dir") or path))
    functions = {g.name: (g.function, dict(g.settings), float(g.tol))
                 for g in parsed.algorithms}
    return functions, float(parsed.support_threshold)


def _params(rows: pd.DataFrame) -> pd.DataFrame:
    parsed = [json.loads(str(p)) for p in rows["params"]]
    out = rows.copy()
    out["preset"] = [p.get("preset") for p in parsed]
    out["h"] = [float(p.get("h", 1.0)) for p in parsed]
    out["normalize"] = [bool(p.get("normalize", False)) for p in parsed]
    out["algorithm"] = out["algorithm"].astype(str)
    return out


def open_run(run_dir: str | os.PathLike[str]) -> Run:
    from ... import store

    path = Path(run_dir)
    rows = _params(store.load(path))
    rows = rows[rows["family"].astype(str) == "array_imaging"]
    history = store.load_history(path)
    functions, threshold = _case_tables(path)
    rows = rows.assign(function=[_function_label(*functions.get(a, (a, {}, 0.0))[:2])
                                 for a in rows["algorithm"]])
    return Run(path, rows, history, functions, threshold)


def _function_label(function: str, settings: Mapping[str, Any]) -> str:
    """The function, with the step rule when a table sets one (``gelma[whole_matrix]``):
    the claims read the default step's cells, the sensitivity table also the others."""
    rule = settings.get("step_rule")
    return function if rule in (None, "support") else f"{function}[{rule}]"


def base(rows: pd.DataFrame) -> pd.DataFrame:
    """Cells of the paper's geometry (h = 1, raw columns)."""
    return rows[(rows["h"] == 1.0) & (~rows["normalize"])]


def iterates(run: Run, row: Mapping[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """(final iterate, x_true) of a cell, as the run stored them."""
    from ... import store

    cell = str(row["cell_id"])
    if cell not in run.solutions:
        x = store.read_solution(run.path, cell)
        x_true = store.read_solution(run.path, cell, which="x_true")
        if x is None or x_true is None:
            raise StaleRun(f"{run.path}: cell {cell} ({row['algorithm']} alpha="
                           f"{float(row['alpha']):g}) has no stored final iterate: the run "
                           f"predates stored iterates; {FRESH}")
        run.solutions[cell] = (np.asarray(x), np.asarray(x_true))
    return run.solutions[cell]


def one(rows: pd.DataFrame, **where: Any) -> pd.Series | None:
    """The first row (by seed, then cell id) whose columns equal ``where`` (floats within
    round-off), or None."""
    sel = rows
    for key, value in where.items():
        sel = sel[np.isclose(sel[key], value)] if isinstance(value, float) else \
            sel[sel[key] == value]
    if sel.empty:
        return None
    return sel.sort_values(["seed", "cell_id"]).iloc[0]


def rel(a: Any, b: Any) -> float:
    if a is None or b is None:
        return math.nan
    a, b = np.asarray(a), np.asarray(b)
    return float(np.linalg.norm(a - b) / max(float(np.linalg.norm(b)), 1e-300))


def history_of(run: Run, cell_id: str) -> pd.DataFrame:
    h = run.history[run.history["cell_id"].astype(str) == cell_id]
    return h.sort_values("iteration")


def first_below(hist: pd.DataFrame, column: str, eps: float) -> float:
    v = hist[column].to_numpy(dtype=float)
    it = hist["iteration"].to_numpy()
    hit = np.nonzero(v <= eps)[0]
    return float(it[hit[0]]) if hit.size else math.nan


def value_at(hist: pd.DataFrame, column: str, iteration: int) -> float:
    """The recorded value at the last recorded iteration <= ``iteration``."""
    h = hist[hist["iteration"] <= iteration]
    return float(h[column].iloc[-1]) if not h.empty else math.nan


def err_column(hist: pd.DataFrame) -> str:
    return "err_x_bp" if hist["err_x_bp"].notna().any() else "err_x_true"
