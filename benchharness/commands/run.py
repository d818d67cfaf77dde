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
import time
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from ..case import find_case, load_case
from ..costs import DEFAULT_COST
from ..errors import BenchharnessError, InvalidRun
from ..report import caveats, summary_screen, write_reports
from ..reproduce import for_case
from ..runner import RunOptions, cache_dir, resume_case, run_case
from ..runner.executors import cpu_count
from ..store import RunFolder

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
    """The plan, at once (building the instances and truths can take a while)."""
    cells = sum(1 for _ in case.cells())
    configs = sum(len(g.specs) for g in case.groups)
    algorithms = ", ".join(dict.fromkeys(g.name for g in case.algorithms))
    print(f"case {case.name}: {cells} cells, {configs} instance configuration"
          f"{'s' if configs != 1 else ''}, methods {algorithms}; truth cache "
          f"{cache_dir(case, folder)}; building the instances ...", file=sys.stderr, flush=True)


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


# -- progress ----------------------------------------------------------------------------------
def _clock(seconds: float) -> str:
    s = int(round(seconds))
    if s >= 3600:
        return f"{s // 3600}:{s % 3600 // 60:02d}:{s % 60:02d}"
    return f"{s // 60}:{s % 60:02d}"


class _Work:
    """Cells, expected work and what runs now: the state both displays show."""

    def __init__(self) -> None:
        self.total = self.done = self.first = 0
        self.work = self.work_done = self.work_first = 0.0
        self.t0 = 0.0
        self.running: list[str] = []
        self.last = ""

    def begin(self, total: int, done: int, work: float, work_done: float) -> None:
        self.total, self.done, self.first = total, done, done
        self.work, self.work_done, self.work_first = work, work_done, work_done
        self.t0 = time.monotonic()

    def started(self, label: str) -> None:
        self.running.append(label)

    def advance(self, cells: int, label: str, work: float) -> None:
        self.done += cells
        self.work_done += work
        if label in self.running:
            self.running.remove(label)
        self.last = label

    def eta(self) -> str:
        """Remaining expected work at the rate measured so far (cells are not equal)."""
        elapsed = time.monotonic() - self.t0
        if self.work > 0:
            ran, left = self.work_done - self.work_first, self.work - self.work_done
        else:  # no sizes known: count cells
            ran, left = self.done - self.first, self.total - self.done
        return _clock(elapsed / ran * max(left, 0.0)) if ran > 0 else "?"

    def now(self) -> str:
        if not self.running:
            return f"finished {self.last}" if self.last else "starting"
        shown = self.running[-1]
        more = f" (+{len(self.running) - 1} more)" if len(self.running) > 1 else ""
        return f"running {shown}{more}"


class _Preparing:
    """Lines while the runner builds the instances to check them and the problems to look
    their truths up: one every ``every`` seconds, and one at the end of a phase that
    showed any."""

    def __init__(self, every: float, stream: Any) -> None:
        self.every, self.stream = every, stream
        self.t0: float | None = None
        self.last = 0.0
        self.shown = False

    def __call__(self, done: int, total: int) -> None:
        now = time.monotonic()
        if self.t0 is None:
            self.t0 = self.last = now
        if now - self.last >= self.every or (self.shown and done == total):
            print(f"preparing: {done}/{total} problems built, elapsed {_clock(now - self.t0)}",
                  file=self.stream, flush=True)
            self.last, self.shown = now, done < total


class PlainProgress:
    """Progress as plain lines on stderr (CI logs): the plan first, then a line every
    ``every`` seconds, one per tenth of the cells, and one at the end."""

    def __init__(self, every: float = 10.0, stream: Any = None):
        self.every = every
        self.stream = stream if stream is not None else sys.stderr
        self.state = _Work()
        self.last = 0.0
        self.preparing = _Preparing(every, self.stream)

    def _line(self) -> None:
        s = self.state
        elapsed = time.monotonic() - s.t0
        pct = 100 * s.done // max(s.total, 1)
        print(f"[{s.done:>{len(str(s.total))}}/{s.total} cells {pct:3d}%] "
              f"elapsed {_clock(elapsed)} eta {s.eta()} | {s.now()}", file=self.stream,
              flush=True)
        self.last = time.monotonic()

    def begin(self, total: int, done: int, *, plan: str = "", work: float = 0.0,
              work_done: float = 0.0) -> None:
        self.state.begin(total, done, work, work_done)
        self.last = time.monotonic()
        skipped = f" ({done} already finished)" if done else ""
        print(f"running {total} cells{skipped}" + (f"; {plan}" if plan else ""),
              file=self.stream, flush=True)

    def started(self, label: str) -> None:
        self.state.started(label)
        if time.monotonic() - self.last >= self.every:
            self._line()

    def advance(self, cells: int, label: str, work: float = 0.0) -> None:
        s = self.state
        step = max(1, s.total // 10)
        before = s.done
        s.advance(cells, label, work)
        crossed = s.done // step > before // step
        if crossed or (cells and s.done >= s.total) or time.monotonic() - self.last >= self.every:
            self._line()

    def end(self) -> None:
        if self.state.done < self.state.total:
            self._line()


class RichProgress:
    """A progress bar on the terminal: share of the expected work done, cells, elapsed,
    ETA, and what is running (a truth or which algorithm)."""

    def __init__(self) -> None:
        self._bar: Any = None
        self._task: Any = None
        self.state = _Work()
        self.preparing = _Preparing(5.0, sys.stderr)  # before the bar exists: plain lines

    def begin(self, total: int, done: int, *, plan: str = "", work: float = 0.0,
              work_done: float = 0.0) -> None:
        from rich.console import Console
        from rich.progress import (
            BarColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )
        from rich.table import Column

        self.state.begin(total, done, work, work_done)
        console = Console(stderr=True)
        skipped = f" ({done} already finished)" if done else ""
        console.print(f"running {total} cells{skipped}" + (f"; {plan}" if plan else ""),
                      markup=False, highlight=False)
        label = Column(ratio=1, no_wrap=True, overflow="ellipsis")  # only it gives way
        # the bar and its ETA follow the expected work, not the count of cells
        self._bar = Progress(
            BarColumn(bar_width=20), TextColumn("{task.fields[cells]} cells"),
            TimeElapsedColumn(), TextColumn("eta"), TimeRemainingColumn(),
            TextColumn("{task.description}", table_column=label),
            console=console, expand=True,
        )
        self._bar.start()
        scale = work if work > 0 else float(total)
        self._task = self._bar.add_task("", total=scale,
                                        completed=work_done if work > 0 else float(done),
                                        cells=f"{done}/{total}")

    def _show(self) -> None:
        from rich.markup import escape

        s = self.state
        self._bar.update(self._task, description=escape(s.now()),  # "[k=3,...]" is no markup
                         cells=f"{s.done}/{s.total}",
                         completed=s.work_done if s.work > 0 else float(s.done))

    def started(self, label: str) -> None:
        self.state.started(label)
        self._show()

    def advance(self, cells: int, label: str, work: float = 0.0) -> None:
        self.state.advance(cells, label, work)
        self._show()

    def end(self) -> None:
        if self._bar is not None:
            self._bar.stop()
