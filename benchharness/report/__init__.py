"""The report of a run: the aggregate tables and figures, as Markdown, HTML, CSV or LaTeX.

One model, one renderer per format: :mod:`.model` builds the :class:`Report`;
:mod:`.markdown`, :mod:`.html`, :mod:`.csv_` and :mod:`.latex` spell it.

``write_reports(run_dir)`` is what ``run`` calls at its end and what ``python -m
benchharness report RUN_DIR`` calls; it writes ``report.md`` and ``report.html`` (and
``figures/*.png``) into the run folder. The tables are those of
:mod:`benchharness.tables` and :mod:`benchharness.profiles`; the figures those of
:mod:`benchharness.plots` (when matplotlib is installed; without it the report says how to
get them). The section
"Performance profiles" states what a solver and a problem are in the profiles
(:func:`benchharness.profiles.profile_definition`: per algorithm when the algorithms ran a
common α, else per (algorithm, α)), or why the run has none.

Formats:

- ``md``: GitHub-renderable Markdown; figures are linked (``figures/*.png``).
- ``html``: one self-contained file, figures embedded as base64 PNG, no external
  resource or link: it opens offline.
- ``csv``: every number of every table in tidy long form (one row per number, with
  its table, family, instance, algorithm, ε, β, α and statistic), at full precision.
- ``latex``: the tables as booktabs ``tabular`` floats (a fragment to ``\\input``).

A run that is still going or was interrupted is reported from the cells finished so
far, and every format says that it is partial.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from ..errors import InvalidParameter
from ..files import atomic_write_text
from .csv_ import render_csv
from .html import render_html
from .latex import LATEX_PACKAGES, render_latex
from .markdown import markdown_table, render_md, summary_markdown, summary_screen
from .model import FIGURES_DIR, Report, Section, build_report, caveats

__all__ = [
    "FORMATS",
    "SUFFIXES",
    "FIGURES_DIR",
    "Section",
    "Report",
    "build_report",
    "render",
    "write_reports",
    "markdown_table",
    "save_reports",
    "summary_markdown",
    "summary_screen",
    "caveats",
    "LATEX_PACKAGES",
]

FORMATS: tuple[str, ...] = ("md", "html", "csv", "latex")
SUFFIXES: dict[str, str] = {"md": ".md", "html": ".html", "csv": ".csv", "latex": ".tex"}


def _check_formats(formats: Sequence[str]) -> tuple[str, ...]:
    fmts = (formats,) if isinstance(formats, str) else tuple(formats)
    unknown = [f for f in fmts if f not in FORMATS]
    if unknown:
        raise InvalidParameter(
            f"unknown report format {', '.join(map(repr, unknown))}; formats: {', '.join(FORMATS)}"
        )
    return fmts


def render(report: Report, fmt: str, *, relative_to: str | os.PathLike[str] | None = None
           ) -> str:
    """The report in one format. Markdown links figures relative to ``relative_to``
    (the folder the Markdown file will be in; default the run folder)."""
    (fmt,) = _check_formats((fmt,))
    if fmt == "md":
        return render_md(report, Path(relative_to) if relative_to else report.run_dir)
    if fmt == "html":
        return render_html(report)
    if fmt == "csv":
        return render_csv(report)
    return render_latex(report)


def save_reports(report: Report, formats: Sequence[str] = ("md", "html")) -> list[Path]:
    """Write ``report.<suffix>`` of each format into the report's run folder; return the
    paths, then those of the report's figures."""
    written = []
    for fmt in _check_formats(formats):
        out = report.run_dir / f"report{SUFFIXES[fmt]}"
        atomic_write_text(out, render(report, fmt, relative_to=report.run_dir))
        written.append(out)
    return written + [Path(f.path) for f in report.figures]


def write_reports(run_dir: str | os.PathLike[str], *, formats: Sequence[str] = ("md", "html"),
                  figures: bool = True, cost: str = "iterations") -> list[Path]:
    """Write ``report.<suffix>`` of each format into the run folder; return the paths.

    With ``figures`` (and matplotlib installed) the figures are drawn into
    ``<run>/figures/*.png`` first, for the formats that show them (md, html); their
    paths follow the reports' in the returned list.
    """
    fmts = _check_formats(formats)
    report = build_report(run_dir, figures=figures and any(f in ("md", "html") for f in fmts),
                          cost=cost)
    return save_reports(report, fmts)
