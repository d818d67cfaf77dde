"""The report of a run: the aggregate tables and figures, as Markdown, HTML, CSV or LaTeX.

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

import base64
import html
import os
import re
import textwrap
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import pandas as pd

from .claims import claims_table
from .costs import check_cost
from .errors import InvalidParameter, InvalidRun
from .files import atomic_write_text
from .plots import PLOTS_HINT, SavedFigure
from .profiles import performance_profiles
from .store import RunFolder, load, load_history
from .tables import (
    Table,
    accuracy_tables,
    budget_tables,
    iteration_tables,
    summary_table,
    support_tables,
    tuned_table,
)
from .vocabulary import TruthStatus

__all__ = [
    "FORMATS",
    "SUFFIXES",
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
FIGURES_DIR = "figures"

_INTROS = {
    "accuracy": (
        "Rows α (τ = α·||A*y||∞), columns the noise level β: the median and the worst "
        "(largest) final relative error over seeds. The own truth is x_bp for methods "
        "that solve basis pursuit (GeLMA) and x_lasso(τ) for methods that solve LASSO(τ) "
        "(ISTA, FISTA). On noisy cells of a case with sigma, a table of the error to "
        "x_bpdn(σ), the exact BPDN solution at σ noise norms, has rows σ × α; so has the "
        "closest approach to it over the history (median min_err_x_bpdn, its iteration "
        "iter_min_err_x_bpdn, and the final error beside it): how near an early stop "
        "could have come."
    ),
    "iterations": (
        "The first iteration at which the error to the own truth is ≤ ε: the median over "
        "the seeds that reached ε, and the share of seeds that did (— where none did)."
    ),
    "budgets": (
        "Median error to x_true after B iterations (a run that stopped earlier counts "
        "with its final iterate; — when B > max_iter). With noisy data GeLMA's distance "
        "to x_true can grow again as it converges to the BP solution of the noisy y, so "
        "the final error alone misleads: the iteration count acts as a regularizer. "
        "'best budget' is the budget with the smallest median error ('last' counting "
        "as max_iter)."
    ),
    "support": (
        "Support recovery against x_true wherever x_true is planted (on the "
        "array-imaging family, the question of the paper's Fig. 4): missed entries "
        "(scatterers) and ghosts (entries above the threshold outside the true support)."
    ),
}


@dataclass(frozen=True)
class Section:
    """A heading, a sentence on how to read its tables, and the tables."""

    heading: str
    intro: str
    tables: tuple[Table, ...]


@dataclass(frozen=True)
class Report:
    """Everything a rendered report shows, before it is spelled in one format."""

    run: str
    run_dir: Path
    results: pd.DataFrame
    status: str
    partial: bool
    cells: int
    planned: int | None  # cells the run planned (manifest 'cells'), when known
    facts: tuple[tuple[str, str], ...]
    summary: Table
    sections: tuple[Section, ...]
    figures: tuple[SavedFigure, ...]
    notes: tuple[str, ...]
    caveats: tuple[str, ...] = ()  # facts of the data a reader needs before the numbers

    @property
    def tables(self) -> list[Table]:
        """Every table in the order the report shows them."""
        return [self.summary, *(t for s in self.sections for t in s.tables)]

    @property
    def banner(self) -> str:
        """The partial-run warning ('' for a complete run)."""
        if not self.partial:
            return ""
        of = f" of {self.planned} planned" if self.planned is not None else ""
        return (f"Partial run: the manifest status is '{self.status}'; this report covers "
                f"the {self.cells}{of} cells finished so far.")


#: Which section a figure illustrates, by the start of its file name (plots.write_figures);
#: a figure matching none goes to "Other figures", before the provenance.
FIGURE_SECTIONS: tuple[tuple[str, str], ...] = (
    ("error_vs_alpha", "Accuracy across τ and noise"),
    ("convergence", "Iterations to accuracy"),
    ("images", "Support recovery (array imaging)"),
    ("performance_profiles", "Performance profiles"),
)


def placed_figures(report: Report) -> tuple[dict[str, list[SavedFigure]], list[SavedFigure]]:
    """The report's figures by the heading of the section they illustrate, and the rest."""
    headings = {s.heading for s in report.sections}
    by_section: dict[str, list[SavedFigure]] = {}
    rest = []
    for fig in report.figures:
        heading = next((h for prefix, h in FIGURE_SECTIONS if fig.name.startswith(prefix)), None)
        if heading in headings:
            by_section.setdefault(str(heading), []).append(fig)
        else:
            rest.append(fig)
    return by_section, rest


def _headline(report: Report) -> str:
    facts = dict(report.facts)
    line = f"{facts.get('cells', report.cells)} cells, status {facts.get('status', '?')}"
    if "algorithms" in facts:
        line += f"; algorithms {facts['algorithms']}"
    return line + ". Provenance (case, versions, machine, times) at the end."


# -- building ------------------------------------------------------------------------------
def _counts(series: pd.Series) -> str:
    counts = series.astype(str).value_counts()
    return ", ".join(f"{k} {counts[k]}" for k in sorted(counts.index)) or "—"


def _scalar_facts(manifest: dict[str, Any]) -> list[tuple[str, str]]:
    """Short one-line scalars of the manifest (one level of nesting), sorted by key."""
    out = []
    flat: list[tuple[str, Any]] = []
    for key, value in manifest.items():
        if isinstance(value, dict):
            flat += [(f"{key}.{k}", v) for k, v in value.items()]
        else:
            flat.append((key, value))
    for key, value in sorted(flat):
        if key == "status" or not isinstance(value, (str, int, float, bool)):
            continue
        text = str(value)
        if "\n" in text or len(text) > 100:
            continue
        out.append((key, text))
    return out


def _manifest(folder: RunFolder) -> tuple[dict[str, Any], str]:
    try:
        manifest = folder.read_manifest()
    except InvalidRun:
        return {}, "no manifest"
    return manifest, str(manifest.get("status", "unknown"))


_CLAIMS_INTRO = ("Per family and method: whether it reached its own exact answer, and "
                 "whether it said so truthfully (a method that reports success while far "
                 "from the answer fails silently).")
_TUNED_INTRO = ("Every method at its default and at its best setting of the case's sweep, "
                "per instance family, so that none is judged by a poor default alone.")


def _sections(df: pd.DataFrame, cost: str = "iterations") -> tuple[Section, ...]:
    tuned = tuned_table(df)
    sections = [] if tuned is None else [
        Section("Defaults and tuned settings", _TUNED_INTRO, (tuned,))]
    sections += [
        Section("Accuracy across τ and noise", _INTROS["accuracy"],
                tuple(accuracy_tables(df))),
        Section("Iterations to accuracy", _INTROS["iterations"], tuple(iteration_tables(df))),
        Section("Accuracy at fixed iteration budgets", _INTROS["budgets"],
                tuple(budget_tables(df))),
    ]
    support = support_tables(df)
    if support:
        sections.append(Section("Support recovery", _INTROS["support"],
                                tuple(support)))
    claims = claims_table(df)
    if claims is not None:
        sections.append(Section("Claims of convergence", _CLAIMS_INTRO, (claims,)))
    sections.append(_profile_section(df, cost))
    return tuple(sections)


def _profile_section(df: pd.DataFrame, cost: str = "iterations") -> Section:
    """The performance profiles: which definition of a solver they use (or why there are
    none), and per ε and solver ρ(1), ρ(2), ρ(∞); the figure is among the figures."""
    profiles = performance_profiles(df, cost=cost)
    table = profiles.table()
    return Section("Performance profiles", profiles.description(),
                   (table,) if table is not None else ())


def _draw(df: pd.DataFrame, run_dir: Path,
          cost: str = "iterations") -> tuple[tuple[SavedFigure, ...], tuple[str, ...]]:
    from . import plots

    if not plots.available():
        return (), (f"Figures were not drawn: matplotlib is not installed ({PLOTS_HINT}).",)
    history = load_history(run_dir)
    saved = plots.write_figures(df, history, run_dir, run_dir / FIGURES_DIR, cost=cost)
    return tuple(saved), ()


def _names(values: pd.Series, most: int = 3) -> str:
    names = sorted({str(v) for v in values})
    more = f", and {len(names) - most} more" if len(names) > most else ""
    return ", ".join(names[:most]) + more


def caveats(df: pd.DataFrame) -> tuple[str, ...]:
    """Why some columns are empty: data on which basis pursuit has no solution, tall A."""
    if not len(df):
        return ()
    out = []
    bp = df[df["bp_status"].astype(str) == TruthStatus.INFEASIBLE]
    if len(bp):
        out.append(
            f"Basis pursuit is infeasible on {len(bp)} of {len(df)} cells (instances "
            f"{_names(bp['instance'])}): y is outside the range of A (measured or noisy "
            "data without its noise-free b), so A x = y has no solution and there is no "
            "x_bp. Their x_bp columns (err_x_bp, bp_gap, and err_own of the methods judged "
            "against x_bp, such as GeLMA) are empty; the LASSO truth and the x_true columns "
            "are unaffected.")
    trivial = df[(df["own_truth"].astype(str) == "x_lasso") & (df["alpha"] >= 1)]
    if len(trivial):
        which = ", ".join(f"{a} alpha={al:g}" for a, al in sorted(
            {(str(a), float(al)) for a, al in zip(trivial["algorithm"], trivial["alpha"],
                                                  strict=True)}))
        out.append(
            f"Trivial cells: {len(trivial)} cells solve LASSO at alpha >= 1 ({which}), where "
            "tau >= ||A* y||∞ makes x_lasso = 0: the method stops at once and counts as "
            "solved. Their success says nothing about the method; use alpha < 1.")
    tall = df[df["m"] >= df["n"]]
    if len(tall):
        out.append(
            f"A has at least as many rows as columns (m >= n) on {len(tall)} cells (instances "
            f"{_names(tall['instance'])}): basis pursuit reduces to A x = y, whose unique "
            "solution (A of full column rank, y in its range) is the BP truth.")
    return tuple(out)


def build_report(run_dir: str | os.PathLike[str], *, figures: bool = True,
                 cost: str = "iterations") -> Report:
    """Load a run folder and compute its tables (and draw its figures into ``figures/``);
    the summary and the performance profiles count ``cost`` (:data:`.costs.COSTS`)."""
    check_cost(cost)
    path = Path(run_dir)
    folder = RunFolder(path)
    df = load(path)
    manifest, status = _manifest(folder)
    partial = not folder.is_complete()
    planned = manifest.get("cells")
    planned = planned if isinstance(planned, int) and not isinstance(planned, bool) else None
    cells = str(len(df)) if planned in (None, len(df)) else f"{len(df)} of {planned} planned"
    facts = [("run", folder.name), ("status", status + (" (partial)" if partial else "")),
             ("cells", cells)]
    if len(df):
        facts += [("algorithms", ", ".join(sorted({str(a) for a in df["algorithm"]}))),
                  ("trace status", _counts(df["status"])),
                  ("truth status", _counts(df["truth_status"]))]
    facts += [(k, v) for k, v in _scalar_facts(manifest) if k not in ("run", "cells")]
    drawn: tuple[SavedFigure, ...] = ()
    notes: tuple[str, ...] = ()
    if figures and len(df):
        drawn, notes = _draw(df, path, cost)
    return Report(
        run=folder.name, run_dir=path, results=df, status=status, partial=partial, cells=len(df),
        planned=planned,
        facts=tuple(facts), summary=summary_table(df, cost=cost), sections=_sections(df, cost),
        figures=drawn, notes=notes, caveats=caveats(df),
    )


# -- Markdown ------------------------------------------------------------------------------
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


def _render_md(report: Report, relative_to: Path) -> str:
    """Summary first, then each section with the figures that illustrate it, the
    provenance last."""
    lines = [f"# benchharness report: {_md_escape(report.run)}", ""]
    if report.partial:
        lines += [f"> **{_md_escape(report.banner)}**", ""]
    lines += [_md_escape(_headline(report)), ""]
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


# -- HTML ----------------------------------------------------------------------------------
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


def _render_html(report: Report) -> str:
    e = html.escape
    parts = ["<!DOCTYPE html>", '<html lang="en">', "<head>", '<meta charset="utf-8">',
             f"<title>benchharness report: {e(report.run)}</title>",
             f"<style>{_CSS}</style>", "</head>", "<body>",
             f"<h1>benchharness report: {e(report.run)}</h1>"]
    if report.partial:
        parts.append(f'<p class="partial"><strong>{e(report.banner)}</strong></p>')
    parts.append(f"<p>{e(_headline(report))}</p>")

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


# -- CSV -----------------------------------------------------------------------------------
_CSV_COLUMNS = ["run", "complete", "table", "family", "instance", "algorithm", "eps", "beta",
                "alpha", "statistic", "value"]


def _render_csv(report: Report) -> str:
    parts = [t.long() for t in report.tables if len(t.data)]
    df = pd.concat(parts, ignore_index=True) if parts else pd.DataFrame()
    df = df.reindex(columns=_CSV_COLUMNS)
    df["run"] = report.run
    df["complete"] = not report.partial
    return df.to_csv(index=False)


# -- LaTeX ---------------------------------------------------------------------------------
_TEX_SPECIAL = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#",
                "_": r"\_", "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}",
                "^": r"\textasciicircum{}"}
_TEX_MATH = {"α": r"\alpha", "β": r"\beta", "ε": r"\varepsilon", "τ": r"\tau",
             "·": r"\cdot", "≤": r"\le", "≥": r"\ge", "∞": r"\infty", "×": r"\times",
             "ρ": r"\rho", "η": r"\eta", "λ": r"\lambda", "Δ": r"\Delta", "−": "-",
             # in text mode with the default OT1 font "|" prints as an em-dash, "<" as "¡"
             "‖": r"\|", "|": "|", "<": "<", ">": ">"}
#: Text characters without an ASCII spelling of their own.
_TEX_TEXT = {"—": "---", "–": "--", "’": "'", "‘": "`", "“": "``", "”": "''", "…": r"\dots{}"}
#: What a document needs to typeset the output of the LaTeX format (booktabs' rules).
LATEX_PACKAGES: tuple[str, ...] = ("booktabs",)


def _tex(text: str) -> str:
    """Escape text for LaTeX; Greek letters and symbols become math (adjacent ones merged)."""
    out: list[str] = []
    math: list[str] = []
    for ch in str(text).replace("||", "‖"):
        if ch in _TEX_MATH:
            math.append(_TEX_MATH[ch] + " ")
            continue
        if math:
            out.append("$" + "".join(math).rstrip() + "$")
            math = []
        if ch in _TEX_TEXT:
            out.append(_TEX_TEXT[ch])
        elif ch in _TEX_SPECIAL:
            out.append(_TEX_SPECIAL[ch])
        elif ord(ch) < 128:
            out.append(ch)
        else:  # anything else non-ASCII: its name, never a glyph pdflatex lacks
            out.append(rf"\texttt{{[U+{ord(ch):04X}]}}")
    if math:
        out.append("$" + "".join(math).rstrip() + "$")
    return "".join(out)


def _tex_table(table: Table, caption_prefix: str) -> str:
    shown = table.display()
    lines = [r"\begin{table}[htbp]", r"\centering", r"\small",
             rf"\caption{{{_tex(caption_prefix + table.title)}}}",
             rf"\begin{{tabular}}{{{'r' * shown.shape[1]}}}", r"\toprule",
             " & ".join(_tex(c) for c in shown.columns) + r" \\", r"\midrule"]
    lines += [" & ".join(_tex(v) for v in row) + r" \\" for row in shown.itertuples(index=False)]
    lines += [r"\bottomrule", r"\end{tabular}"]
    if table.note:
        lines.append(rf"\par\footnotesize {_tex(table.note)}")
    lines.append(r"\end{table}")
    return "\n".join(lines)


def _render_latex(report: Report) -> str:
    packages = "".join(rf"\usepackage{{{p}}}" for p in LATEX_PACKAGES)
    lines = [f"% benchharness report: {report.run}: tables only, ASCII, for a document with "
             f"{packages} (any font encoding)"]
    if report.partial:
        lines.append(f"% {report.banner}")
    prefix = "(partial run) " if report.partial else ""
    lines += ["", *(_tex_table(t, prefix) + "\n" for t in report.tables if len(t.data))]
    return "\n".join(lines)


# -- entry points --------------------------------------------------------------------------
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
        return _render_md(report, Path(relative_to) if relative_to else report.run_dir)
    if fmt == "html":
        return _render_html(report)
    if fmt == "csv":
        return _render_csv(report)
    return _render_latex(report)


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
