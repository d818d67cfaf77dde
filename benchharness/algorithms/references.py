"""``References``: the exact answers a run is measured against, one column each in the history."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from ..errors import InvalidParameter
from ..problem import Problem

__all__ = ["References", "REFERENCE_NAMES"]

#: The references, in the order of the history's error columns (``err_<name>``).
REFERENCE_NAMES = ("x_true", "x_bp", "x_lasso")


def _vector(name: str, value: Any) -> np.ndarray | None:
    """An array, or the ``.x`` of a truth-like object (``benchharness.truth.Truth``)."""
    if value is None:
        return None
    if hasattr(value, "x") and not isinstance(value, np.ndarray):
        value = value.x
        if value is None:
            return None
    arr = np.asarray(value)
    if not np.issubdtype(arr.dtype, np.number):
        raise InvalidParameter(f"reference {name} must be numeric, got dtype {arr.dtype}")
    return arr


@dataclass(frozen=True, eq=False)
class References:
    """Exact solutions to measure iterates against; each may be absent (None).

    Parameters
    ----------
    x_true : ndarray of shape (n,), optional
        The planted signal.
    x_bp : ndarray of shape (n,), optional
        The exact basis-pursuit solution.
    x_lasso : ndarray of shape (n, k), optional
        The exact LASSO solution at each of the k taus of the batch, column j for
        ``taus[j]``. A vector of shape (n,) is accepted for k = 1.

    The error of an iterate x to a reference r is ``||x - r|| / ||r||``, and the
    absolute ``||x||`` when ``r = 0`` (the LASSO solution for tau >= ||A^* y||_inf).
    """

    x_true: np.ndarray | None = None
    x_bp: np.ndarray | None = None
    x_lasso: np.ndarray | None = None

    @classmethod
    def coerce(cls, refs: References | Mapping[str, Any] | None, problem: Problem,
               k: int) -> References:
        """Validate ``refs`` (a References, a dict or None) for a batch of k taus.

        A dict may hold arrays or truth-like objects with an ``.x`` (``x_lasso`` also a
        sequence of them, one per tau). ``x_true`` is taken from the problem when not
        given. Shapes are checked against the problem (:class:`InvalidParameter`).
        """
        if refs is None:
            raw: dict[str, Any] = {}
        elif isinstance(refs, References):
            raw = {f.name: getattr(refs, f.name) for f in fields(cls)}
        elif isinstance(refs, Mapping):
            unknown = sorted(set(refs) - set(REFERENCE_NAMES))
            if unknown:
                raise InvalidParameter(
                    f"unknown reference(s) {', '.join(map(repr, unknown))}; "
                    f"references are {', '.join(REFERENCE_NAMES)}"
                )
            raw = dict(refs)
        else:
            raise InvalidParameter(
                f"references must be a References, a dict or None, got {type(refs).__name__}"
            )
        n = problem.n
        x_true = _vector("x_true", raw.get("x_true"))
        if x_true is None:
            x_true = problem.x_true
        x_bp = _vector("x_bp", raw.get("x_bp"))
        for name, v in (("x_true", x_true), ("x_bp", x_bp)):
            if v is not None and v.shape != (n,):
                raise InvalidParameter(f"reference {name} has shape {v.shape}, expected ({n},)")
        lasso = raw.get("x_lasso")
        if isinstance(lasso, Sequence) and not isinstance(lasso, np.ndarray):
            cols = [_vector("x_lasso", c) for c in lasso]
            x_lasso = None if any(c is None for c in cols) else np.stack(cols, axis=1)  # type: ignore[arg-type]
        else:
            x_lasso = _vector("x_lasso", lasso)
        if x_lasso is not None:
            if x_lasso.ndim == 1 and k == 1:
                x_lasso = x_lasso[:, None]
            if x_lasso.shape != (n, k):
                raise InvalidParameter(
                    f"reference x_lasso has shape {x_lasso.shape}, expected ({n}, {k}): "
                    "one column per tau"
                )
        return cls(x_true=x_true, x_bp=x_bp, x_lasso=x_lasso)

    def given(self) -> tuple[str, ...]:
        """Names of the references that are present, in ``REFERENCE_NAMES`` order."""
        return tuple(name for name in REFERENCE_NAMES if getattr(self, name) is not None)
