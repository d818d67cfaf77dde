"""The seed paper's section 3, figure by figure and claim by claim, from a finished run.

Moscoso, Novikov, Papanicolaou, Ryzhik, "A differential equations approach to
l1-minimization with applications to array imaging" (``reference/000_*.txt``), section 3.
Run ``python -m benchharness run moscoso2012`` (``cases/moscoso2012.toml``), then

    python -m benchharness.reproduce.moscoso2012 RUN_DIR

which writes into ``RUN_DIR/figures/``:

- ``moscoso2012_fig1.png`` — true (top) vs GeLMA (bottom) images of the three noiseless
  configurations, alpha = 20, 300 iterations (the paper's Fig. 1);
- ``moscoso2012_fig2.png`` — pixel values, exact (blue circles) vs recovered (green
  crosses) (Fig. 2);
- ``moscoso2012_fig3.png`` — relative distance to the exact BP solution vs iteration: GeLMA
  alpha = 2, 5, 10, 20 (left), GeLMA alpha = 20 vs FISTA alpha = 0.01 (right) (Fig. 3);
- ``moscoso2012_fig4.png`` — recovered images, rows alpha = 2, 20, 100, 200, columns
  beta = 0.05, 0.1, 0.3, for the smallest noise seed, 300 iterations (Fig. 4);

and ``RUN_DIR/moscoso2012.md``: every claim of section 3 with our number and a verdict,
the support-recovery table over noise seeds at each iteration budget, and the
sensitivity of the noiseless claims to the grid spacing and to column normalization.

Everything is read from the run folder: the rows, the histories and the final iterates
the runner stored (:func:`benchharness.store.write_solution`); no solver runs again. A run
that lacks what a figure or claim needs (made by an older case or version: no FISTA
alpha = 0.01 cell, no stored iterate, a missing column) is refused with one line saying
what is missing (:class:`~benchharness.errors.StaleRun`); a fresh ``run moscoso2012``
has it all.

One job per module: :mod:`.settings` (the paper's settings), :mod:`.run` (the run folder
and how cells are picked), :mod:`.facts` (what each figure shows and each claim quotes,
computed once), :mod:`.figures` and :mod:`.claims` (drawn and judged from the facts).

Verdict rules (stated once, used for every row):

- a scatterer is *found* when its pixel exceeds ``support_threshold`` times the largest
  true reflectivity (the case's, 0.1); a *ghost* is any other pixel above it;
- "exact recovery" of Figs. 1-2 holds when every configuration has its support exactly
  and ``max |x - x_true| <= 1e-2 max x_true`` (1 % of the largest reflectivity: what a
  plot like Fig. 2 can show);
- a Fig. 4 statement about one (alpha, beta) holds when it is true for at least half of
  the noise seeds; the share is always printed.
"""

from __future__ import annotations

import math
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

import pandas as pd

from .claims import claims
from .facts import Facts, gather, noise_table, sensitivity
from .figures import draw
from .run import Run, open_run
from .settings import (
    FIG3_ALPHAS,
    FIG4_ALPHAS,
    FIG4_BETAS,
    FIGURES,
    FISTA_ALPHA,
    PAPER,
    PAPER_BUDGET,
    PRESETS,
    REFLECTIVITY_TOL,
    TABLE_FILE,
)

__all__ = ["write", "main", "open_run", "gather", "claims", "Facts", "Run", "noise_table",
           "sensitivity", "PAPER", "PRESETS", "FIG3_ALPHAS", "FIG4_ALPHAS", "FIG4_BETAS",
           "PAPER_BUDGET", "FISTA_ALPHA", "REFLECTIVITY_TOL", "TABLE_FILE"]


def _spelled_table(df: pd.DataFrame, floatfmt: str = ".3g") -> str:
    """``df`` as a Markdown table, NaN spelled 'not reached' (the report's renderer).

    Whole numbers in full under a ``g`` format: the iteration counts share float columns
    with NaN, and 3 significant digits would print 1256 iterations as 1.26e+03."""
    from ...report import markdown_table

    if df.empty:
        return "(no cells)\n"

    def spell(v: Any) -> str:
        if isinstance(v, float):
            if math.isnan(v):
                return "not reached"
            if floatfmt.endswith("g") and v.is_integer() and abs(v) < 2**53:
                return str(int(v))
            return format(v, floatfmt)
        return str(v)

    return markdown_table(df.map(spell)) + "\n"


def _timings(run: Run) -> dict[str, float]:
    """Seconds: exact truths (once per problem), algorithms (once per batched call: the
    row's ``seconds_algorithm`` is its batch's), and this module's own reading and drawing."""
    rows = run.rows
    problems = rows.drop_duplicates(["params", "seed", "beta"])
    batches = rows.drop_duplicates(["params", "seed", "beta", "algorithm"])
    return {
        "truths (per problem, summed)": float(problems["seconds_truth"].sum()),
        "algorithms (per batch, summed)": float(batches["seconds_algorithm"].sum()),
        **dict(run.seconds),
    }


def _claim_table(rows: list[dict[str, str]]) -> list[str]:
    out = ["\n## Claims\n\n| # | the paper | our setting | our number | verdict |\n"
           "|---|---|---|---|---|\n"]
    out += [f"| {r['claim']} | {r['paper']} | {r['setting']} | {r['ours']} | {r['verdict']} |\n"
            for r in rows]
    return out


def write(run_dir: str | os.PathLike[str]) -> list[Path]:
    """Write the paper's figures to ``<run_dir>/figures/`` and the claim tables to
    ``<run_dir>/moscoso2012.md``; return the paths written."""
    from ...files import atomic_write_text

    t_start = time.perf_counter()
    run = open_run(run_dir)
    facts = gather(run)
    out = run.path / FIGURES
    out.mkdir(parents=True, exist_ok=True)
    paths = draw(facts, out)
    rows = claims(facts)
    run.seconds["reproduce (total)"] = time.perf_counter() - t_start
    md = [f"# {PAPER}: claims, from run `{run.path.name}`\n",
          f"Support threshold: {run.support_threshold:g} x max reflectivity.\n"]
    md += [f"- {n}\n" for n in facts.notes]
    md += _claim_table(rows)
    md.append("\n## Support recovery over noise seeds (fig1_four, GeLMA)\n\n")
    md.append(_spelled_table(facts.noise))
    md.append("\n## Sensitivity of the noiseless claims (fig1_four, beta = 0)\n\n")
    md.append(_spelled_table(facts.sensitivity))
    md.append("\n## Seconds\n\n")
    md.append(_spelled_table(pd.DataFrame([_timings(run)]), ".1f"))
    table_path = run.path / TABLE_FILE
    atomic_write_text(table_path, "".join(md))
    paths.append(table_path)
    return paths


def main(argv: Sequence[str] | None = None) -> int:
    import argparse

    class OneLineErrors(argparse.ArgumentParser):
        def error(self, message: str) -> NoReturn:  # one line, as the main command's
            self.exit(2, f"error: {message}\n")

    parser = OneLineErrors(
        prog="python -m benchharness.reproduce.moscoso2012",
        description="Write the seed paper's figures 1-4 and its claim table from a finished "
        "run of the moscoso2012 case (python -m benchharness run moscoso2012 --out RUN_DIR); "
        "no solver runs.")
    parser.add_argument("run_dir", metavar="RUN_DIR", help="the run folder to read")
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    from ...errors import BenchharnessError

    try:
        paths = write(args.run_dir)
    except BenchharnessError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    for p in paths:
        print(p)
    return 0
