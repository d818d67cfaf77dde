"""The live displays of ``run``: plain lines for logs and CI, a progress bar on a terminal.

Both show the same state (:class:`_Work`: cells, expected work, what runs now); the
runner calls ``begin``, ``started``, ``advance`` and ``end`` and, while it builds the
instances, ``preparing``.
"""

from __future__ import annotations

import sys
import time
from typing import Any

__all__ = ["PlainProgress", "RichProgress"]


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
