"""``References``: the exact answers a run is measured against, one column each in the history."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from ..errors import InvalidParameter
from ..problem import Problem

__all__ = ["References", "REFERENCE_NAMES", "bpdn_reference"]

#: The references, in the order of the history's error columns (``err_<name>``).
REFERENCE_NAMES = ("x_true", "x_bp", "x_lasso")

#: The key of the BPDN references (``x_bpdn``), one per sigma, after those above.
BPDN = "x_bpdn"


def bpdn_reference(sigma: float | None) -> str:
    """The name of the BPDN reference at ``sigma`` in a trace (``first_reached`` key, and
    ``err_<name>`` history column): ``x_bpdn@<sigma>``, sigma as the caller labelled it
    (``repr``: exact, so two sigmas never share a name); ``x_bpdn`` for one unlabelled."""
    return BPDN if sigma is None else f"{BPDN}@{float(sigma)!r}"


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
    x_bpdn : tuple of (sigma, ndarray of shape (n,)), optional
        Exact BPDN solutions, each measured against every column of the batch (BPDN does
        not depend on tau): one error column per sigma, ``err_x_bpdn@<sigma>``
        (:func:`bpdn_reference`), so that one run shared by cells at several sigmas gives
        each its own curve. ``sigma`` is a label (the runner's are noise units); None for
        one unlabelled solution (``x_bpdn``).

    The error of an iterate x to a reference r is ``||x - r|| / ||r||``, and the
    absolute ``||x||`` when ``r = 0`` (the LASSO solution for tau >= ||A^* y||_inf).
    """

    x_true: np.ndarray | None = None
    x_bp: np.ndarray | None = None
    x_lasso: np.ndarray | None = None
    x_bpdn: tuple[tuple[float | None, np.ndarray], ...] = ()

    @classmethod
    def coerce(cls, refs: References | Mapping[str, Any] | None, problem: Problem,
               k: int) -> References:
        """Validate ``refs`` (a References, a dict or None) for a batch of k taus.

        A dict may hold arrays or truth-like objects with an ``.x`` (``x_lasso`` also a
        sequence of them, one per tau; ``x_bpdn`` one of them, unlabelled, or a dict
        ``{sigma: solution}``; a solution without an ``x`` is left out). ``x_true`` is
        taken from the problem when not given. Shapes are checked against the problem
        (:class:`InvalidParameter`).
        """
        if refs is None:
            raw: dict[str, Any] = {}
        elif isinstance(refs, References):
            raw = {f.name: getattr(refs, f.name) for f in fields(cls)}
        elif isinstance(refs, Mapping):
            unknown = sorted(set(refs) - {*REFERENCE_NAMES, BPDN})
            if unknown:
                raise InvalidParameter(
                    f"unknown reference(s) {', '.join(map(repr, unknown))}; "
                    f"references are {', '.join((*REFERENCE_NAMES, BPDN))}"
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
        return cls(x_true=x_true, x_bp=x_bp, x_lasso=x_lasso,
                   x_bpdn=_bpdn(raw.get(BPDN), n))

    def given(self) -> tuple[str, ...]:
        """Names of the references that are present, in ``REFERENCE_NAMES`` order, then
        the BPDN ones (:func:`bpdn_reference`) in the order given."""
        return (*(name for name in REFERENCE_NAMES if getattr(self, name) is not None),
                *(bpdn_reference(sigma) for sigma, _ in self.x_bpdn))


def _bpdn(value: Any, n: int) -> tuple[tuple[float | None, np.ndarray], ...]:
    """``x_bpdn`` as (sigma, vector) pairs: from pairs, a ``{sigma: solution}`` dict or one
    solution; solutions without an ``x`` (a failed truth) are left out."""
    if value is None:
        return ()
    if isinstance(value, Mapping):
        items: list[tuple[Any, Any]] = list(value.items())
    elif isinstance(value, tuple) and all(isinstance(v, tuple) and len(v) == 2 for v in value):
        items = list(value)
    else:
        items = [(None, value)]
    out: list[tuple[float | None, np.ndarray]] = []
    for sigma, solution in items:
        if sigma is not None and (isinstance(sigma, bool) or not isinstance(
                sigma, (int, float, np.integer, np.floating)) or not np.isfinite(sigma)):
            raise InvalidParameter(f"reference x_bpdn is keyed by sigma, a finite number; got "
                                   f"{sigma!r}")
        v = _vector(BPDN, solution)
        if v is None:
            continue
        if v.shape != (n,):
            where = "" if sigma is None else f" at sigma {sigma!r}"
            raise InvalidParameter(f"reference x_bpdn{where} has shape {v.shape}, expected "
                                   f"({n},)")
        label = None if sigma is None else float(sigma)
        if any(label == s for s, _ in out):
            raise InvalidParameter(f"reference x_bpdn gives sigma {sigma!r} twice")
        out.append((label, np.ascontiguousarray(v)))
    return tuple(out)
