"""The report as one self-contained HTML file: figures embedded, no external resource."""

from __future__ import annotations

import base64
import html
from collections.abc import Iterable
from pathlib import Path

import pandas as pd

from ..plots import SavedFigure
from ..tables import Table
from .model import Report, headline, placed_figures

__all__ = ["render_html"]

_CSS = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 80em; color: #222; }
table { border-collapse: collapse; margin: 0.5em 0 1.5em; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.2em 0.6em; text-align: right; }
th { background: #f3f3f3; }
.partial { background: #fff3cd; border: 1px solid #e0c060; padding: 0.6em 1em; }
.note { font-size: 0.85em; color: #555; max-width: 60em; }
figure { margin: 1em 0 2em; } img { max-width: 100%; }
"""


def _html_table(table: Table) -> str:
    return table.display().to_html(index=False, escape=True, border=0)


def render_html(report: Report) -> str:
    e = html.escape
    parts = ["<!DOCTYPE html>", '<html lang="en">', "<head>", '<meta charset="utf-8">',
             f"<title>benchharness report: {e(report.run)}</title>",
             f"<style>{_CSS}</style>", "</head>", "<body>",
             f"<h1>benchharness report: {e(report.run)}</h1>"]
    if report.partial:
        parts.append(f'<p class="partial"><strong>{e(report.banner)}</strong></p>')
    parts.append(f"<p>{e(headline(report))}</p>")

    def figures(figs: Iterable[SavedFigure]) -> list[str]:
        out = []
        for fig in figs:
            data = base64.b64encode(Path(fig.path).read_bytes()).decode("ascii")
            out.append(f'<figure><img alt="{e(fig.title)}" src="data:image/png;base64,{data}">'
                       f"<figcaption>{e(fig.title)}</figcaption></figure>")
        return out

    if report.cells:
        parts += ["<h2>Summary per algorithm</h2>", _html_table(report.summary),
                  f'<p class="note">{e(report.summary.note)}</p>']
        parts += [f"<p><strong>Note.</strong> {e(c)}</p>" for c in report.caveats]
        by_section, rest = placed_figures(report)
        for section in report.sections:
            parts += [f"<h2>{e(section.heading)}</h2>", f"<p>{e(section.intro)}</p>"]
            for t in section.tables:
                parts += [f"<h3>{e(t.title)}</h3>", _html_table(t)]
                if t.note:
                    parts.append(f'<p class="note">{e(t.note)}</p>')
            parts += figures(by_section.get(section.heading, ()))
        if rest or report.notes:
            parts.append("<h2>Other figures</h2>")
        parts += [f"<p>{e(n)}</p>" for n in report.notes]
        parts += figures(rest)
    else:
        parts.append("<p>No finished cells yet.</p>")
    facts = pd.DataFrame(report.facts, columns=["", "value"])
    parts += ["<h2>Provenance</h2>",
              f"<details><summary>{len(report.facts)} facts: case, versions, machine, "
              "times</summary>", facts.to_html(index=False, escape=True, border=0),
              "</details>"]
    parts += ["</body>", "</html>"]
    return "\n".join(parts) + "\n"


