"""``Trace``: what one run of an iterative method at one tau produced."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from ..vocabulary import TraceStatus

__all__ = ["Trace", "TRACE_STATUSES", "HISTORY_COLUMNS"]

#: The statuses a trace can end with (:class:`~benchharness.vocabulary.TraceStatus`).
TRACE_STATUSES: tuple[str, ...] = tuple(TraceStatus)

#: Columns of ``Trace.history`` (one row per recorded iteration). A reference that
#: was not given has an all-NaN error column. Each BPDN reference given adds its own
#: column after these, ``err_x_bpdn@<sigma>`` (:func:`.references.bpdn_reference`).
HISTORY_COLUMNS = (
    "iteration",      # 1-based iteration count after which the row was recorded
    "err_x_true",     # ||x_k - x_true|| / ||x_true||
    "err_x_bp",       # ||x_k - x_bp|| / ||x_bp||
    "err_x_lasso",    # ||x_k - x_lasso(tau)|| / ||x_lasso(tau)||
    "residual",       # ||A x_k - y|| / ||y||
    "objective",      # own objective (BP: ||x||_1; LASSO: tau||x||_1 + .5||Ax-y||^2)
    "support_size",   # number of nonzero entries of x_k
)


@dataclass(frozen=True, eq=False)
class Trace:
    """Result of one method at one tau.

    ``iterations`` counts the iterations done; ``status`` is one of ``TRACE_STATUSES``.
    ``history`` has the ``HISTORY_COLUMNS``. ``seconds`` is the wall time of the
    iterations alone (history recording excluded where it could be).
    """

    algorithm: str
    x: np.ndarray
    iterations: int
    status: str
    tau: float
    alpha: float
    history: pd.DataFrame
    seconds: float = float("nan")
    message: str = ""
    #: reference name ('x_true', 'x_bp', 'x_lasso', 'x_bpdn@<sigma>') -> {eps: first
    #: iteration k with err_k <= eps}, for every eps in ``vocabulary.EPSILONS`` that was
    #: reached. Exact even where ``history`` is subsampled.
    first_reached: dict[str, dict[float, int]] = field(default_factory=dict)
    info: dict[str, Any] = field(default_factory=dict)  # step size dt, L, scaling, ...
    #: The method's estimate of a BP dual vector at the returned x, shape (m,), any scale:
    #: GeLMA's multiplier ``z + y - A x`` (its fixed point has ``A^*(z + r) in tau d||x||_1``),
    #: ISTA/FISTA's ``y - A x``. Feeds the certified bound ``bh.truth.lower_bound``; None:
    #: the metrics use ``y - A x``.
    dual: np.ndarray | None = None
    #: Columns applied by A or A* for this tau (:mod:`.products`): the batch's products of
    #: this column, plus its equal share of products made for the whole batch. None: not
    #: counted (a user's solver that worked on the entries of A, :func:`benchharness.method`).
    products: int | None = 0

    @property
    def converged(self) -> bool:
        return self.status == TraceStatus.CONVERGED
