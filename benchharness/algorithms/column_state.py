"""Per-column state narrowed by one function over its fields.

A batched method keeps some of its state per tau column; when columns stop, every such
field must keep the same columns. :func:`narrow_columns` does it for any dataclass
deriving :class:`ColumnState`, by the kind of each field's value, so a field added to
a state is narrowed without another line of code:

- a numpy array: the columns on its last axis (``(live,)``, ``(n, live)``, ``(2, live)``);
- a list: one entry per live column;
- None, numbers, strings and anything else: not per column, left as they are.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

import numpy as np

__all__ = ["ColumnState", "narrow_columns", "narrowed"]


@dataclass(eq=False)
class ColumnState:
    """Base of a per-column state: its fields are narrowed by :func:`narrow_columns`."""


def narrowed(value: Any, keep: np.ndarray) -> Any:
    """``value`` with only the columns of the boolean mask ``keep`` (module notes)."""
    if isinstance(value, np.ndarray):
        return value[..., keep]
    if isinstance(value, list):
        if len(value) != keep.size:
            raise ValueError(f"a per-column list has {len(value)} entries for "
                             f"{keep.size} live columns")
        return [v for v, k in zip(value, keep, strict=True) if k]
    return value


def narrow_columns(state: ColumnState, keep: np.ndarray) -> None:
    """Narrow every field of ``state`` in place to the columns of ``keep``."""
    for field in fields(state):
        setattr(state, field.name, narrowed(getattr(state, field.name), keep))
