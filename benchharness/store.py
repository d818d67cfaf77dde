"""The run folder: durable per-cell records while a run goes, merged tables at its end.

Layout::

    <run>/manifest.json            case text, versions, machine, times, status
    <run>/cells/<cell_id>.json     one finished cell's row (written last: it marks the cell done)
    <run>/cells/<cell_id>.history.parquet   that cell's per-iteration history
    <run>/results.parquet, results.csv      all rows, sorted by key (written by ``finalize``)
    <run>/history.parquet                   all histories

Every file is written to a temporary name, fsynced and renamed into place, so a
killed process leaves either the whole file or none of it. A cell counts as
finished when its ``.json`` exists and parses; ``--resume`` skips exactly those.
"""

from __future__ import annotations

import json
import os
import warnings
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .errors import InvalidRun
from .files import atomic_write_bytes, atomic_write_text, json_plain
from .schema import (
    BPDN_COLUMNS,
    CATEGORY_DOMAINS,
    HISTORY_TABLE_COLUMNS,
    KEY_COLUMNS,
    LATER_COLUMNS,
    LATER_TEXT_COLUMNS,
    RESULT_COLUMNS,
)
from .vocabulary import RunStatus

__all__ = [
    "PartialRunWarning",
    "RunFolder",
    "load",
    "load_history",
    "results_frame",
    "history_frame",
    "check_results",
    "write_solution",
    "read_solution",
]

MANIFEST = "manifest.json"
CELLS = "cells"


def _parquet_bytes(df: pd.DataFrame) -> bytes:
    import io

    buf = io.BytesIO()
    df.to_parquet(buf, index=False)
    return buf.getvalue()


# -- typed frames --------------------------------------------------------------------------
def _typed(df: pd.DataFrame, columns: Mapping[str, str]) -> pd.DataFrame:
    out = pd.DataFrame(index=range(len(df)))
    for name, dtype in columns.items():
        col = df[name] if name in df.columns else pd.Series([None] * len(df))
        col = col.reset_index(drop=True)
        if dtype == "category":
            out[name] = col.astype("str").astype("category")
        elif dtype in ("float64",):
            out[name] = pd.to_numeric(col, errors="coerce").astype("float64")
        elif dtype in ("int64", "bool"):
            out[name] = col.astype(dtype)
        else:
            out[name] = col.astype(dtype)
    return out


def results_frame(rows: Iterable[Mapping[str, Any]]) -> pd.DataFrame:
    """Rows -> the typed, sorted results table (exactly ``schema.RESULT_COLUMNS``)."""
    rows = list(rows)
    missing = sorted({c for r in rows for c in RESULT_COLUMNS if c not in r})
    if missing:
        raise InvalidRun(f"result rows lack columns: {', '.join(missing)}")
    df = pd.DataFrame(rows, columns=list(RESULT_COLUMNS))
    df = _typed(df, RESULT_COLUMNS)
    sort = [c for c in KEY_COLUMNS if c in df.columns] + ["cell_id"]
    return df.sort_values(sort, kind="stable", ignore_index=True)


def history_frame(parts: Iterable[pd.DataFrame]) -> pd.DataFrame:
    parts = [p for p in parts if len(p)]
    df = pd.concat(parts, ignore_index=True) if parts else pd.DataFrame(
        columns=list(HISTORY_TABLE_COLUMNS)
    )
    df = _typed(df, HISTORY_TABLE_COLUMNS)
    return df.sort_values(["cell_id", "iteration"], kind="stable", ignore_index=True)


def check_results(df: pd.DataFrame, *, source: str = "results") -> None:
    """Raise InvalidRun naming the missing columns when ``df`` is not a results table, or
    the value a closed category column (``schema.CATEGORY_DOMAINS``) should not hold."""
    missing = [c for c in RESULT_COLUMNS if c not in df.columns]
    if missing:
        raise InvalidRun(
            f"{source} is not a benchharness results table: missing columns "
            f"{', '.join(missing[:8])}{' ...' if len(missing) > 8 else ''}"
        )
    for column, domain in CATEGORY_DOMAINS.items():
        unknown = sorted(set(df[column].dropna().astype(str)) - set(domain))
        if unknown:
            raise InvalidRun(f"{source}: column {column} holds {unknown[0]!r}, not one of "
                             f"{', '.join(domain)}")


# -- the run folder ------------------------------------------------------------------------
class RunFolder:
    """One run's folder on disk."""

    def __init__(self, path: str | os.PathLike[str]):
        self.path = Path(path)

    @property
    def name(self) -> str:
        return self.path.name

    @property
    def cells_dir(self) -> Path:
        return self.path / CELLS

    @property
    def manifest_path(self) -> Path:
        return self.path / MANIFEST

    def exists(self) -> bool:
        return self.manifest_path.is_file()

    # manifest
    def write_manifest(self, manifest: Mapping[str, Any]) -> None:
        text = json.dumps(json_plain(dict(manifest)), indent=2, sort_keys=True)
        atomic_write_text(self.manifest_path, text + "\n")

    def read_manifest(self) -> dict[str, Any]:
        try:
            return json.loads(self.manifest_path.read_text())
        except FileNotFoundError:
            raise InvalidRun(f"{self.path} is not a run folder (no {MANIFEST})") from None
        except (OSError, ValueError) as exc:
            raise InvalidRun(f"{self.manifest_path}: unreadable manifest ({exc})") from exc

    # cells
    def write_cell(self, row: Mapping[str, Any], history: pd.DataFrame | None = None) -> None:
        """Persist one finished cell: its history first, then the row that marks it done."""
        cell_id = str(row["cell_id"])
        if history is not None:
            h = history.copy()
            h.insert(0, "cell_id", cell_id)
            atomic_write_bytes(self.cells_dir / f"{cell_id}.history.parquet", _parquet_bytes(h))
        record = {k: json_plain(v, nan_as_none=True) for k, v in row.items()}
        atomic_write_text(self.cells_dir / f"{cell_id}.json", json.dumps(record, sort_keys=True))

    def finished_rows(self) -> dict[str, dict[str, Any]]:
        """cell_id -> row of every cell whose record is complete."""
        out: dict[str, dict[str, Any]] = {}
        if not self.cells_dir.is_dir():
            return out
        for f in sorted(self.cells_dir.glob("*.json")):
            try:
                row = json.loads(f.read_text())
            except (OSError, ValueError):
                continue  # cannot happen with atomic writes; a hand-edited file is redone
            out[str(row.get("cell_id", f.stem))] = row
        return out

    def rows_frame(self) -> pd.DataFrame:
        rows = list(self.finished_rows().values())
        for r in rows:
            r.setdefault("run", self.name)
        return results_frame(rows)

    def history_parts(self, cell_ids: Sequence[str] | None = None) -> list[pd.DataFrame]:
        if not self.cells_dir.is_dir():
            return []
        ids = cell_ids if cell_ids is not None else list(self.finished_rows())
        parts = []
        for cid in ids:
            f = self.cells_dir / f"{cid}.history.parquet"
            if f.is_file():
                parts.append(pd.read_parquet(f))
        return parts

    def finalize(self) -> pd.DataFrame:
        """Merge the cell records into results.parquet/.csv and history.parquet."""
        df = self.rows_frame()
        atomic_write_bytes(self.path / "results.parquet", _parquet_bytes(df))
        atomic_write_text(self.path / "results.csv", df.to_csv(index=False))
        hist = history_frame(
            p.assign(run=self.name) for p in self.history_parts(list(df["cell_id"]))
        )
        atomic_write_bytes(self.path / "history.parquet", _parquet_bytes(hist))
        return df

    def remove_stale_temporaries(self) -> list[Path]:
        """Delete the half-written ``.*.tmp`` files a killed run left (``atomic_write_bytes``
        names them so); call it only when no process writes to this folder (resume)."""
        removed = []
        for where in (self.path, self.cells_dir, self.path / "figures"):
            if where.is_dir():
                for f in sorted(where.glob(".*.tmp")):
                    f.unlink(missing_ok=True)
                    removed.append(f)
        return removed

    def is_complete(self) -> bool:
        try:
            status = self.read_manifest().get("status")
        except InvalidRun:
            return False
        return status == RunStatus.COMPLETE and (self.path / "results.parquet").is_file()


# -- final iterates -----------------------------------------------------------------------
#: What :func:`write_solution` stores per cell: the final iterate and, optionally, x_true.
SOLUTION_KINDS: tuple[str, ...] = ("x", "x_true")


def _solution_path(
    run_folder: RunFolder | str | os.PathLike[str], cell_id: str, which: str
) -> Path:
    if which not in SOLUTION_KINDS:
        raise InvalidRun(f"unknown solution {which!r}; stored kinds: {', '.join(SOLUTION_KINDS)}")
    folder = run_folder if isinstance(run_folder, RunFolder) else RunFolder(run_folder)
    return folder.cells_dir / f"{cell_id}.{which}.npy"


def _npy_bytes(cell_id: str, name: str, v: Any) -> bytes:
    import io

    arr = np.asarray(v)
    if arr.ndim != 1 or not np.issubdtype(arr.dtype, np.number):
        raise InvalidRun(
            f"cell {cell_id}: {name} must be a 1-D numeric vector, "
            f"got shape {arr.shape} of dtype {arr.dtype}"
        )
    buf = io.BytesIO()
    np.save(buf, arr, allow_pickle=False)
    return buf.getvalue()


def write_solution(
    run_folder: RunFolder | str | os.PathLike[str],
    cell_id: str,
    x: np.ndarray,
    *,
    x_true: np.ndarray | None = None,
) -> Path:
    """Store one cell's final iterate ``x`` as ``cells/<cell_id>.x.npy`` (atomic, dtype kept).

    The results table has no room for vectors; the report reads them back to draw the
    recovered images of array-imaging cells. ``x_true``, when given, is stored beside it
    (``cells/<cell_id>.x_true.npy``) so the report need not rebuild the instance. Call it
    before ``RunFolder.write_cell``: the row marks the cell done. Returns x's path.
    """
    data = _npy_bytes(cell_id, "x", x)
    if x_true is not None:
        atomic_write_bytes(_solution_path(run_folder, cell_id, "x_true"),
                           _npy_bytes(cell_id, "x_true", x_true))
    path = _solution_path(run_folder, cell_id, "x")
    atomic_write_bytes(path, data)
    return path


def read_solution(
    run_folder: RunFolder | str | os.PathLike[str], cell_id: str, *, which: str = "x"
) -> np.ndarray | None:
    """The vector stored by :func:`write_solution` (``which``: 'x' or 'x_true'), or None
    when none was stored."""
    path = _solution_path(run_folder, cell_id, which)
    if not path.is_file():
        return None
    try:
        return np.load(path, allow_pickle=False)
    except (OSError, ValueError) as exc:
        raise InvalidRun(f"{path}: unreadable solution ({exc})") from exc


# -- loading -------------------------------------------------------------------------------
def _as_list(run_dirs: Any) -> list[Path]:
    if isinstance(run_dirs, (str, os.PathLike)):
        return [Path(run_dirs)]
    return [Path(p) for p in run_dirs]


class PartialRunWarning(UserWarning):
    """``load`` was given a run that is not complete: the frame has its finished cells only."""


def _run_folder(path: Path) -> RunFolder:
    """The run folder at ``path``; one wording for every loader when it is not one."""
    folder = RunFolder(path)
    if not path.is_dir():
        raise InvalidRun(f"{path}: no such run folder")
    if not folder.exists() and not folder.cells_dir.is_dir():
        raise InvalidRun(f"{path} is not a run folder (no {MANIFEST})")
    return folder


def _status(folder: RunFolder) -> str:
    if folder.is_complete():
        return RunStatus.COMPLETE.value
    try:
        status = folder.read_manifest().get("status")
    except InvalidRun:
        return "unknown"
    return str(status) if status else "unknown"


def _load_one(path: Path) -> tuple[pd.DataFrame, str]:
    folder = _run_folder(path)
    results = path / "results.parquet"
    if folder.is_complete():
        df = pd.read_parquet(results)
        if "settings" not in df.columns and "algorithm" in df.columns:
            # written before settings sweeps: at most one configuration per algorithm
            df["settings"] = ""
        for name in LATER_COLUMNS:
            if name not in df.columns:  # written before products were counted (or claims)
                df[name] = pd.NA
        for name, value in {**BPDN_COLUMNS, **LATER_TEXT_COLUMNS}.items():
            if name not in df.columns:  # written before BPDN truths (or truth_error)
                df[name] = value
        check_results(df, source=str(results))
        return _typed(df, RESULT_COLUMNS), RunStatus.COMPLETE.value
    status = _status(folder)
    df = folder.rows_frame()  # a run still going or interrupted: what is there
    try:
        planned = folder.read_manifest().get("cells")
    except InvalidRun:
        planned = None
    of = f" of {planned}" if isinstance(planned, int) and not isinstance(planned, bool) else ""
    warnings.warn(f"{path}: the run is {status}, not complete: {len(df)}{of} cells finished, "
                  "and only these are loaded (df.attrs['status'] says so); finish it with: "
                  f"python -m benchharness run --resume {path}", PartialRunWarning, stacklevel=3)
    return df, status


def _concat(frames: list[pd.DataFrame], columns: Mapping[str, str]) -> pd.DataFrame:
    if len(frames) == 1:
        return frames[0]
    df = pd.concat([f.astype({c: "str" for c, t in columns.items() if t == "category"})
                    for f in frames], ignore_index=True)
    return _typed(df, columns)


def load(run_dirs: str | os.PathLike[str] | Sequence[str | os.PathLike[str]]) -> pd.DataFrame:
    """The results table of one or several run folders, one row per cell.

    Columns and dtypes are ``schema.RESULT_COLUMNS`` (categorical where fitting); with
    several folders the frames are concatenated and the ``run`` column tells them
    apart. A run that is still going or was interrupted gives the cells finished so far,
    with a :class:`PartialRunWarning`; ``df.attrs["status"]`` is the run's status
    (``complete``, ``running``, ``interrupted``; for several folders ``complete`` or a dict
    of each folder's status, keyed by the path as given).
    """
    paths = _as_list(run_dirs)
    loaded = [_load_one(p) for p in paths]
    df = _concat([frame for frame, _ in loaded], RESULT_COLUMNS)
    statuses = {str(p): status for p, (_, status) in zip(paths, loaded, strict=True)}
    # one folder: its status; several: "complete" if every one is, else folder -> status
    df.attrs["status"] = (next(iter(statuses.values())) if len(statuses) == 1 else
                          RunStatus.COMPLETE.value if set(statuses.values()) == {RunStatus.COMPLETE}
                          else statuses)
    return df


def load_history(
    run_dirs: str | os.PathLike[str] | Sequence[str | os.PathLike[str]],
) -> pd.DataFrame:
    """The long per-iteration table (``schema.HISTORY_TABLE_COLUMNS``) of one or several runs."""
    frames = []
    for path in _as_list(run_dirs):
        folder = _run_folder(path)
        f = path / "history.parquet"
        if folder.is_complete() and f.is_file():
            frames.append(_typed(pd.read_parquet(f), HISTORY_TABLE_COLUMNS))
        else:
            frames.append(history_frame(p.assign(run=folder.name) for p in folder.history_parts()))
    return _concat(frames, HISTORY_TABLE_COLUMNS)
