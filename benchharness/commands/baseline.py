"""``baseline RUN --out FILE``: write a finished run's results as a baseline for ``compare``."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..compare import read_run, write_baseline


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("baseline", help="write a finished run as a baseline file for compare")
    p.add_argument("run", metavar="RUN", type=Path, help="a finished run folder")
    p.add_argument("--out", metavar="FILE", type=Path, required=True,
                   help="the baseline to write (replaced if it exists), "
                   "e.g. reports/baselines/NAME.csv")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    current = read_run(args.run)
    path = write_baseline(current, args.out)
    print(f"wrote baseline {path}: {current.cells} cells of case {current.case!r}")
    return 0
