"""The report in Markdown (GitHub-renderable; figures linked), and the terminal's summary."""

from __future__ import annotations

import os
import re
import textwrap
from collections.abc import Iterable
from dataclasses import replace
from pathlib import Path

import pandas as pd

from ..plots import PLOTS_HINT, SavedFigure
from ..tables import Table, summary_table
from .model import Report, headline, placed_figures

__all__ = ["render_md", "markdown_table", "summary_screen", "summary_markdown",
           "SCREEN_COLUMNS", "SCREEN_WIDTH"]

_MD_SPECIAL = re.compile(r"[\\`*]|(?<!\w)_|_(?!\w)|<(?=[A-Za-z/!?])")


def _md_escape(text: str) -> str:
    """Prose shown as written on GitHub: ``x*``, `` ` `` and ``<tag`` are not markup.

    Only what GitHub would read as markup is escaped, so the raw file stays readable
    (an underscore inside a word, as in ``x_true``, is never emphasis).
    """
    return _MD_SPECIAL.sub(lambda m: "\\" + m.group(0), str(text))


def _md_cell(text: str) -> str:
    """Table cells escape only the column separator: they stay readable in a terminal."""
    return str(text).replace("|", "\\|")


def markdown_table(frame: pd.DataFrame) -> str:
    """A frame of strings as a GitHub Markdown table: right-aligned, cells as given (no
    number parsing), only the column separator escaped."""
    shown = frame.map(_md_cell)
    shown.columns = [_md_cell(c) for c in shown.columns]
    return shown.to_markdown(index=False, disable_numparse=True, stralign="right")


def _md_table(table: Table) -> str:
    return markdown_table(table.display())


def _md_tables(tables: Iterable[Table], level: str) -> list[str]:
    out = []
    for t in tables:
        out += [f"{level} {_md_escape(t.title)}", "", _md_table(t), ""]
        if t.note:
            out += [_md_escape(t.note), ""]
    return out


def render_md(report: Report, relative_to: Path) -> str:
    """Summary first, then each section with the figures that illustrate it, the
    provenance last."""
    lines = [f"# benchharness report: {_md_escape(report.run)}", ""]
    if report.partial:
        lines += [f"> **{_md_escape(report.banner)}**", ""]
    lines += [_md_escape(headline(report)), ""]
    if report.cells:
        lines += ["## Summary per algorithm", "", _md_table(report.summary), "",
                  _md_escape(report.summary.note), ""]
        lines += [f"> **Note.** {_md_escape(c)}\n" for c in report.caveats]
        by_section, rest = placed_figures(report)

        def figures(figs: Iterable[SavedFigure], level: str) -> list[str]:
            out = []
            for fig in figs:
                link = Path(os.path.relpath(fig.path, relative_to)).as_posix()
                title = _md_escape(fig.title)
                out += [f"{level} Figure: {title}", "", f"![{title}]({link})", ""]
            return out

        for section in report.sections:
            lines += [f"## {_md_escape(section.heading)}", "", _md_escape(section.intro), ""]
            lines += _md_tables(section.tables, "###")
            lines += figures(by_section.get(section.heading, ()), "###")
        if rest or report.notes:
            lines += ["## Other figures", ""]
        lines += [_md_escape(n).replace(PLOTS_HINT, f"`{PLOTS_HINT}`")
                  for n in report.notes] + ([""] if report.notes else [])
        lines += figures(rest, "###")
    else:
        lines += ["No finished cells yet.", ""]
    facts = pd.DataFrame(report.facts, columns=["", "value"]).map(_md_cell)
    lines += ["## Provenance", "", facts.to_markdown(index=False, disable_numparse=True), ""]
    return "\n".join(lines)


#: The summary's columns on a terminal, most wanted first; the rest is in the report.
SCREEN_COLUMNS: tuple[str, ...] = ("cells", "solved", "reached 1e-06", "products (sgm)",
                                   "iterations (sgm)", "seconds (sgm)", "tuned", "reached 1e-02",
                                   "reached 1e-08", "bp gap (median)")
SCREEN_WIDTH = 80


def summary_screen(df: pd.DataFrame, *, details: str = "report.md",
                   width: int = SCREEN_WIDTH, cost: str = "iterations") -> str:
    """The summary for a terminal: as many of ``SCREEN_COLUMNS`` as fit in ``width``
    columns, and one short line pointing at the full table and its definitions."""
    if not len(df):
        return "no finished cells\n"
    table = summary_table(df, cost=cost)
    wanted = [c for c in SCREEN_COLUMNS if c in table.data.columns]
    for n in range(len(wanted), 0, -1):
        shown = replace(table, data=table.data[wanted[:n]]).display()
        text = shown.to_markdown(index=False, disable_numparse=True, stralign="right",
                                 tablefmt="simple")
        if max(len(line) for line in text.splitlines()) <= width:
            break
    thresholds = ", ".join(f"{v:g}" for v in sorted(df["solved_threshold"].unique()))
    footer = textwrap.fill(
        f"solved: max error to the own truth below {thresholds} of its size; sgm: shifted "
        f"geometric mean. Every column and its definition: {details}", width)
    return f"{text}\n\n{footer}\n"


def summary_markdown(df: pd.DataFrame, cost: str = "iterations") -> str:
    """The compact per-algorithm summary (for the terminal at the end of a run)."""
    if not len(df):
        return "no finished cells\n"
    table = summary_table(df, cost=cost)
    return f"{_md_table(table)}\n\n{table.note}\n"


