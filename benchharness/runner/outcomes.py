"""What a job comes back as: :class:`Done` with its value, or :class:`Failed` with why.

Backends return outcomes; the error text of a failed cell, whether its exception was
caught in a solver, in a plugin or around a whole job, is :func:`describe`'s.
"""

from __future__ import annotations

import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = ["Done", "Failed", "Outcome", "describe"]


@dataclass(frozen=True)
class Done:
    value: Any


@dataclass(frozen=True)
class Failed:
    status: str  # "failed" or "timeout"
    error: str


Outcome = Done | Failed


def describe(exc: BaseException) -> str:
    """``Type: message (at file.py:line in function)`` -- the error column's text."""
    text = f"{type(exc).__name__}: {exc}"
    frames = traceback.extract_tb(exc.__traceback__)
    if frames:
        f = frames[-1]
        text += f" (at {Path(f.filename).name}:{f.lineno} in {f.name})"
    return text
