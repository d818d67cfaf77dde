"""Render a ``compare.Comparison``: the Markdown summary and the JUnit XML.

The Markdown lists regressions first, then improvements, new cells, timings and
counts; it is GitHub-flavoured and fits ``$GITHUB_STEP_SUMMARY``. The JUnit file
has one test case per cell: regressed and missing cells fail with their reasons,
new cells are skipped (reported, never failed).
"""

from __future__ import annotations

import io
import math
import os
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from pathlib import Path

from ..files import atomic_write_bytes
from .gate import CellResult, Comparison, Finding
from .thresholds import Thresholds

__all__ = ["reason", "to_markdown", "to_junit", "write_junit", "append_step_summary"]

#: Rows per Markdown table; the rest are counted (the JUnit file has every cell).
MAX_ROWS = 100


def _num(v: float | str | None) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "NaN"
    return f"{v:.2e}" if isinstance(v, float) else str(v)


def _apart(value: float, limit: float) -> tuple[str, str]:
    """``value`` and the ``limit`` it crossed, with the digits that tell them apart (three
    significant figures unless those print the same)."""
    for digits in (2, 5, 8, 11, 14, 16):
        a, b = f"{value:.{digits}e}", f"{limit:.{digits}e}"
        if a != b:
            return a, b
    return a, b


def _iters(v: float | str | None) -> str:
    return f"{v:.0f}" if isinstance(v, float) and math.isfinite(v) else _num(v)


def _cells(n: int) -> str:
    return f"{n} cell" if n == 1 else f"{n} cells"


def _eps(column: str) -> str:
    return column.rsplit("_", 1)[-1]


def reason(f: Finding, t: Thresholds) -> str:
    """One line saying what changed and, for a regression, which bound it crossed."""
    if f.check == "missing":
        return "missing from the run (the baseline has this cell)"
    if f.check == "new":
        return "not in the baseline (strict: a cell the gate cannot vouch for)"
    if f.check == "err_own":
        if not f.regression:
            return f"err_own {_num(f.baseline)} -> {_num(f.run)} (lower)"
        if f.limit is None:
            return f"err_own is NaN (baseline {_num(f.baseline)}): no error to its own truth"
        run, limit = _apart(float(f.run), float(f.limit))  # type: ignore[arg-type]
        return (f"err_own {run} > {limit} = max({t.err_factor:g} x baseline "
                f"{_num(f.baseline)}, floor {t.err_floor:g})")
    if f.check == "reach":
        if f.regression:
            return (f"eps={_eps(f.column)} no longer reached "
                    f"(baseline: {_iters(f.baseline)} iterations)")
        return f"eps={_eps(f.column)} now reached in {_iters(f.run)} iterations (baseline: never)"
    if f.check == "iters":
        if not f.regression:
            return f"{f.column} {_iters(f.baseline)} -> {_iters(f.run)} (fewer)"
        return (f"{f.column} {_iters(f.run)} > {f.limit:.1f} = baseline {_iters(f.baseline)} "
                f"+ {t.iter_share:.0%} + {t.iter_slack}")
    if f.check == "time":
        return (f"seconds_algorithm {f.run:.3g} s > {f.limit:.3g} s = {t.gate_time:g} x "
                f"max(baseline {f.baseline:.3g} s, floor {t.time_floor:g} s)")
    return f"{f.column} {f.baseline} -> {f.run}"


# -- Markdown ------------------------------------------------------------------------------
def _md(text: str) -> str:
    return text.replace("|", "\\|")


def _cell_cols(c: CellResult) -> list[str]:
    r = c.cell
    return [f"`{_md(r.cell_id)}`", _md(r.instance), _md(r.method), f"{r.alpha:g}",
            _md(r.noise.replace("sigma=", "σ=")), str(r.seed)]


_CELL_HEAD = ["cell", "instance", "algorithm", "α", "β", "seed"]


def _table(head: Sequence[str], rows: Sequence[Sequence[str]], right: int = 0) -> list[str]:
    """A Markdown table; columns from index ``right`` on (if > 0) are right-aligned."""
    align = ["---:" if right and i >= right else "---" for i in range(len(head))]
    lines = ["| " + " | ".join(head) + " |", "| " + " | ".join(align) + " |"]
    lines += ["| " + " | ".join(row) + " |" for row in rows[:MAX_ROWS]]
    if len(rows) > MAX_ROWS:
        lines.append(f"\n… and {len(rows) - MAX_ROWS} more (the JUnit file lists every cell).")
    return lines


def _findings_table(cells: Sequence[CellResult], regressions: bool, t: Thresholds) -> list[str]:
    rows = []
    for c in cells:
        found = c.regressions if regressions else c.improvements
        rows.append([*_cell_cols(c), _md("; ".join(reason(f, t) for f in found))])
    return _table([*_CELL_HEAD, "reason"], rows)


def _timings(c: Comparison) -> list[str]:
    t = c.thresholds
    pairs = [m for m in c.matched
             if math.isfinite(m.seconds_baseline) and math.isfinite(m.seconds_run)]
    total_b = sum(m.seconds_baseline for m in pairs)
    total_r = sum(m.seconds_run for m in pairs)
    ratio = f" (x{total_r / total_b:.2f})" if total_b > 0 else ""
    lines = [f"seconds_algorithm summed over {_cells(len(pairs))} in both: baseline "
             f"{total_b:.3g} s, run {total_r:.3g} s{ratio}."]
    if t.gate_time is None:
        lines.append("Timings do not gate (machines are noisy); `--gate-time RATIO` makes them.")
    else:
        lines.append(f"Gated per cell at x{t.gate_time:g} (times below {t.time_floor:g} s "
                     f"count as {t.time_floor:g} s).")
    slower = [m for m in pairs if m.seconds_run > m.seconds_baseline > 0]
    slow = sorted(slower, key=lambda m: m.seconds_run / m.seconds_baseline, reverse=True)[:5]
    if slow:
        rows = [[*_cell_cols(m), f"{m.seconds_baseline:.3g}", f"{m.seconds_run:.3g}",
                 f"x{m.seconds_run / m.seconds_baseline:.2f}"] for m in slow]
        lines += ["", "Largest slowdowns:", "",
                  *_table([*_CELL_HEAD, "baseline s", "run s", "ratio"], rows, right=3)]
    return lines


def _thresholds_line(t: Thresholds) -> str:
    gate = "off" if t.gate_time is None else f"{t.gate_time:g}"
    return (f"Thresholds: err_factor={t.err_factor:g}, err_floor={t.err_floor:g}, "
            f"iter_share={t.iter_share:g}, iter_slack={t.iter_slack}, gate_time={gate}, "
            f"time_floor={t.time_floor:g}.")


def to_markdown(c: Comparison) -> str:
    """The summary: verdict, regressions, improvements, new cells, timings, counts."""
    failed, improved, new = c.failed, c.improved, c.new
    compared = _cells(len(c.matched))
    unmatched = [f"{len(c.missing)} missing from the run"] if c.missing else []
    unmatched += [f"{len(new)} not in the baseline"] if new else []
    also = f" ({', '.join(unmatched)})" if unmatched else ""
    verdict = (f"FAILED: {len(failed)} of {_cells(len(c.cells))} regressed; {compared} "
               f"compared{also}" if failed
               else f"passed: no regression in {compared} compared{also}")
    mode = ("strict: every cell of either side must be in the other" if c.strict else
            "not strict: cells of the run missing from the baseline are listed, not gated "
            "(`--strict` gates them)")
    lines = [f"## benchharness compare, case `{_md(c.case)}`: {verdict}", "",
             f"Baseline `{_md(c.baseline)}`, run `{_md(c.run)}`"
             + ("" if c.run_complete else " (an unfinished run: only its finished cells)")
             + f"; {mode}.", ""]
    lines += [f"### Regressions ({_cells(len(failed))})", ""]
    lines += _findings_table(failed, True, c.thresholds) if failed else ["None."]
    lines += ["", f"### Improvements ({_cells(len(improved))})", ""]
    lines += _findings_table(improved, False, c.thresholds) if improved else ["None."]
    if new:
        gated = "each a failure (strict)" if c.strict else "not gated"
        lines += ["", f"### New cells ({len(new)}, not in the baseline; {gated})", ""]
        lines += _table(_CELL_HEAD, [_cell_cols(n) for n in new])
    if c.rematched:
        lines += ["", f"### Matched by key ({_cells(len(c.rematched))} whose id changed)", ""]
        lines += _table([*_CELL_HEAD, "baseline id"],
                        [[*_cell_cols(m), f"`{_md(m.baseline_id or '')}`"] for m in c.rematched])
    lines += ["", "### Timings", "", *_timings(c)]
    counts = [len(c.matched) + len(c.missing), len(c.matched) + len(new), len(c.matched),
              len(c.rematched), len(failed), len(improved), len(c.missing), len(new)]
    lines += ["", "### Counts", "",
              *_table(["baseline cells", "run cells", "matched", "by key", "regressed",
                       "improved", "missing", "new"], [[str(n) for n in counts]], right=1),
              "", _thresholds_line(c.thresholds), ""]
    return "\n".join(lines)


def append_step_summary(markdown: str, env: Mapping[str, str] = os.environ) -> Path | None:
    """Append to the file ``$GITHUB_STEP_SUMMARY`` names, if it is set; return that path."""
    target = env.get("GITHUB_STEP_SUMMARY")
    if not target:
        return None
    path = Path(target)
    with path.open("a", encoding="utf-8") as fh:
        fh.write(markdown.rstrip("\n") + "\n\n")
    return path


# -- JUnit XML -----------------------------------------------------------------------------
def _seconds(c: CellResult) -> str:
    s = c.seconds_run
    return f"{s:.6f}" if math.isfinite(s) and s >= 0 else "0"


def to_junit(c: Comparison) -> ET.ElementTree:
    """One ``testsuite`` for the case, one ``testcase`` per cell of either side."""
    failures = len(c.failed)
    skipped = 0 if c.strict else len(c.new)
    attrs = {"tests": str(len(c.cells)), "failures": str(failures), "errors": "0",
             "skipped": str(skipped)}
    root = ET.Element("testsuites", {"name": "benchharness compare", **attrs})
    suite = ET.SubElement(root, "testsuite", {"name": f"benchharness compare {c.case}", **attrs})
    props = ET.SubElement(suite, "properties")
    for name, value in (("baseline", c.baseline), ("run", c.run), ("case", c.case)):
        ET.SubElement(props, "property", name=name, value=value)
    for cell in c.cells:
        case = ET.SubElement(suite, "testcase", classname=f"{c.case}.{cell.cell.algorithm}",
                             name=f"{cell.cell.label} [{cell.cell.cell_id}]", time=_seconds(cell))
        reasons = [reason(f, c.thresholds) for f in cell.regressions]
        if reasons:
            fail = ET.SubElement(case, "failure", message="; ".join(reasons), type="regression")
            fail.text = "\n".join(reasons)
        elif cell.presence == "new" and not c.strict:
            ET.SubElement(case, "skipped", message="new cell: not in the baseline, not gated")
        if cell.improvements:
            out = ET.SubElement(case, "system-out")
            out.text = "\n".join(reason(f, c.thresholds) for f in cell.improvements)
    ET.indent(root)
    return ET.ElementTree(root)


def write_junit(c: Comparison, path: str | os.PathLike[str]) -> Path:
    buf = io.BytesIO()
    to_junit(c).write(buf, encoding="utf-8", xml_declaration=True)
    out = Path(path)
    atomic_write_bytes(out, buf.getvalue() + b"\n")
    return out
