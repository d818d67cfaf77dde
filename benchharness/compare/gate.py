"""The judgement: baseline and run cells paired, each pair judged by the thresholds.

Cells are matched by ``cell_id``, and where an id changed by ``schema.KEY_COLUMNS``;
every judgement that differs from the baseline is a :class:`Finding` (data, not text).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any, Literal

import pandas as pd

from ..errors import InvalidBaseline
from ..schema import KEY_COLUMNS
from ..vocabulary import CellStatus, TruthStatus
from .baseline import ITER_COLUMNS, Side
from .thresholds import Thresholds

__all__ = ["CellRef", "Finding", "CellResult", "Comparison", "compare", "same_case_file"]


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
    settings: str = ""  # "" at the method's defaults
    sigma: str = ""  # "" on a noise-free cell

    @classmethod
    def of(cls, row: Mapping[str, Any]) -> CellRef:
        return cls(str(row["cell_id"]), str(row["family"]), str(row["instance"]),
                   int(row["seed"]), float(row["beta"]), str(row["algorithm"]),
                   float(row["alpha"]), _text(row["settings"]), _text(row["sigma"]))

    @property
    def order(self) -> tuple[Any, ...]:
        """Sort key: ``schema.KEY_COLUMNS`` (within one case), then the id."""
        return (self.family, self.instance, self.seed, self.beta, self.algorithm,
                self.settings, self.alpha, self.sigma, self.cell_id)

    @property
    def method(self) -> str:
        """The algorithm, with its settings when not the defaults (as the run shows it)."""
        return f"{self.algorithm}[{self.settings}]" if self.settings else self.algorithm

    @property
    def noise(self) -> str:
        """beta, and sigma on a noisy cell's row."""
        return f"{self.beta:g}" + (f" sigma={float(self.sigma):g}" if self.sigma else "")

    @property
    def label(self) -> str:
        return (f"{self.instance} {self.method} alpha={self.alpha:g} beta={self.noise} "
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
    elif t.beyond(r, t.err_limit(b)):
        yield Finding("err_own", True, "err_own", b, r, t.err_limit(b))
    elif t.beyond(b, t.err_limit(r)):
        yield Finding("err_own", False, "err_own", b, r)


def _judge_iters(col: str, b: float, r: float, t: Thresholds) -> Iterable[Finding]:
    if math.isnan(b) and math.isnan(r):
        return
    if math.isnan(r):
        yield Finding("reach", True, col, b, r)
    elif math.isnan(b):
        yield Finding("reach", False, col, b, r)
    elif t.beyond(r, t.iter_limit(b)):
        yield Finding("iters", True, col, b, r, t.iter_limit(b))
    elif t.beyond(b, t.iter_limit(r)):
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
    out += _judge_status("status", CellStatus.CONVERGED, b["status"], r["status"])
    out += _judge_status("truth_status", TruthStatus.CERTIFIED, b["truth_status"],
                        r["truth_status"])
    limit = t.time_limit(b["seconds_algorithm"])
    if limit is not None and t.beyond(r["seconds_algorithm"], limit):
        out.append(Finding("time", True, "seconds_algorithm", b["seconds_algorithm"],
                           r["seconds_algorithm"], limit))
    return tuple(out)


def _text(v: Any) -> str:
    """A key value as text, "" for a missing one (NaN, None)."""
    return "" if v is None or (isinstance(v, float) and math.isnan(v)) else str(v)


def _key(row: Mapping[str, Any]) -> tuple[Any, ...]:
    # a missing value as None: NaN (a noise-free cell's sigma) would never equal itself
    return tuple(None if _text(row[c]) == "" else row[c] for c in KEY_COLUMNS)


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


def same_case_file(baseline: Side, run: Side) -> bool:
    """Both sides were made from the very same case text (known on both sides)."""
    return baseline.case_sha is not None and baseline.case_sha == run.case_sha


def compare(baseline: Side, run: Side, thresholds: Thresholds | None = None, *,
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
