"""The report's model: what a report of a run shows, built once from the run folder.

:func:`build_report` reads the results (and the manifest) and makes a :class:`Report`: the
summary, the sections with their tables, the figures, the caveats, the provenance facts.
Each format's renderer (:mod:`.markdown`, :mod:`.html`, :mod:`.csv_`, :mod:`.latex`) spells
that model and computes nothing of its own.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from ..claims import claims_table
from ..costs import check_cost
from ..errors import InvalidRun
from ..plots import PLOTS_HINT, SavedFigure
from ..profiles import performance_profiles
from ..store import RunFolder, load, load_history
from ..tables import (
    Table,
    accuracy_tables,
    budget_tables,
    iteration_tables,
    summary_table,
    support_tables,
    tuned_table,
)
from ..vocabulary import TruthStatus

__all__ = ["Section", "Report", "build_report", "caveats", "placed_figures", "headline",
           "FIGURE_SECTIONS", "FIGURES_DIR"]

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


def headline(report: Report) -> str:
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
    from .. import plots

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


