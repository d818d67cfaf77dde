"""``report RUN_DIR``: a run's tables and figures as Markdown, HTML, CSV or LaTeX.

Without ``--out`` the report goes into the run folder, as ``run`` writes it at its end:
``report.md`` and ``report.html`` with ``figures/*.png`` (or only ``report.<suffix>`` of
``--format``); the terminal gets the per-algorithm summary and the paths written.
With ``--out FILE`` one format is written to FILE (``--format``, else FILE's suffix);
``--out -`` prints it to stdout. Figures are always drawn into ``RUN_DIR/figures``;
Markdown written elsewhere links them relative to where it is. A partial run (still
going, or interrupted) is reported from its finished cells, with a note on stderr.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..costs import COSTS, DEFAULT_COST
from ..errors import InvalidParameter
from ..files import atomic_write_text
from ..report import (
    FORMATS,
    SUFFIXES,
    Report,
    build_report,
    render,
    save_reports,
    summary_screen,
)
from .text import plain

_BY_SUFFIX = {".md": "md", ".markdown": "md", ".html": "html", ".htm": "html", ".csv": "csv",
              ".tex": "latex"}
_WITH_FIGURES = ("md", "html")


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "report",
        help="write a run's tables and figures (Markdown, HTML, CSV, LaTeX)",
        description=plain((__doc__ or "").split("\n\n", 1)[-1]),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("run_dir", metavar="RUN_DIR", type=Path, help="the run folder")
    p.add_argument("--format", choices=FORMATS, default=None,
                   help="one format only (default: md and html into the run folder; with "
                   "--out, from its suffix)")
    p.add_argument("--out", metavar="FILE", default=None,
                   help="write the report to FILE instead of the run folder ('-': stdout)")
    p.add_argument("--no-figures", action="store_true", help="tables only, draw no figures")
    p.add_argument("--cost", choices=COSTS, default=DEFAULT_COST,
                   help="what the summary and the performance profiles count: products of A "
                   "and A* (default), iterations or seconds")
    p.set_defaults(func=run)


def _out_format(out: str, given: str | None) -> str:
    if given is not None:
        return given
    if out == "-":
        return "md"
    fmt = _BY_SUFFIX.get(Path(out).suffix.lower())
    if fmt is None:
        raise InvalidParameter(
            f"cannot tell the report format from {out!r}; give --format "
            f"({', '.join(FORMATS)}) or a suffix ({', '.join(SUFFIXES.values())})"
        )
    return fmt


def _notes(report: Report) -> None:
    for text in (report.banner, *report.notes):
        if text:
            print(f"note: {text}", file=sys.stderr)


def run(args: argparse.Namespace) -> int:
    if args.out is None:
        formats = (args.format,) if args.format else _WITH_FIGURES
    else:
        formats = (_out_format(args.out, args.format),)
    draw = not args.no_figures and any(f in _WITH_FIGURES for f in formats)
    report = build_report(args.run_dir, figures=draw, cost=args.cost)
    _notes(report)
    if args.out is None:
        paths = save_reports(report, formats)
        print(summary_screen(report.results, details=str(Path(args.run_dir) / "report.md"),
                             cost=args.cost))
        for path in paths:
            print(f"wrote {path}")
        return 0
    if args.out == "-":
        sys.stdout.write(render(report, formats[0], relative_to=Path.cwd()))
        return 0
    out = Path(args.out)
    atomic_write_text(out, render(report, formats[0], relative_to=out.resolve().parent))
    print(f"wrote {out}")
    return 0
