"""The two sides of a comparison read, and baselines written.

A side is a run folder or a baseline CSV reduced to the columns the gate reads
(:data:`BASELINE_COLUMNS`). A baseline file ends in a trailer line with its row count,
the SHA-256 of its body and that of the case text it was made from; reading verifies it.
"""

from __future__ import annotations

import hashlib
import io
import math
import os
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from ..errors import InvalidBaseline, InvalidCase, InvalidRun
from ..files import atomic_write_text
from ..schema import EPSILONS, KEY_COLUMNS, iters_own_col
from ..store import RunFolder, load

__all__ = [
    "BASELINE_COLUMNS",
    "ITER_COLUMNS",
    "Side",
    "case_compare_table",
    "case_sha256",
    "read_baseline",
    "read_run",
    "write_baseline",
]

#: ``iters_own_<eps>`` for every ``eps`` in ``schema.EPSILONS``, tightest last.
ITER_COLUMNS: tuple[str, ...] = tuple(iters_own_col(e) for e in EPSILONS)

#: Read as text; a missing value ("" in a CSV, null in a table) is "" on both sides, so
#: that the key columns compare equal (``settings`` is "" for a method at its defaults).
_TEXT_COLUMNS = ("case", "family", "instance", "algorithm", "settings", "cell_id", "own_truth",
                 "status", "truth_status")

#: The columns of a baseline file: the keys, the id, and what the gate reads.
BASELINE_COLUMNS: tuple[str, ...] = (
    *KEY_COLUMNS,
    "cell_id",
    "own_truth",
    "status",
    "truth_status",
    "err_own",
    *ITER_COLUMNS,
    "seconds_algorithm",
)

#: Columns a baseline row cannot do without: it is matched and named by them.
#: Key fields a row must fill (``settings`` is empty for a method at its defaults,
#: ``sigma`` on a noise-free cell).
REQUIRED_FIELDS: tuple[str, ...] = (*(c for c in KEY_COLUMNS if c not in ("settings", "sigma")),
                                    "cell_id", "status")

#: Columns a baseline file written before them may lack: read as empty (``sigma``: the
#: file's cells are taken for noise-free ones; a noisy case's should be rewritten).
_ADDED_COLUMNS = ("sigma",)

TRAILER_PREFIX = "# benchharness baseline:"
_TRAILER = re.compile(r"^# benchharness baseline: rows=(\d+) sha256=([0-9a-f]{64}) "
                      r"case_sha256=([0-9a-f]{64}|none)$")



def case_compare_table(manifest: Mapping[str, Any], *, source: str) -> dict[str, Any]:
    """The ``[compare]`` table of the case a run's manifest records ({} when it has none).

    The runner stores the table raw under ``compare`` next to the case text
    (``case_text``); a manifest with only the text has the table parsed out of it.
    """
    if isinstance(manifest.get("compare"), Mapping):
        return dict(manifest["compare"])
    text = manifest.get("case_text")
    if not isinstance(text, str):
        return {}
    try:
        return dict(tomllib.loads(text).get("compare", {}))
    except tomllib.TOMLDecodeError as exc:
        raise InvalidCase(f"{source}: the case text in its manifest: {exc}") from None


@dataclass(frozen=True)
class Side:
    """One side of a comparison: its cells' gate columns and where they came from."""

    source: str
    case: str
    frame: pd.DataFrame  # BASELINE_COLUMNS, one row per cell, ids unique
    complete: bool  # a finished run (or a baseline file)
    compare_table: Mapping[str, Any]  # the [compare] table of its case ({} if none)
    case_sha: str | None = None  # SHA-256 of the case text it was made from (None: unknown)
    baseline_file: bool = False  # a file written by `baseline` (not a results table or run)

    @property
    def cells(self) -> int:
        return len(self.frame)


def _gate_frame(df: pd.DataFrame, source: str, error: type[Exception]) -> pd.DataFrame:
    df = df.assign(**{c: "" for c in _ADDED_COLUMNS if c not in df.columns})
    missing = [c for c in BASELINE_COLUMNS if c not in df.columns]
    if missing:
        raise error(f"{source} is not a results table or baseline: missing columns "
                    f"{', '.join(missing)}")
    out = pd.DataFrame(index=range(len(df)))
    for c in BASELINE_COLUMNS:
        col = df[c].reset_index(drop=True)
        if c in _TEXT_COLUMNS:
            out[c] = ["" if pd.isna(v) else str(v) for v in col]
        elif c == "sigma":  # a key: as text, "" for none (NaN would never equal itself)
            try:
                out[c] = ["" if pd.isna(v) or not str(v).strip() else repr(float(v))
                          for v in col]
            except ValueError:
                raise error(f"{source}: column sigma holds values that are not numbers"
                            ) from None
        elif pd.api.types.is_numeric_dtype(col):
            out[c] = col.astype("float64")
        else:  # text from a CSV: "" is NaN, and float() reads "nan" and "inf" too
            try:
                out[c] = [float(v) if str(v).strip() else math.nan for v in col]
            except ValueError:
                raise error(f"{source}: column {c} holds values that are not numbers") from None
    seeds = out["seed"]
    if not all(math.isfinite(s) and float(s).is_integer() for s in seeds):
        raise error(f"{source}: column seed holds values that are not whole numbers")
    out["seed"] = seeds.astype("int64")
    dup = out["cell_id"][out["cell_id"].duplicated()]
    if len(dup):
        raise error(f"{source}: cell_id {dup.iloc[0]} appears more than once")
    return out


def _case_name(frame: pd.DataFrame, manifest: Mapping[str, Any], source: str,
               error: type[Exception]) -> str:
    names = sorted(set(frame["case"]))
    if len(names) > 1:
        raise error(f"{source} holds cells of several cases: {', '.join(names)}")
    if names:
        return names[0]
    case = manifest.get("case")
    if isinstance(case, str) and case:
        return case
    raise error(f"{source}: cannot tell its case (no cells and no case in the manifest)")


def case_sha256(manifest: Mapping[str, Any]) -> str | None:
    """SHA-256 of the case text a run's manifest records (None when it records none)."""
    text = manifest.get("case_text")
    return hashlib.sha256(text.encode("utf-8")).hexdigest() if isinstance(text, str) else None


def _read_run_folder(path: Path, error: type[Exception], role: str) -> Side:
    folder = RunFolder(path)
    try:
        frame = load(path)
        manifest = folder.read_manifest() if folder.exists() else {}
    except InvalidRun as exc:
        raise error(f"{role}: {exc}") from None
    source = str(path)
    gate = _gate_frame(frame, source, error)
    return Side(
        source=source,
        case=_case_name(gate, manifest, source, error),
        frame=gate,
        complete=folder.is_complete(),
        compare_table=case_compare_table(manifest, source=source),
        case_sha=case_sha256(manifest),
    )


def _split_trailer(text: str, source: str) -> tuple[str, re.Match[str] | None]:
    """The CSV body and its parsed trailer (None: the file has none)."""
    body, _, last = text.rstrip("\n").rpartition("\n")
    if not last.startswith(TRAILER_PREFIX):
        return text, None
    match = _TRAILER.match(last.strip())
    if match is None:
        raise InvalidBaseline(f"{source}: its trailer line is malformed: {last.strip()!r}")
    return body + "\n", match


def _check_rows(raw: pd.DataFrame, source: str) -> None:
    """Every row has its key fields: a half-written row is a malformed baseline."""
    for i, row in enumerate(raw[list(REQUIRED_FIELDS)].itertuples(index=False), start=2):
        empty = [c for c, v in zip(REQUIRED_FIELDS, row, strict=True)
                 if not isinstance(v, str) or not v.strip()]
        if empty:
            raise InvalidBaseline(f"{source}: line {i} has no {', '.join(empty)}: a truncated "
                                  "or hand-edited baseline; rewrite it with `baseline`")


def _read_csv(path: Path) -> Side:
    source = f"baseline {path}"
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InvalidBaseline(f"{source}: unreadable as CSV ({exc})") from None
    body, trailer = _split_trailer(text, source)
    try:
        raw = pd.read_csv(io.StringIO(body), dtype=str, keep_default_na=False)
    except (pd.errors.ParserError, pd.errors.EmptyDataError) as exc:
        raise InvalidBaseline(f"{source}: unreadable as CSV ({exc})") from None
    gate = _gate_frame(raw, source, InvalidBaseline)
    _check_rows(raw, source)
    if not len(gate):
        raise InvalidBaseline(f"{source} has no cells")
    case = _case_name(gate, {}, str(path), InvalidBaseline)
    case_sha = None
    if trailer is not None:
        rows, digest, made_from = int(trailer[1]), trailer[2], trailer[3]
        if len(raw) != rows or hashlib.sha256(body.encode("utf-8")).hexdigest() != digest:
            raise InvalidBaseline(
                f"{source}: holds {len(raw)} rows but its trailer records {rows} rows and "
                "another checksum: the file was truncated or edited; rewrite it with "
                "`baseline RUN --out FILE`" if len(raw) != rows else
                f"{source}: its checksum does not match its trailer: the file was edited "
                "after `baseline` wrote it; rewrite it with `baseline RUN --out FILE`")
        case_sha = None if made_from == "none" else made_from
    elif [c for c in BASELINE_COLUMNS if c in raw.columns] == list(raw.columns):
        raise InvalidBaseline(
            f"{source} has no trailer line (row count and checksum): it may be truncated, "
            "or an older benchharness wrote it; rewrite it with `baseline RUN --out FILE`")
    # else: a run's whole results.csv, which has no trailer
    return Side(str(path), case, gate, True, {}, case_sha, baseline_file=trailer is not None)


def read_baseline(path: str | os.PathLike[str]) -> Side:
    """A baseline file (CSV with at least ``BASELINE_COLUMNS``) or a run folder."""
    p = Path(path)
    if p.is_dir():
        table = _read_run_folder(p, InvalidBaseline, "baseline")
        if not table.cells:
            raise InvalidBaseline(f"baseline {p} has no cells")
        return table
    if not p.exists():
        raise InvalidBaseline(f"baseline {p}: no such file or run folder")
    return _read_csv(p)


def read_run(path: str | os.PathLike[str]) -> Side:
    """The run folder to judge (a run still going gives the cells finished so far)."""
    p = Path(path)
    if p.is_file():
        raise InvalidRun(f"run {p} is a file; RUN is a run folder (and BASELINE comes first)")
    return _read_run_folder(p, InvalidRun, "run")


def write_baseline(run: Side, out: str | os.PathLike[str]) -> Path:
    """Write a finished run's cells as a baseline CSV, sorted by key for stable diffs."""
    if not run.complete:
        raise InvalidRun(f"run {run.source} is not complete: a baseline must come from a "
                         "finished run (finish it with `run --resume` first)")
    if not run.cells:
        raise InvalidRun(f"run {run.source} has no cells to make a baseline of")
    path = Path(out)
    if path.is_dir():
        raise InvalidBaseline(f"{path} is a folder; give the baseline file, e.g. {path}/NAME.csv")
    df = run.frame.sort_values([*KEY_COLUMNS, "cell_id"], kind="stable", ignore_index=True)
    df = df.astype({c: "Int64" for c in ITER_COLUMNS})  # whole iterations, "" when never
    # timings are noise beyond three figures; more would only churn the file's diffs
    df["seconds_algorithm"] = [float(f"{s:.3g}") for s in df["seconds_algorithm"]]
    body = df.to_csv(index=False, lineterminator="\n")
    digest = hashlib.sha256(body.encode("utf-8")).hexdigest()
    atomic_write_text(path, f"{body}{TRAILER_PREFIX} rows={len(df)} sha256={digest} "
                            f"case_sha256={run.case_sha or 'none'}\n")
    return path
