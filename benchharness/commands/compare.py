"""``compare BASELINE RUN``: the regression gate; exit 0 (no regression), 1 (regression), 2."""

from __future__ import annotations

import argparse
import os
from collections.abc import Callable
from pathlib import Path

from ..compare import (
    Thresholds,
    compare,
    read_baseline,
    read_run,
    thresholds_from_case,
    to_markdown,
    write_baseline,
    write_junit,
)
from ..compare.gate import same_case_file
from ..compare.render import append_step_summary
from ..compare.thresholds import check_threshold
from ..errors import InvalidBaseline, InvalidParameter

_DEFAULTS = Thresholds()

#: option -> (threshold, metavar, help)
_OPTIONS: dict[str, tuple[str, str, str]] = {
    "--err-factor": ("err_factor", "F", "err_own may grow by this factor"),
    "--err-floor": ("err_floor", "X", "an err_own below this never regresses"),
    "--iter-share": ("iter_share", "S", "iters_own_<eps> may grow by this share"),
    "--iter-slack": ("iter_slack", "N", "... plus this many iterations"),
    "--gate-time": ("gate_time", "R", "fail a cell whose seconds_algorithm grows by this ratio"),
    "--time-floor": ("time_floor", "SEC", "with --gate-time, shorter times count as this"),
}


def _threshold(key: str) -> Callable[[str], float | int]:
    def parse(text: str) -> float | int:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
        try:
            return check_threshold(key, value)
        except InvalidParameter as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    return parse


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "compare",
        help="compare a run with a baseline: exit 1 on a regression (the CI gate)",
        description="Compare RUN with BASELINE cell by cell and print a Markdown summary "
        "(also appended to $GITHUB_STEP_SUMMARY when set). Thresholds: the defaults, then "
        "the [compare] table of the run's case, then these options. Exit status 0: no "
        "regression; 1: a regression; 2: bad input.",
    )
    p.add_argument("baseline", metavar="BASELINE", type=Path,
                   help="a baseline file (written by the baseline command) or a run "
                   "folder")
    p.add_argument("run", metavar="RUN", type=Path, help="the run folder to judge")
    p.add_argument("--junit", metavar="FILE", type=Path,
                   help="write JUnit XML, one test case per cell")
    for option, (key, metavar, text) in _OPTIONS.items():
        default = getattr(_DEFAULTS, key)
        shown = "off" if default is None else f"{default:g}"
        p.add_argument(option, dest=key, metavar=metavar, type=_threshold(key),
                       help=f"{text} (default {shown})")
    p.add_argument("--strict", action=argparse.BooleanOptionalAction, default=None,
                   help="fail on a cell of the run that the baseline lacks, too (a baseline "
                   "cell missing from the run always fails). Default: strict when the "
                   "baseline was written from the same case file as the run")
    p.add_argument("--update", action="store_true",
                   help="after reporting, write RUN as the new baseline file BASELINE "
                   "(deliberately accepting its differences) and exit 0")
    p.set_defaults(func=run)


def _output(path: Path, what: str, *, in_a_folder: bool = False) -> Path:
    """A file the command will write, refused before anything is written: a folder, or
    with ``in_a_folder`` a path in a folder that does not exist (else it is made)."""
    if path.is_dir():
        raise InvalidParameter(f"{what} {path} is a folder; give the file to write in it")
    if in_a_folder and not path.parent.is_dir():
        raise InvalidParameter(f"{what} {path}: there is no folder {path.parent}")
    return path


def run(args: argparse.Namespace) -> int:
    if args.update and args.baseline.is_dir():
        raise InvalidBaseline(f"--update writes a baseline file, but {args.baseline} is a "
                              "run folder; give the .csv baseline to replace")
    if args.junit is not None:
        _output(args.junit, "--junit")
    summary = os.environ.get("GITHUB_STEP_SUMMARY")
    if summary:
        _output(Path(summary), "$GITHUB_STEP_SUMMARY", in_a_folder=True)  # CI's own file
    baseline = read_baseline(args.baseline)
    if args.update and not baseline.baseline_file:
        raise InvalidBaseline(f"--update replaces a baseline file, but {args.baseline} is a "
                              "run's results table; write a baseline with `baseline RUN "
                              "--out FILE`")
    current = read_run(args.run)
    thresholds = thresholds_from_case(current.compare_table, source=f"run {current.source}")
    thresholds = thresholds.with_overrides({key: getattr(args, key) for key, *_ in
                                            _OPTIONS.values()})  # the command line wins
    strict = args.strict if args.strict is not None else same_case_file(baseline, current)
    result = compare(baseline, current, thresholds, strict=strict)
    # write the new baseline before any output, so a refused update (an unfinished run)
    # is a bad input that wrote nothing
    updated = write_baseline(current, args.baseline) if args.update else None
    markdown = to_markdown(result)
    print(markdown)
    try:
        append_step_summary(markdown)
        if args.junit is not None:
            write_junit(result, args.junit)
    except OSError as exc:  # a full disk, no permission: checked above as far as can be
        raise InvalidParameter(f"cannot write the report: {exc}") from None
    if updated is not None:
        print(f"updated baseline {updated}: {current.cells} cells of case {current.case!r}")
        return 0
    return result.exit_code
