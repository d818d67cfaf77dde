"""Per-column state narrowed by one function over its fields, and a method's live state.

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
from typing import TYPE_CHECKING, Any

import numpy as np

__all__ = ["ColumnState", "LiveState", "narrow_columns", "narrowed"]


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


class LiveState:
    """The per-column arrays of a method, narrowed by the batch as columns stop.

    Every array attribute has the live columns on its last axis ((n, live), (m, live)
    or (live,); a (1,) threshold of a single column too); a
    :class:`ColumnState` (a step rule's per-column state) is narrowed field
    by field (:func:`narrow_columns`); anything else (floats, counters) is
    left alone. ``X`` is the iterate ``x_k``; for the step the batch sets
    ``AX`` (``A x_k``), ``X_prev`` (``x_{k-1}``), ``tau`` and, when asked, ``D``
    (``x_k - x_{k-1}``).
    """

    def __init__(self, **values: Any) -> None:
        self.__dict__.update(values)

    def keep(self, mask: np.ndarray) -> None:
        for name, value in self.__dict__.items():
            if isinstance(value, np.ndarray):
                self.__dict__[name] = value[..., mask]
            elif isinstance(value, ColumnState):
                narrow_columns(value, mask)

    # attributes are the method's own: dynamic for type checkers too
    def __getattr__(self, name: str) -> Any:
        raise AttributeError(f"the live state has no {name!r}")

    if TYPE_CHECKING:  # only declared: defined, it would be a Python call on every store
        def __setattr__(self, name: str, value: Any) -> None: ...
