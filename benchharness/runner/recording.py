"""Recording: each finished cell written to the run folder as it comes, and the progress.

A cell's record is written atomically (see :mod:`benchharness.store`), so a run killed
at any point keeps every cell it finished; ``--resume`` runs only the others.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable
from typing import Protocol

from ..store import RunFolder, write_solution
from .execution import Event, Started

__all__ = ["Progress", "record"]


class Progress(Protocol):
    """What the runner tells a progress display."""

    def begin(self, total: int, done: int) -> None: ...

    def started(self, label: str) -> None: ...

    def advance(self, cells: int, label: str) -> None: ...

    def end(self) -> None: ...


class _Silent:
    def begin(self, total: int, done: int) -> None:
        pass

    def started(self, label: str) -> None:
        pass

    def advance(self, cells: int, label: str) -> None:
        pass

    def end(self) -> None:
        pass


def record(folder: RunFolder, events: Iterable[Event], progress: Progress) -> Counter[str]:
    """Write each finished cell to ``folder`` as it comes; count the statuses."""
    counts: Counter[str] = Counter()
    for event in events:
        if isinstance(event, Started):
            progress.started(event.label)
            continue
        for rec in event.records:
            if rec.x is not None:
                write_solution(folder, str(rec.row["cell_id"]), rec.x, x_true=rec.x_true)
            folder.write_cell(rec.row, rec.history)
            counts[str(rec.row["status"])] += 1
        progress.advance(len(event.records), event.label)
    return counts
