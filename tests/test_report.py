"""Report tables from a hand-built run folder whose aggregates are worked out by hand."""

from __future__ import annotations

import html
import io
import math
import re
import sys
from dataclasses import replace
from html.parser import HTMLParser

import numpy as np
import pandas as pd
import pytest

import benchharness as bh
from benchharness import profiles, tables
from benchharness.errors import InvalidParameter
from benchharness.plots import SavedFigure
from benchharness.report import (
    build_report,
    render,
    summary_markdown,
    summary_screen,
    write_reports,
)
from benchharness.schema import BUDGETS, EPSILONS, budget_col, iters_own_col
from benchharness.store import RunFolder, results_frame

from .tolerances import TOL

NAN = math.nan
INSTANCE = "gaussian[m=20,n=50]"
MAX_ITER = 990  # so that a penalized count is 990 + shift 10 = 1000

# gelma cells: (alpha, beta) -> per seed 0, 1, 2: err_own, err_x_true, how many of
# EPSILONS were reached (a prefix), solved, iterations, seconds_algorithm.
GELMA = {
    (2.0, 0.0): [(1e-3, 2e-3, 2, False, 990, 7e-3), (4e-3, 5e-3, 3, False, 990, 7e-3),
                 (2e-3, 3e-3, 2, False, 990, 7e-3)],
    (2.0, 0.05): [(3e-2, 0.1, 2, False, 990, 7e-3), (1e-2, 0.3, 2, False, 990, 7e-3),
                  (2e-2, 0.2, 2, False, 99, 0.7e-3)],  # diverged after 99 iterations
    (20.0, 0.0): [(1e-8, 1e-7, 5, True, 90, 1e-3), (3e-8, 1e-7, 4, True, 90, 1e-3),
                  (2e-8, 4e-7, 4, True, 90, 1e-3)],
    (20.0, 0.05): [(5e-3, 0.05, 2, False, 990, 7e-3), (NAN, 0.04, 2, False, 990, 7e-3),
                   (1e-3, 0.06, 2, False, 990, 7e-3)],
}
# err_true_at_100 / _300 for (2, 0.05), per seed; other cells get 10x and 2x err_x_true.
AT_BUDGETS = {(2.0, 0.05): [(0.05, 0.08), (0.04, 0.1), (0.06, 0.09)]}
# fista: alpha 0.01, beta 0, seeds 0 and 1, both solved.
FISTA = [(1e-6, 1e-2, 3, True, 30, 1e-3), (2e-6, 2e-2, 4, True, 70, 3e-3)]


def _iters(seed: int, depth: int) -> dict[str, float]:
    base = 50 + 10 * seed
    return {iters_own_col(e): float(base * (k + 1)) if k < depth else NAN
            for k, e in enumerate(EPSILONS)}


def _row(make_row, i, algorithm, alpha, beta, seed, values, at=None):
    err_own, err_true, depth, solved, iterations, seconds = values
    at100, at300 = at if at is not None else (10 * err_true, 2 * err_true)
    budgets = {budget_col(b): NAN for b in BUDGETS}
    budgets |= {budget_col(100): at100, budget_col(300): at300}
    return make_row(
        cell_id=f"c{i:02d}", run="hand-run", instance=INSTANCE, algorithm=algorithm,
        own_truth="x_bp" if algorithm == "gelma" else "x_lasso", alpha=alpha, beta=beta,
        seed=seed, err_own=err_own, err_own_inf=err_own, err_x_true=err_true, solved=solved,
        iterations=iterations, max_iter=MAX_ITER, seconds_algorithm=seconds,
        seconds_per_iter=seconds / iterations,
        status="converged" if solved else ("diverged" if iterations < MAX_ITER else "max_iter"),
        **_iters(seed, depth), **budgets,
    )


def _history(n: int) -> pd.DataFrame:
    k = np.arange(1, n + 1)
    return pd.DataFrame({"iteration": k, "err_x_true": 0.5 ** k, "err_x_bp": 0.4 ** k,
                         "err_x_lasso": NAN, "err_own": 0.4 ** k, "residual": 0.1 / k,
                         "objective": 1.0 + 1.0 / k, "support_size": np.full(n, 5)})


def hand_rows(make_row) -> list[dict]:
    rows = []
    for (alpha, beta), seeds in GELMA.items():
        for seed, values in enumerate(seeds):
            at = AT_BUDGETS.get((alpha, beta), [None] * 3)[seed]
            rows.append(_row(make_row, len(rows), "gelma", alpha, beta, seed, values, at))
    for seed, values in enumerate(FISTA):
        rows.append(_row(make_row, len(rows), "fista", 0.01, 0.0, seed, values))
    return rows


def write_run(path, rows, *, status="complete", history=True, planned=None) -> RunFolder:
    run = RunFolder(path)
    manifest = {"case": "hand", "cells": planned if planned is not None else len(rows)}
    run.write_manifest({**manifest, "status": "running"})
    for r in rows:
        run.write_cell(r, _history(6) if history else None)
    if status == "complete":
        run.finalize()
    run.write_manifest({**manifest, "status": status})
    return run


@pytest.fixture
def hand_run(tmp_path, make_row):
    """The hand-built run, without histories (the tables do not read them)."""
    return write_run(tmp_path / "hand-run", hand_rows(make_row), history=False)


def _table(found, name, algorithm):
    (t,) = [t for t in found if t.name == name and t.context["algorithm"] == algorithm]
    return t


def _beta_columns(stats):
    return pd.MultiIndex.from_tuples([(b, s) for b in (0.0, 0.05) for s in stats],
                                     names=["beta", "statistic"])


# -- the pivot tables, by hand ---------------------------------------------------------------
def test_accuracy_tables_median_and_worst_over_seeds(hand_run):
    found = tables.accuracy_tables(bh.load(hand_run.path))
    own = _table(found, "accuracy_err_own", "gelma").data
    expected = pd.DataFrame(
        [[2e-3, 4e-3, 2e-2, 3e-2],
         [2e-8, 3e-8, 3e-3, 5e-3]],  # the NaN of seed 1 is left out: median of 5e-3, 1e-3
        index=pd.Index([2.0, 20.0], name="alpha"), columns=_beta_columns(["median", "worst"]),
    )
    pd.testing.assert_frame_equal(own, expected, check_exact=False, rtol=TOL["hand"])
    true = _table(found, "accuracy_err_x_true", "gelma").data
    expected_true = pd.DataFrame([[3e-3, 5e-3, 0.2, 0.3], [1e-7, 4e-7, 0.05, 0.06]],
                                 index=expected.index, columns=expected.columns)
    pd.testing.assert_frame_equal(true, expected_true, check_exact=False, rtol=TOL["hand"])
    fista = _table(found, "accuracy_err_own", "fista").data
    assert fista.loc[0.01, (0.0, "median")] == pytest.approx(1.5e-6, rel=TOL["hand"])
    assert fista.loc[0.01, (0.0, "worst")] == 2e-6


def test_iteration_table_median_of_reached_and_share(hand_run):
    t = _table(tables.iteration_tables(bh.load(hand_run.path)), "iterations", "gelma").data
    # eps 1e-2: every seed reached it at 50, 60, 70 -> median 60
    assert list(t.loc[(1e-2, 2.0)]) == [60.0, 1.0, 60.0, 1.0]
    # eps 1e-4 at alpha 2, beta 0: only seed 1 (at 3 * 60)
    row = t.loc[(1e-4, 2.0)]
    assert row[(0.0, "median")] == 180.0
    assert row[(0.0, "reached")] == pytest.approx(1 / 3)
    assert math.isnan(row[(0.05, "median")]) and row[(0.05, "reached")] == 0.0
    # eps 1e-4 at alpha 20, beta 0: seeds at 150, 180, 210
    assert t.loc[(1e-4, 20.0), (0.0, "median")] == 180.0
    assert t.loc[(1e-4, 20.0), (0.0, "reached")] == 1.0
    # eps 1e-8: only seed 0 at alpha 20 (5 * 50)
    assert t.loc[(1e-8, 20.0), (0.0, "median")] == 250.0
    assert t.loc[(1e-8, 20.0), (0.0, "reached")] == pytest.approx(1 / 3)
    assert list(t.index.get_level_values("eps").unique()) == list(EPSILONS)


def test_budget_table_and_best_budget(hand_run):
    t = _table(tables.budget_tables(bh.load(hand_run.path)), "budgets", "gelma").data
    noisy = t.loc[(0.05, 2.0)]
    assert noisy["at 100"] == 0.05 and noisy["at 300"] == 0.09 and noisy["last"] == 0.2
    assert math.isnan(noisy["at 1000"]) and math.isnan(noisy["at 3000"])  # > max_iter
    assert noisy["best budget"] == 100  # the error grows again after 100 iterations
    clean = t.loc[(0.0, 20.0)]
    assert clean["at 100"] == pytest.approx(1e-6) and clean["last"] == pytest.approx(1e-7)
    assert clean["best budget"] == MAX_ITER  # 'last' counts as max_iter
    assert list(t.index) == [(0.0, 2.0), (0.0, 20.0), (0.05, 2.0), (0.05, 20.0)]


def test_summary_success_rates_and_shifted_geomeans(hand_run):
    s = tables.summary_table(bh.load(hand_run.path), cost="iterations").data
    assert list(s.index) == ["fista", "gelma"]
    g = s.loc["gelma"]
    assert g["cells"] == 12
    assert g["solved"] == pytest.approx(3 / 12)
    reached = [g[f"reached {e:.0e}"] for e in EPSILONS]
    assert reached == pytest.approx([1.0, 1.0, 4 / 12, 3 / 12, 1 / 12])
    # 3 solved cells at 90 iterations (+10 = 100), 9 unsolved counted at max_iter (+10 = 1000)
    assert g["iterations (sgm)"] == pytest.approx((100**3 * 1000**9) ** (1 / 12) - 10)
    # seconds + 1 ms: solved 2 ms; unsolved 8 ms, the diverged one at 0.7 ms * 990 / 99 = 7 ms
    assert g["seconds (sgm)"] == pytest.approx((2e-3**3 * 8e-3**9) ** (1 / 12) - 1e-3)
    f = s.loc["fista"]
    assert f["solved"] == 1.0
    assert [f[f"reached {e:.0e}"] for e in EPSILONS] == [1.0, 1.0, 1.0, 0.5, 0.0]
    assert f["iterations (sgm)"] == pytest.approx(math.sqrt(40 * 80) - 10)
    assert f["seconds (sgm)"] == pytest.approx(math.sqrt(2e-3 * 4e-3) - 1e-3)


def test_support_table_for_array_imaging(tmp_path, make_row):
    cells = {  # alpha -> per seed (missed, ghosts)
        2.0: [(1, 2), (0, 4)],
        20.0: [(0, 0), (0, 1)],
    }
    rows = [
        make_row(cell_id=f"a{alpha:g}-{seed}", family="array_imaging",
                 instance="array_imaging[grid=41]", n=1681, alpha=alpha, beta=0.1, seed=seed,
                 missed=m, ghosts=gh, found=4 - m, true_support=4, exact_support=m == gh == 0)
        for alpha, seeds in cells.items() for seed, (m, gh) in enumerate(seeds)
    ]
    rows.append(make_row(cell_id="g0"))  # a gaussian cell: a table of its own
    rows.append(make_row(cell_id="h0", family="from_file", instance="from_file[f]",
                         has_x_true=False, true_support=None, found=None, missed=None,
                         ghosts=None, exact_support=None))  # no x_true: no support table
    df = bh.load(write_run(tmp_path / "img", rows).path)
    assert [t.context["family"] for t in tables.support_tables(df)] == ["array_imaging",
                                                                       "gaussian"]
    (t,) = tables.support_tables(df, families=["array_imaging"])
    expected = pd.DataFrame(
        [[0.5, 3.0, 0.0], [0.0, 0.5, 0.5]], index=pd.Index([2.0, 20.0], name="alpha"),
        columns=pd.MultiIndex.from_tuples([(0.1, "missed"), (0.1, "ghosts"), (0.1, "exact")],
                                          names=["beta", "statistic"]),
    )
    pd.testing.assert_frame_equal(t.data, expected)
    assert "4 nonzeros" in t.note and "0.001" in t.note


def test_performance_ratios(tmp_path, make_row):
    col = iters_own_col(1e-4)
    rows = [
        make_row(cell_id="a1", algorithm="a", seed=1, **{col: 100.0}),
        make_row(cell_id="b1", algorithm="b", seed=1, **{col: 200.0}),
        make_row(cell_id="a2", algorithm="a", seed=2, **{col: NAN}),
        make_row(cell_id="b2", algorithm="b", seed=2, **{col: 50.0}),
        make_row(cell_id="a3", algorithm="a", seed=3, **{col: NAN}),
        make_row(cell_id="b3", algorithm="b", seed=3, **{col: NAN}),
        make_row(cell_id="a4", algorithm="a", seed=4, **{col: 10.0}),  # b did not run it
    ]
    r = profiles.performance_ratios(bh.load(write_run(tmp_path / "p", rows).path), 1e-4)
    assert list(r.columns) == ["a", "b"]
    assert r.to_numpy().tolist() == [[1.0, 2.0], [math.inf, 1.0], [math.inf, math.inf]]


def test_summary_states_its_shifts(hand_run):
    note = tables.summary_table(bh.load(hand_run.path)).note
    assert "shift 10 iterations and 0.001 s" in note


# -- rendering -------------------------------------------------------------------------------
def _parse_markdown_tables(text: str) -> list[list[list[str]]]:
    """Every pipe table of ``text``: rows of cells, header first, separator dropped."""
    found, current = [], []
    for line in text.splitlines() + [""]:
        if line.startswith("|"):
            cells = [c.strip() for c in re.split(r"(?<!\\)\|", line.strip())[1:-1]]
            if not all(re.fullmatch(r":?-+:?", c) for c in cells):
                current.append(cells)
        elif current:
            found.append(current)
            current = []
    return found


def _number(cell: str) -> float:
    if cell == tables.MISSING:
        return NAN
    if cell.endswith("%"):
        return float(cell[:-1]) / 100
    return float(cell)


def test_markdown_tables_parse_back_to_the_same_numbers(hand_run):
    report = build_report(hand_run.path, figures=False)
    parsed = _parse_markdown_tables(render(report, "md"))[:-1]  # the last: the provenance
    assert len(parsed) == len(report.tables)
    for table, rows in zip(report.tables, parsed, strict=True):
        header, body = rows[0], rows[1:]
        keys = len(table.data.index.names)
        assert header[keys:] == table.column_labels()
        assert len(body) == len(table.data)
        for cells, (index, values) in zip(body, table.data.iterrows(), strict=True):
            index = index if isinstance(index, tuple) else (index,)
            for cell, key in zip(cells[:keys], index, strict=True):
                if isinstance(key, str):  # algorithm names (summary, profile)
                    assert cell == key
                else:  # a key is printed with %g (6 digits); the hand run's have fewer
                    assert float(cell) == pytest.approx(key, rel=1e-9)
            shown = np.array([_number(c) for c in cells[keys:]])
            want = values.to_numpy(dtype=float)
            assert np.array_equal(np.isnan(shown), np.isnan(want)), table.title
            ok = ~np.isnan(want)
            # printed to about 3 significant digits (tables.format_value: %.2e, %.3g, %.2f)
            np.testing.assert_allclose(shown[ok], want[ok], rtol=6e-3, err_msg=table.title)


def test_csv_has_every_number_at_full_precision(hand_run):
    write_reports(hand_run.path, formats=("csv",))
    df = pd.read_csv(hand_run.path / "report.csv")
    sel = df[(df["table"] == "accuracy_err_own") & (df["algorithm"] == "gelma")
             & (df["alpha"] == 20.0) & (df["beta"] == 0.05) & (df["statistic"] == "median")]
    assert sel["value"].tolist() == [pytest.approx(3e-3, rel=TOL["ulp"])]
    summary = df[(df["table"] == "summary") & (df["algorithm"] == "gelma")]
    assert summary.set_index("statistic").loc["solved", "value"] == 0.25
    assert set(df["complete"]) == {True}
    report = build_report(hand_run.path, figures=False)
    assert len(df) == sum(t.data.size for t in report.tables)


def test_latex_has_one_tabular_per_table(hand_run):
    report = build_report(hand_run.path, figures=False)
    tex = render(report, "latex")
    assert tex.count(r"\begin{tabular}") == len(report.tables)
    assert r"err\_own" in tex and r"$\alpha$" in tex and r"$\le \varepsilon$" in tex
    body = [line for line in tex.splitlines() if not line.startswith("%")]
    assert not [line for line in body if re.search(r"(?<!\\)[%_#]", line)]  # all escaped


class _Links(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.urls: list[str] = []
        self.tags: set[str] = set()

    def handle_starttag(self, tag, attrs):
        self.tags.add(tag)
        self.urls += [v or "" for k, v in attrs if k in ("src", "href", "srcset", "data")]


def test_html_is_one_self_contained_file(hand_run):
    paths = write_reports(hand_run.path, formats=("html",), figures=False)
    assert paths == [hand_run.path / "report.html"]
    text = paths[0].read_text()
    links = _Links()
    links.feed(text)
    assert not {"link", "script", "iframe"} & links.tags
    assert all(u.startswith("data:") for u in links.urls), links.urls
    assert not re.search(r"(src|href)\s*=\s*[\"']?\s*(https?:)?//", text)
    assert "Summary per algorithm" in text and "<table" in text


def test_html_embeds_figures_and_markdown_links_them(tmp_path, make_row):
    pytest.importorskip("matplotlib")
    run = write_run(tmp_path / "hand-run", hand_rows(make_row))
    paths = write_reports(run.path, formats=("md", "html"))
    pngs = [p for p in paths if p.suffix == ".png"]
    assert {p.name for p in pngs} == {
        "convergence_gaussian_m=20_n=50__beta0.png", "convergence_gaussian_m=20_n=50__beta0.05.png",
        "error_vs_alpha_gaussian_m=20_n=50.png",
        "performance_profiles.png",  # per (algorithm, α): gelma and fista share no α
    }
    assert all(p.parent == run.path / "figures" for p in pngs)
    text = (run.path / "report.html").read_text()
    assert text.count('src="data:image/png;base64,iVBOR') == len(pngs)
    links = _Links()
    links.feed(text)
    assert all(u.startswith("data:image/png;base64,") for u in links.urls)
    md = (run.path / "report.md").read_text()
    for p in pngs:
        assert f"](figures/{p.name})" in md
    # Markdown written elsewhere links the run's figures relative to where it is
    report = replace(build_report(run.path, figures=False),
                     figures=tuple(SavedFigure(p.name, p.stem, p) for p in pngs))
    md = render(report, "md", relative_to=tmp_path / "docs")
    assert f"](../hand-run/figures/{pngs[0].name})" in md


def test_without_matplotlib_tables_are_written_and_the_report_says_how(hand_run, monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib -> ImportError
    paths = write_reports(hand_run.path)
    assert [p.name for p in paths] == ["report.md", "report.html"]
    md = (hand_run.path / "report.md").read_text()
    assert "pip install matplotlib" in md
    assert "## Accuracy across τ and noise" in md
    assert not (hand_run.path / "figures").exists()


@pytest.mark.parametrize("status", ["running", "interrupted"])
def test_partial_run_report_says_partial(tmp_path, make_row, status):
    rows = hand_rows(make_row)
    run = write_run(tmp_path / "part", rows[:5], status=status, planned=len(rows))
    report = build_report(run.path, figures=False)
    assert report.partial and report.cells == 5
    for fmt in ("md", "html", "latex"):
        text = html.unescape(render(report, fmt))
        assert f"Partial run: the manifest status is '{status}'" in text, fmt
        assert "the 5 of 14 planned cells finished so far" in text, fmt
    assert ("cells", "5 of 14 planned") in report.facts
    assert set(pd.read_csv(io.StringIO(render(report, "csv")))["complete"]) == {False}
    complete = build_report(write_run(tmp_path / "full", rows).path, figures=False)
    assert not complete.partial and "Partial run" not in render(complete, "md")


def test_partial_run_without_cells(tmp_path):
    run = RunFolder(tmp_path / "fresh")
    run.write_manifest({"status": "running"})
    report = build_report(run.path)
    md = render(report, "md")
    assert "Partial run" in md and "No finished cells yet." in md
    assert summary_markdown(bh.load(run.path)) == "no finished cells\n"


def test_summary_markdown_is_the_summary_table(hand_run):
    text = summary_markdown(bh.load(hand_run.path))
    parsed = _parse_markdown_tables(text)
    assert len(parsed) == 1
    header, *body = parsed[0]
    assert header[:3] == ["algorithm", "cells", "solved"]
    assert [r[0] for r in body] == ["fista", "gelma"]
    assert body[1][2] == "25%"
    assert "shift 10 iterations and 0.001 s" in text


def test_unknown_format_is_refused(hand_run):
    with pytest.raises(InvalidParameter, match="unknown report format 'pdf'"):
        write_reports(hand_run.path, formats=("md", "pdf"))


# -- performance profiles in the report -----------------------------------------------------
def test_report_says_the_profile_is_per_algorithm_alpha_for_disjoint_grids(hand_run):
    # gelma at α 2, 20 and fista at 0.01: no α shared. Problems (seed, β) all three ran:
    # seeds 0 and 1 at β = 0. At 1e-4: seed 0 fista 150, gelma 2 never, gelma 20 150;
    # seed 1 all at 180 -> gelma α=2 is best on one of two problems.
    report = build_report(hand_run.path, figures=False)
    (section,) = [s for s in report.sections if s.heading == "Performance profiles"]
    assert section.intro.startswith("Here a solver is an (algorithm, α) pair and a problem a "
                                    "(family, instance, seed, β) that every pair ran, because "
                                    "no α was run by every algorithm (fista: 0.01; gelma: 2, "
                                    "20): 2 problems.")
    assert "4 problems that not every solver ran are left out" in section.intro
    (table,) = section.tables
    assert table.data.loc[(1e-4, "gelma", 2.0)].tolist() == [0.5, 0.5, 0.5]
    assert table.data.loc[(1e-4, "gelma", 20.0)].tolist() == [1.0, 1.0, 1.0]
    assert table.data.loc[(1e-6, "fista", 0.01)].tolist() == [0.5, 0.5, 0.5]
    md = render(report, "md")
    assert "## Performance profiles\n\nHere a solver is an (algorithm, α) pair" in md
    assert "### Performance profile summary (a solver is an (algorithm, α) pair)" in md
    assert "a solver is an (algorithm, α) pair" in html.unescape(render(report, "html"))
    tex = render(report, "latex")
    assert r"best $\rho$(1)" in tex and "ρ" not in tex
    csv = pd.read_csv(io.StringIO(render(report, "csv")))
    prof = csv[csv["table"] == "profile"].set_index(["eps", "algorithm", "alpha", "statistic"])
    assert prof.loc[(1e-4, "gelma", 2.0, "best"), "value"] == 0.5
    assert len(prof) == 3 * 3 * 3  # ε x solvers x statistics


def test_report_keeps_algorithm_solvers_when_every_algorithm_ran_the_alpha(tmp_path, make_row):
    rows = [make_row(cell_id=f"{a}{s}", algorithm=a, alpha=2.0, seed=s,
                     own_truth="x_bp" if a == "gelma" else "x_lasso")
            for a in ("gelma", "fista") for s in (0, 1)]
    report = build_report(write_run(tmp_path / "same", rows).path, figures=False)
    (section,) = [s for s in report.sections if s.heading == "Performance profiles"]
    assert section.intro.startswith(
        "Here a solver is an algorithm and a problem a (family, instance, seed, β, α) that "
        "every algorithm ran (their α grids overlap): 2 problems, at α = 2.")
    assert list(section.tables[0].data.index.names) == ["eps", "algorithm"]


def test_report_says_why_it_has_no_profile(tmp_path, make_row):
    pytest.importorskip("matplotlib")
    rows = [make_row(cell_id=f"g{a:g}", alpha=a) for a in (2.0, 20.0)]
    run = write_run(tmp_path / "one", rows)
    paths = write_reports(run.path, formats=("md", "html"))
    assert "performance_profiles.png" not in {p.name for p in paths}
    why = ("No performance profile: only one algorithm ran (gelma), and a profile compares "
           "algorithms (the iteration tables compare its α).")
    assert f"## Performance profiles\n\n{why}\n" in (run.path / "report.md").read_text()
    assert why in html.unescape((run.path / "report.html").read_text())


def test_summary_median_bp_gap_ignores_missing_bounds(tmp_path, make_row):
    gaps = {"gelma": [0.1, 0.3, math.nan, 0.2], "fista": [math.nan, math.nan]}
    rows = [make_row(cell_id=f"{alg}-{i}", algorithm=alg, bp_gap=gap)
            for alg, values in gaps.items() for i, gap in enumerate(values)]
    s = tables.summary_table(bh.load(write_run(tmp_path / "gap", rows).path)).data
    assert s.loc["gelma", "bp gap (median)"] == pytest.approx(0.2)
    assert math.isnan(s.loc["fista", "bp gap (median)"])


# -- the terminal gets 80 columns; the report gets the whole table (issue 15.4) ---------------
def test_summary_on_screen_fits_80_columns_and_leaves_the_note_to_the_report(hand_run):
    df = bh.load(hand_run.path)
    wide = summary_markdown(df)
    assert max(map(len, wide.splitlines())) > 80  # the report's table and note, as before
    screen = summary_screen(df, details="RUN/report.md")
    assert max(map(len, screen.splitlines())) <= 80
    assert "solved" in screen and "iters (sgm)" in screen and "≤1e-06" in screen
    assert "qpbenchmark" not in screen  # the long note is the report's
    assert screen.rstrip().endswith("RUN/report.md")
    narrow = summary_screen(df, width=50)
    assert max(map(len, narrow.splitlines())) <= 50 and "iters (sgm)" not in narrow


def test_best_budget_is_judged_at_the_printed_precision_and_ties_say_so(make_row):
    """Issue 15.13: 1.2300e-3 vs 1.2301e-3 both print 1.23e-03: a tie, not a best."""
    row = dict(max_iter=1000, iterations=1000, err_x_true=5e-3,
               err_true_at_100=2e-2, err_true_at_300=1.2301e-3, err_true_at_1000=1.2300e-3,
               err_true_at_3000=math.nan)
    df = results_frame([make_row(cell_id="c0", **row)])
    (table,) = tables.budget_tables(df)
    best = table.data.iloc[0]
    assert best["tied"] == 2 and best["best budget"] == 300  # not 1000, by 1e-7
    clear = results_frame([make_row(cell_id="c0", **{**row, "err_true_at_1000": 1.1e-3})])
    (table,) = tables.budget_tables(clear)
    assert table.data.iloc[0]["tied"] == 1 and table.data.iloc[0]["best budget"] == 1000
    assert "tied" in table.column_labels() and "a tie" in table.note


# -- layout: results first, figures by their tables, provenance last (issue 15.6) ------------
def test_report_opens_with_results_and_ends_with_provenance(hand_run, tmp_path):
    report = build_report(hand_run.path, figures=False)
    names = ["error_vs_alpha_x.png", "convergence_x_beta0.png", "performance_profiles.png",
             "other.png"]
    figs = []
    for name in names:
        (tmp_path / name).write_bytes(b"\x89PNG\r\n\x1a\n")
        figs.append(SavedFigure(name, name.removesuffix(".png"), tmp_path / name))
    report = replace(report, figures=tuple(figs))
    md = render(report, "md", relative_to=tmp_path)
    heads = [line for line in md.splitlines() if line.startswith("## ")]
    assert heads[0] == "## Summary per algorithm" and heads[-1] == "## Provenance"
    assert heads[1:3] == ["## Accuracy across τ and noise", "## Iterations to accuracy"]
    assert md.index("## Summary per algorithm") < md.index("| case ")  # facts at the end

    def section(text, heading):
        start = text.index(heading)
        return text[start:text.index("\n## ", start + 1)]

    assert "error_vs_alpha_x.png" in section(md, "## Accuracy across τ and noise")
    assert "convergence_x_beta0.png" in section(md, "## Iterations to accuracy")
    assert "performance_profiles.png" in section(md, "## Performance profiles")
    assert "other.png" in section(md, "## Other figures")
    page = render(report, "html")
    assert page.index("<h2>Summary per algorithm</h2>") < page.index("<h2>Provenance</h2>")
    details = page[page.index("<h2>Provenance</h2>"):]
    assert details.split("\n")[1].startswith("<details><summary>") and "</details>" in details
    assert page.index("<h2>Provenance</h2>") > page.rindex("<figure>")


# -- LaTeX: escaped for a plain article with the packages it states (issue 15.8) -------------
def _latex_document(body: str) -> str:
    from benchharness.report import LATEX_PACKAGES

    uses = "".join(rf"\usepackage{{{p}}}" for p in LATEX_PACKAGES)
    return rf"\documentclass{{article}}{uses}\begin{{document}}{body}\end{{document}}"


def test_latex_is_ascii_with_bars_and_comparisons_in_math_mode(hand_run):
    tex = render(build_report(hand_run.path, figures=False), "latex")
    assert tex.isascii()
    assert r"$\|$x - x*$\|$" in tex and "$<$" in tex  # the summary note's ||x|| and <
    text_mode = re.sub(r"(?<!\\)\$[^$]*(?<!\\)\$", "", tex)  # drop the math segments
    text_mode = "\n".join(line for line in text_mode.splitlines() if not line.startswith("%"))
    for glyph in "|<>":  # OT1 prints these as an em-dash, ¡ and ¿ in text mode
        assert glyph not in text_mode, glyph
    assert r"\usepackage{booktabs}" in tex.splitlines()[0]


#: LaTeX engines a report may be compiled with, tried in this order, with their arguments
LATEX_ENGINES = {
    "pdflatex": ["-interaction=nonstopmode", "-halt-on-error"],
    "lualatex": ["-interaction=nonstopmode", "-halt-on-error"],
    "xelatex": ["-interaction=nonstopmode", "-halt-on-error"],
    "tectonic": ["--chatter", "minimal"],
}


def test_latex_compiles_with_the_engine_present(hand_run, tmp_path, record_property):
    """Compiled by the first engine on PATH (its name is recorded with the result); with
    none the test is skipped and says so in the summary (-ra): CI installs no TeX, so
    there the text tests above are what holds the LaTeX to a plain article."""
    import shutil
    import subprocess

    engine = next((e for e in LATEX_ENGINES if shutil.which(e)), None)
    if engine is None:
        pytest.skip(f"no LaTeX engine on PATH (looked for {', '.join(LATEX_ENGINES)}): the "
                    "report's LaTeX is not compiled here, only checked as text")
    record_property("latex_engine", engine)
    tex = render(build_report(hand_run.path, figures=False), "latex")
    (tmp_path / "r.tex").write_text(_latex_document(tex))
    done = subprocess.run([engine, *LATEX_ENGINES[engine], "r.tex"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, f"{engine}: {done.stdout[-2000:]}"
    assert (tmp_path / "r.pdf").is_file()
