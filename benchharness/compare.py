"""Baseline vs run: the regression gate behind ``python -m benchharness compare``.

A *baseline* is a compact CSV of the columns the gate reads (``BASELINE_COLUMNS``,
written by ``write_baseline``) or a whole run folder. Cells are matched by ``cell_id``,
and where an id changed by ``schema.KEY_COLUMNS``. Each matched cell is judged by
``Thresholds``; every judgement that differs from the baseline becomes a ``Finding``
(data, not text: ``compare_output`` renders them as Markdown and JUnit XML).

A matched cell regresses when

* ``err_own`` exceeds ``max(err_factor * baseline, err_floor)`` (or became NaN),
* an ``iters_own_<eps>`` exceeds ``baseline * (1 + iter_share) + iter_slack``,
* an ``eps`` the baseline reached is no longer reached,
* ``status`` was ``converged`` and is not, or ``truth_status`` was ``certified`` and is not,
* only with ``gate_time``: ``seconds_algorithm`` exceeds ``gate_time * max(baseline,
  time_floor)``.

The mirror images are improvements. A baseline cell absent from the run regresses;
a run cell absent from the baseline is new, and fails only under ``strict`` (the
command's default when baseline and run were made from the same case file).

A baseline file ends in a trailer line, ``# benchharness baseline: rows=N sha256=H
case_sha256=C``: its row count, the SHA-256 of every byte before the trailer, and that
of the case text it was made from. ``read_baseline`` verifies it, so a truncated or
edited file is refused (exit 2) instead of being compared on what is left of it; a row
with an empty key field is refused the same way. Read one with pandas as
``pd.read_csv(path, comment="#")``.
"""

from __future__ import annotations

import hashlib
import io
import math
import os
import re
import tomllib
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any, Literal

import pandas as pd

from .errors import InvalidBaseline, InvalidCase, InvalidParameter, InvalidRun
from .schema import EPSILONS, KEY_COLUMNS, iters_own_col
from .store import RunFolder, atomic_write_text, load

__all__ = [
    "BASELINE_COLUMNS",
    "ITER_COLUMNS",
    "Thresholds",
    "check_threshold",
    "thresholds_from_case",
    "case_compare_table",
    "Table",
    "read_baseline",
    "read_run",
    "case_sha256",
    "write_baseline",
    "CellRef",
    "Finding",
    "CellResult",
    "Comparison",
    "compare",
    "same_case_file",
]

#: ``iters_own_<eps>`` for every ``eps`` in ``schema.EPSILONS``, tightest last.
ITER_COLUMNS: tuple[str, ...] = tuple(iters_own_col(e) for e in EPSILONS)

_TEXT_COLUMNS = ("case", "family", "instance", "algorithm", "cell_id", "own_truth", "status",
                 "truth_status")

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
#: Key fields a row must fill (``settings`` is empty for a method at its defaults).
REQUIRED_FIELDS: tuple[str, ...] = (*(c for c in KEY_COLUMNS if c != "settings"), "cell_id",
                                    "status")

TRAILER_PREFIX = "# benchharness baseline:"
_TRAILER = re.compile(r"^# benchharness baseline: rows=(\d+) sha256=([0-9a-f]{64}) "
                      r"case_sha256=([0-9a-f]{64}|none)$")


# -- thresholds ----------------------------------------------------------------------------
_RULES: dict[str, tuple[str, Callable[[float], bool]]] = {
    "err_factor": ("a number >= 1", lambda v: v >= 1),
    "err_floor": ("a number >= 0", lambda v: v >= 0),
    "iter_share": ("a number >= 0", lambda v: v >= 0),
    "iter_slack": ("a whole number >= 0", lambda v: v >= 0 and float(v).is_integer()),
    "gate_time": ("a ratio >= 1", lambda v: v >= 1),
    "time_floor": ("a number of seconds >= 0", lambda v: v >= 0),
}


def check_threshold(key: str, value: Any) -> float | int:
    """``value`` as the threshold ``key`` takes it; InvalidParameter if it is not one."""
    if key not in _RULES:
        raise InvalidParameter(
            f"unknown compare threshold {key!r}; known: {', '.join(_RULES)}"
        )
    what, ok = _RULES[key]
    number = isinstance(value, (int, float)) and not isinstance(value, bool)
    if not number or not math.isfinite(value) or not ok(value):
        raise InvalidParameter(f"compare threshold {key} must be {what}, got {value!r}")
    return int(value) if key == "iter_slack" else float(value)


@dataclass(frozen=True)
class Thresholds:
    """When a difference from the baseline is a regression. See the module docstring.

    ``err_floor`` keeps round-off from flagging: an error below it is never worse.
    ``iter_slack`` absorbs the iteration or two by which the first crossing of ``eps``
    moves when the last bits of the data change (a share alone would flag 3 -> 4).
    ``time_floor``: times below it count as it, since they are timer and scheduler noise.
    """

    err_factor: float = 10.0
    err_floor: float = 1e-10
    iter_share: float = 0.10
    iter_slack: int = 2
    gate_time: float | None = None
    time_floor: float = 0.05

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not (f.name == "gate_time" and value is None):
                check_threshold(f.name, value)

    def err_limit(self, baseline: float) -> float:
        return max(self.err_factor * baseline, self.err_floor)

    def iter_limit(self, baseline: float) -> float:
        return baseline * (1.0 + self.iter_share) + self.iter_slack

    def time_limit(self, baseline: float) -> float | None:
        if self.gate_time is None:
            return None
        return self.gate_time * max(baseline, self.time_floor)

    def with_overrides(self, overrides: Mapping[str, Any]) -> Thresholds:
        """A copy with the given (non-None) values; each is checked."""
        changes: dict[str, Any] = {k: check_threshold(k, v) for k, v in overrides.items()
                                   if v is not None}
        return replace(self, **changes)


def thresholds_from_case(table: Mapping[str, Any], *, source: str = "case") -> Thresholds:
    """Defaults updated by a case's ``[compare]`` table; InvalidCase names a bad entry."""
    if not isinstance(table, Mapping):
        raise InvalidCase(f"{source}: [compare] must be a table, got {table!r}")
    try:
        return Thresholds().with_overrides(dict(table))
    except InvalidParameter as exc:
        raise InvalidCase(f"{source}: [compare]: {exc}") from None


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


# -- the two sides -------------------------------------------------------------------------
@dataclass(frozen=True)
class Table:
    """One side of a comparison: its cells' gate columns and where they came from."""

    source: str
    case: str
    frame: pd.DataFrame  # BASELINE_COLUMNS, one row per cell, ids unique
    complete: bool  # a finished run (or a baseline file)
    compare_table: Mapping[str, Any]  # the [compare] table of its case ({} if none)
    case_sha: str | None = None  # SHA-256 of the case text it was made from (None: unknown)

    @property
    def cells(self) -> int:
        return len(self.frame)


def _gate_frame(df: pd.DataFrame, source: str, error: type[Exception]) -> pd.DataFrame:
    missing = [c for c in BASELINE_COLUMNS if c not in df.columns]
    if missing:
        raise error(f"{source} is not a results table or baseline: missing columns "
                    f"{', '.join(missing)}")
    out = pd.DataFrame(index=range(len(df)))
    for c in BASELINE_COLUMNS:
        col = df[c].reset_index(drop=True)
        if c in _TEXT_COLUMNS:
            out[c] = col.astype(str)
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


def _read_run_folder(path: Path, error: type[Exception], role: str) -> Table:
    folder = RunFolder(path)
    try:
        frame = load(path)
        manifest = folder.read_manifest() if folder.exists() else {}
    except InvalidRun as exc:
        raise error(f"{role}: {exc}") from None
    source = str(path)
    gate = _gate_frame(frame, source, error)
    return Table(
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


def _read_csv(path: Path) -> Table:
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
    elif list(raw.columns) == list(BASELINE_COLUMNS):
        raise InvalidBaseline(
            f"{source} has no trailer line (row count and checksum): it may be truncated, "
            "or an older benchharness wrote it; rewrite it with `baseline RUN --out FILE`")
    # else: a run's whole results.csv, which has no trailer
    return Table(str(path), case, gate, True, {}, case_sha)


def read_baseline(path: str | os.PathLike[str]) -> Table:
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


def read_run(path: str | os.PathLike[str]) -> Table:
    """The run folder to judge (a run still going gives the cells finished so far)."""
    p = Path(path)
    if p.is_file():
        raise InvalidRun(f"run {p} is a file; RUN is a run folder (and BASELINE comes first)")
    return _read_run_folder(p, InvalidRun, "run")


def write_baseline(run: Table, out: str | os.PathLike[str]) -> Path:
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


# -- findings ------------------------------------------------------------------------------
Check = Literal["err_own", "iters", "reach", "status", "truth_status", "time", "missing",
                "new"]


@dataclass(frozen=True)
class CellRef:
    """Which cell: its id and the key columns a reader recognises it by."""

    cell_id: str
    family: str
    instance: str
    seed: int
    beta: float
    algorithm: str
    alpha: float

    @classmethod
    def of(cls, row: Mapping[str, Any]) -> CellRef:
        return cls(str(row["cell_id"]), str(row["family"]), str(row["instance"]),
                   int(row["seed"]), float(row["beta"]), str(row["algorithm"]),
                   float(row["alpha"]))

    @property
    def order(self) -> tuple[Any, ...]:
        """Sort key: ``schema.KEY_COLUMNS`` (within one case), then the id."""
        return (self.family, self.instance, self.seed, self.beta, self.algorithm, self.alpha,
                self.cell_id)

    @property
    def label(self) -> str:
        return (f"{self.instance} {self.algorithm} alpha={self.alpha:g} beta={self.beta:g} "
                f"seed={self.seed}")


@dataclass(frozen=True)
class Finding:
    """One difference from the baseline: a regression, or (``regression=False``) an improvement.

    ``column`` is the result column compared; ``limit`` the bound the run's value
    crossed, for numeric regressions.
    """

    check: Check
    regression: bool
    column: str
    baseline: float | str | None
    run: float | str | None
    limit: float | None = None


@dataclass(frozen=True)
class CellResult:
    """A cell's verdict. ``presence``: in both, only in the baseline, only in the run."""

    cell: CellRef  # the run's identity (the baseline's for a missing cell)
    presence: Literal["matched", "missing", "new"]
    matched_by: Literal["cell_id", "key"] | None
    baseline_id: str | None
    findings: tuple[Finding, ...]
    seconds_baseline: float
    seconds_run: float

    @property
    def regressions(self) -> tuple[Finding, ...]:
        return tuple(f for f in self.findings if f.regression)

    @property
    def improvements(self) -> tuple[Finding, ...]:
        return tuple(f for f in self.findings if not f.regression)

    @property
    def failed(self) -> bool:
        return bool(self.regressions)


@dataclass(frozen=True)
class Comparison:
    """Everything ``compare`` found; ``exit_code`` is the gate's verdict (0 or 1)."""

    case: str
    baseline: str
    run: str
    run_complete: bool
    thresholds: Thresholds
    cells: tuple[CellResult, ...]
    strict: bool = False  # a cell of the run missing from the baseline fails too

    def _with(self, presence: str) -> tuple[CellResult, ...]:
        return tuple(c for c in self.cells if c.presence == presence)

    @property
    def matched(self) -> tuple[CellResult, ...]:
        return self._with("matched")

    @property
    def missing(self) -> tuple[CellResult, ...]:
        return self._with("missing")

    @property
    def new(self) -> tuple[CellResult, ...]:
        return self._with("new")

    @property
    def failed(self) -> tuple[CellResult, ...]:
        return tuple(c for c in self.cells if c.failed)

    @property
    def improved(self) -> tuple[CellResult, ...]:
        return tuple(c for c in self.cells if c.improvements)

    @property
    def rematched(self) -> tuple[CellResult, ...]:
        """Cells matched by their key columns because their id changed."""
        return tuple(c for c in self.cells if c.matched_by == "key")

    @property
    def exit_code(self) -> int:
        return 1 if self.failed else 0


def _judge_err(b: float, r: float, t: Thresholds) -> Iterable[Finding]:
    if math.isnan(b):
        return
    if math.isnan(r):
        yield Finding("err_own", True, "err_own", b, r)
    elif r > t.err_limit(b):
        yield Finding("err_own", True, "err_own", b, r, t.err_limit(b))
    elif b > t.err_limit(r):
        yield Finding("err_own", False, "err_own", b, r)


def _judge_iters(col: str, b: float, r: float, t: Thresholds) -> Iterable[Finding]:
    if math.isnan(b) and math.isnan(r):
        return
    if math.isnan(r):
        yield Finding("reach", True, col, b, r)
    elif math.isnan(b):
        yield Finding("reach", False, col, b, r)
    elif r > t.iter_limit(b):
        yield Finding("iters", True, col, b, r, t.iter_limit(b))
    elif b > t.iter_limit(r):
        yield Finding("iters", False, col, b, r)


def _judge_status(col: Literal["status", "truth_status"], good: str, b: str,
                  r: str) -> Iterable[Finding]:
    if b == good and r != good:
        yield Finding(col, True, col, b, r)
    elif b != good and r == good:
        yield Finding(col, False, col, b, r)


def _judge(b: Mapping[str, Any], r: Mapping[str, Any], t: Thresholds) -> tuple[Finding, ...]:
    out = [*_judge_err(b["err_own"], r["err_own"], t)]
    for col in ITER_COLUMNS:
        out += _judge_iters(col, b[col], r[col], t)
    out += _judge_status("status", "converged", b["status"], r["status"])
    out += _judge_status("truth_status", "certified", b["truth_status"], r["truth_status"])
    limit = t.time_limit(b["seconds_algorithm"])
    if limit is not None and r["seconds_algorithm"] > limit:
        out.append(Finding("time", True, "seconds_algorithm", b["seconds_algorithm"],
                           r["seconds_algorithm"], limit))
    return tuple(out)


def _key(row: Mapping[str, Any]) -> tuple[Any, ...]:
    return tuple(row[c] for c in KEY_COLUMNS)


_Row = dict[str, Any]
_Pair = tuple[_Row | None, _Row | None, Literal["cell_id", "key"] | None]


def _pairs(base: pd.DataFrame, run: pd.DataFrame) -> list[_Pair]:
    """Baseline and run rows paired by cell_id, then (1:1 only) by key; the rest alone."""
    b = {row["cell_id"]: row for row in base.to_dict("records")}
    r = {row["cell_id"]: row for row in run.to_dict("records")}
    pairs: list[_Pair] = [(b[i], r[i], "cell_id") for i in b if i in r]
    by_key_b: dict[tuple[Any, ...], list[_Row]] = {}
    by_key_r: dict[tuple[Any, ...], list[_Row]] = {}
    for i, row in b.items():
        if i not in r:
            by_key_b.setdefault(_key(row), []).append(row)
    for i, row in r.items():
        if i not in b:
            by_key_r.setdefault(_key(row), []).append(row)
    for k, rows in by_key_b.items():
        if len(rows) == 1 and len(by_key_r.get(k, [])) == 1:
            pairs.append((rows[0], by_key_r.pop(k)[0], "key"))
        else:
            pairs += [(row, None, None) for row in rows]
    pairs += [(None, row, None) for rows in by_key_r.values() for row in rows]
    return pairs


def _cell(b: _Row | None, r: _Row | None, by: Literal["cell_id", "key"] | None,
          t: Thresholds, strict: bool) -> CellResult:
    if b is not None and r is not None:
        return CellResult(CellRef.of(r), "matched", by, b["cell_id"], _judge(b, r, t),
                          b["seconds_algorithm"], r["seconds_algorithm"])
    if b is not None:
        gone = Finding("missing", True, "cell_id", b["cell_id"], None)
        return CellResult(CellRef.of(b), "missing", None, b["cell_id"], (gone,),
                          b["seconds_algorithm"], math.nan)
    assert r is not None
    unvouched = (Finding("new", True, "cell_id", None, r["cell_id"]),) if strict else ()
    return CellResult(CellRef.of(r), "new", None, None, unvouched, math.nan,
                      r["seconds_algorithm"])


def same_case_file(baseline: Table, run: Table) -> bool:
    """Both sides were made from the very same case text (known on both sides)."""
    return baseline.case_sha is not None and baseline.case_sha == run.case_sha


def compare(baseline: Table, run: Table, thresholds: Thresholds | None = None, *,
            strict: bool = False) -> Comparison:
    """Judge ``run`` against ``baseline``; InvalidBaseline when they are of different cases.

    A baseline cell missing from the run always fails; with ``strict`` a run cell missing
    from the baseline fails too (the gate vouches for no cell it could not compare).
    Cells come out in the order of the key columns, then of the id (stable reports).
    """
    t = thresholds if thresholds is not None else Thresholds()
    if baseline.case != run.case:
        raise InvalidBaseline(
            f"baseline {baseline.source} is of case {baseline.case!r} but run {run.source} "
            f"is of case {run.case!r}: compare a run with the baseline of its own case"
        )
    cells = sorted((_cell(b, r, by, t, strict) for b, r, by in
                    _pairs(baseline.frame, run.frame)), key=lambda c: c.cell.order)
    return Comparison(baseline.case, baseline.source, run.source, run.complete, t,
                      tuple(cells), strict)
