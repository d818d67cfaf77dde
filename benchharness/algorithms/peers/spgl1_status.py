"""What the two spgl1 adapters share: its exit codes in our statuses, and its output muted."""

from __future__ import annotations

import contextlib
import io
import logging
from collections.abc import Iterator

__all__ = ["SPGL1_EXITS", "spgl1_status", "quiet"]

#: stat -> (trace status, spgl1's own words). Codes 1-4 and 9 are its claims of success.
SPGL1_EXITS: dict[int, tuple[str, str]] = {
    1: ("converged", "found a BPDN root"),
    2: ("converged", "found a BP solution (small residual)"),
    3: ("converged", "found a least-squares solution"),
    4: ("converged", "found a LASSO solution (small duality gap)"),
    5: ("max_iter", "too many iterations"),
    6: ("failed", "line search failed"),
    7: ("failed", "found a suboptimal BP solution"),
    8: ("max_iter", "too many matrix-vector products"),
    9: ("converged", "support unchanged for active_set_niters iterations"),
}


def spgl1_status(stat: int) -> tuple[str, str]:
    """``(status, message)`` of an exit code (unknown codes: ``failed``)."""
    status, words = SPGL1_EXITS.get(int(stat), ("failed", "unknown exit code"))
    return status, f"spgl1 exit {int(stat)}: {words}"


@contextlib.contextmanager
def quiet() -> Iterator[None]:
    """spgl1 logs each damped line search as a warning and may print: not the run's output
    (the exit code says what matters)."""
    logger = logging.getLogger("spgl1")
    level = logger.level
    logger.setLevel(logging.ERROR)
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            yield
    finally:
        logger.setLevel(level)
