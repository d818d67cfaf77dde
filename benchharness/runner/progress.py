"""Progress: each finished cell written to the run folder as it comes, and told to the display.

A cell's record is written atomically (see :mod:`benchharness.store`), so a run killed
at any point keeps every cell it finished; ``--resume`` runs only the others.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Iterable, Mapping
from typing import Any, Protocol

from ..store import RunFolder, write_solution
from .execution import Event, Started

__all__ = ["Progress", "Silent", "write_cells", "expected_work", "preparing_hook"]


class Progress(Protocol):
    """What the runner tells a progress display.

    ``begin``: the cells planned and already done, the plan in words, and the expected
    work (:func:`expected_work`) of all cells and of those done. ``started``: a job went
    to the executor (a truth job's label starts with ``truths``). ``advance``: a job
    finished, with its cells (0 for a truth job) and their expected work.

    A display may also define ``preparing(done, total)``: before ``begin`` the runner
    builds each instance configuration once to check it, then each problem to look its
    truths up in the cache (minutes for a case of 10^5 seeds), and tells it how far it
    got (:func:`preparing_hook`).
    """

    def begin(self, total: int, done: int, *, plan: str = "", work: float = 0.0,
              work_done: float = 0.0) -> None: ...

    def started(self, label: str) -> None: ...

    def advance(self, cells: int, label: str, work: float = 0.0) -> None: ...

    def end(self) -> None: ...


class Silent:
    """A progress display that shows nothing (the API's default)."""

    def begin(self, total: int, done: int, *, plan: str = "", work: float = 0.0,
              work_done: float = 0.0) -> None:
        pass

    def started(self, label: str) -> None:
        pass

    def advance(self, cells: int, label: str, work: float = 0.0) -> None:
        pass

    def end(self) -> None:
        pass


def preparing_hook(progress: Any) -> Callable[[int, int], None] | None:
    """The display's optional ``preparing(done, total)``, or None (an older display)."""
    hook = getattr(progress, "preparing", None)
    return hook if callable(hook) else None


def expected_work(max_iter: float, m: float, n: float) -> float:
    """What a cell is expected to cost, for the ETA: iterations x the size of A (each
    iteration is a product with A and one with A*). Cells are not equal: a 100 x 1681
    imaging cell at 3000 iterations is 100 times a 30 x 90 one at 3000."""
    return float(max_iter) * float(m) * float(n)


def _row_work(row: Mapping[str, Any]) -> float:
    try:
        return expected_work(row["max_iter"], row["m"], row["n"])
    except (KeyError, TypeError, ValueError):
        return 0.0


def write_cells(folder: RunFolder, events: Iterable[Event], progress: Progress
                ) -> Counter[str]:
    """Write each finished cell to ``folder`` as it comes and tell ``progress`` (a job
    started, a job's cells done); count the cells' statuses."""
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
        progress.advance(len(event.records), event.label,
                         sum(_row_work(rec.row) for rec in event.records))
    return counts
