"""``run``: execute a case's sweep into a run folder (the format: ``docs/cases.md``).

``run`` alone runs ``cases/default.toml``; ``run NAME`` runs ``cases/NAME.toml`` (looked
up in the current folder, then in the source checkout); ``run PATH.toml`` any file.
Progress goes to stderr (a bar on a terminal, a line every few seconds otherwise); the
summary table and the run folder's path to stdout.
"""

from __future__ import annotations

import argparse
import sys
import textwrap
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from ..case import find_case, load_case
from ..costs import DEFAULT_COST
from ..errors import BenchharnessError, InvalidRun
from ..report import caveats, summary_screen, write_reports
from ..reproduce import for_case
from ..runner import RunOptions, resume_case, run_case
from ..runner.executors import cpu_count
from ..store import RunFolder
from .display import PlainProgress, RichProgress

__all__ = ["add_parser", "run", "default_out", "RichProgress", "PlainProgress"]


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}")
    return value


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number of seconds, got {text!r}") from None
    if not value > 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"must be a positive number of seconds, got {text!r}")
    return value


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("run", help="run a case's sweep into a run folder",
                       description="Run a case's sweep into a run folder (docs/cases.md).")
    p.add_argument("case", nargs="?", metavar="CASE",
                   help="a case name (cases/NAME.toml) or a .toml file (default: default)")
    p.add_argument("--out", metavar="DIR",
                   help="the run folder to create (default: reports/<case>-<UTC time>)")
    p.add_argument("--jobs", type=_positive_int, default=None, metavar="N",
                   help="local worker processes (default: 1, in this process), or the "
                        "workers of --dask local (default: one per core)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="run the cells on the Dask cluster at ADDRESS")
    where.add_argument("--dask", choices=["local"],
                       help="start a Dask LocalCluster of --jobs workers for the run")
    p.add_argument("--resume", metavar="RUN_DIR",
                   help="finish an interrupted run: skip its finished cells")
    p.add_argument("--cell-timeout", type=_positive_float, metavar="SECONDS",
                   help="hard wall-clock limit per cell (the cell's process is killed)")
    p.add_argument("--fail-on-error", action="store_true",
                   help="exit 1 when a cell failed, timed out or diverged")
    p.add_argument("--report", action="store_true",
                   help="with --resume of a run that is already complete: rewrite its report")
    p.set_defaults(func=run)


def default_out(case_name: str, *, cwd: Path | None = None) -> Path:
    """``reports/<case>-<UTC timestamp>`` under the current folder (suffixed if taken)."""
    stamp = datetime.now(UTC).strftime("%Y%m%dT%H%M%SZ")
    base = (cwd or Path.cwd()) / "reports" / f"{case_name}-{stamp}"
    out, n = base, 1
    while out.exists():
        n += 1
        out = base.with_name(f"{base.name}-{n}")
    return out


def _new_folder(path: Path) -> RunFolder:
    folder = RunFolder(path)
    if folder.exists():
        raise InvalidRun(f"{path} is already a run folder: finish it with --resume {path}, "
                         "or choose another --out")
    if path.exists() and (not path.is_dir() or any(path.iterdir())):
        raise InvalidRun(f"{path} exists and is not an empty folder; choose another --out")
    return folder


def _options(args: argparse.Namespace) -> RunOptions:
    scheduler = args.scheduler if args.scheduler is not None else args.dask
    if args.scheduler is not None and args.jobs is not None:
        raise BenchharnessError("--jobs counts local processes or --dask local workers; "
                                "a --scheduler cluster brings its own")
    jobs = args.jobs
    if jobs is None:
        jobs = cpu_count() if args.dask == "local" else 1
    return RunOptions(jobs=jobs, scheduler=scheduler, cell_timeout=args.cell_timeout)


def run(args: argparse.Namespace) -> int:
    options = _options(args)
    if args.resume is not None:
        if args.case is not None or args.out is not None:
            raise BenchharnessError("--resume continues a run folder with its own case; "
                                    "give no CASE and no --out")
        folder = RunFolder(args.resume)
        if not folder.exists():
            raise InvalidRun(f"{args.resume}: not a run folder (no manifest.json)")
        if folder.is_complete():
            return _already_complete(folder, rewrite=args.report)
        case = resume_case(folder)
        stale = folder.remove_stale_temporaries()
        if stale:
            print(f"removed {len(stale)} half-written temporary file(s) of the interrupted run",
                  file=sys.stderr)
    else:
        case = load_case(find_case(args.case))
        folder = _new_folder(Path(args.out) if args.out else default_out(case.name))
    _announce(case, folder)
    progress = RichProgress() if sys.stderr.isatty() else PlainProgress()
    try:
        summary = run_case(case, folder, options, progress=progress,
                           resume=args.resume is not None)
    except KeyboardInterrupt:
        if folder.exists():
            print(f"finish the run with: python -m benchharness run --resume {folder.path}",
                  file=sys.stderr)
        raise
    print(summary_screen(summary.results, details=str(folder.path / "report.md"),
                         cost=DEFAULT_COST))
    for note in caveats(summary.results):  # wrapped: the terminal has 80 columns
        print(textwrap.fill(f"note: {note}", 80, subsequent_indent="  "), file=sys.stderr)
    _write_reports(folder, case.name)
    print(f"run folder: {folder.path}  (report.md, report.html, results.parquet)")
    if summary.failures:
        print(f"{summary.failures} cell(s) failed, timed out or diverged "
              "(see the status and error columns)", file=sys.stderr)
        if args.fail_on_error:
            return 1
    return 0


def _announce(case: Any, folder: RunFolder) -> None:
    """The plan, at once (building the instances and truths can take a while), wrapped to
    the terminal's 80 columns; the truth cache's folder is in the manifest and the report."""
    cells = sum(1 for _ in case.cells())
    configs = sum(len(g.specs) for g in case.groups)
    algorithms = ", ".join(dict.fromkeys(g.name for g in case.algorithms))
    plan = (f"case {case.name}: {cells} cells, {configs} instance configuration"
            f"{'s' if configs != 1 else ''}, methods {algorithms}; building the instances ...")
    print(textwrap.fill(plan, 80, subsequent_indent="  "), file=sys.stderr, flush=True)


def _already_complete(folder: RunFolder, *, rewrite: bool) -> int:
    manifest = folder.read_manifest()
    cells = manifest.get("cells", "all its")
    if not rewrite:
        print(f"{folder.path} is already complete ({cells} cells): nothing to run. Its "
              f"report is {folder.path / 'report.md'}; rewrite it with --report (or "
              f"python -m benchharness report {folder.path})")
        return 0
    _write_reports(folder, str(manifest.get("case", "")))
    print(f"{folder.path} is already complete ({cells} cells); rewrote its report")
    return 0


def _write_reports(folder: RunFolder, case_name: str) -> None:
    """The report (and a paper's reproduction) from the finished folder.

    The results are already complete on disk; a report that fails says so and how to
    retry, without turning a finished run into a failed one.
    """
    from .. import plots

    if not plots.available():
        print(f"warning: no figures drawn: matplotlib is not installed ({plots.PLOTS_HINT}, "
              f"then: python -m benchharness report {folder.path})", file=sys.stderr)
    try:
        write_reports(folder.path, cost=DEFAULT_COST)
        reproduction = for_case(case_name)
        if reproduction is not None:
            reproduction(folder.path)
    except Exception as exc:  # noqa: BLE001 -- any failure here leaves the data intact
        print(f"warning: writing the report failed ({type(exc).__name__}: {exc}); the results "
              f"are complete, retry with: python -m benchharness report {folder.path}",
              file=sys.stderr)
