"""The per-column state GeLMA's support rule shares between its step and its back-off.

One dataclass of per-column values (:class:`.column_state.ColumnState`): the batch narrows
it field by field when columns stop, so a field added here is narrowed with the others.
The step rule (:mod:`.support_step`) owns E, sigma and mu; the back-off watcher
(:mod:`.backoff`) its window sums and saved states, and halves ``margin``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .column_state import ColumnState

__all__ = ["SupportState", "SavedState"]

#: A column's saved iterate: (x, zeta, r, iteration).
SavedState = tuple[np.ndarray, np.ndarray, np.ndarray, int]


def _ints() -> np.ndarray:
    return np.empty(0, dtype=np.int64)


@dataclass(eq=False)
class SupportState(ColumnState):
    """Per live column (last axis of each array, one entry of each list)."""

    # -- the step rule ---------------------------------------------------------------
    cols: np.ndarray  #: original column of each live column
    tau: np.ndarray
    dt: np.ndarray
    margin: np.ndarray  #: fraction of the stability bound aimed at (halved by back-offs)
    sigma: np.ndarray  #: ``||A_E||`` or an upper bound of it; ``||A||`` before any E
    mu: np.ndarray  #: the x-step ``c^2 dt``
    E: np.ndarray  #: (n, live) the estimated support, holding every iterate's support
    E_idx: list[np.ndarray | None]  #: E's indices, None until asked after a change
    base: list[np.ndarray]  #: E's indices at the last exact estimate
    base_sigma: np.ndarray  #: ``||A_E||`` at the last exact estimate (0: none yet)
    settled: np.ndarray  #: (n, live) the iterate's support at the last settling check
    #: bound on ``max |g_i|`` off E and off ``near`` at the last look-ahead (inf: none)
    off_max: np.ndarray
    near: list[np.ndarray]  #: rows off E the last pass found near tau (fast paths)
    last_w: np.ndarray | None  #: (m, live) W of the last look-ahead (fast paths)
    met: list[np.ndarray]  #: rows of E since the last flip sample (fast paths)
    # -- the back-off watcher --------------------------------------------------------
    wmax: np.ndarray  #: largest relative residual in the current window
    prev: np.ndarray  #: (2, live) the two previous windows' maxima
    turn: np.ndarray  #: summed cosines between successive sampled steps
    growth: np.ndarray  #: summed log length ratios of the same
    #: the last sampled step: (n, live), or per column (rows, values) on the fast paths
    last_step: Any
    last_norm: Any  #: the norms of ``last_step`` (None with it)
    saved: list[list[SavedState | None]]  #: per column the states of the last two windows
    # not per column: the facts each original column's trace reports
    record: tuple[dict[str, Any], ...] = field(default=())

    @classmethod
    def start(cls, problem_n: int, problem_m: int, taus: np.ndarray, dt: np.ndarray,
              margin: float, norm: float) -> SupportState:
        """The state before the first step: E empty, sigma = ``||A||``, nothing saved."""
        k = taus.size
        return cls(
            cols=np.arange(k), tau=taus.astype(float), dt=dt, margin=np.full(k, float(margin)),
            sigma=np.full(k, norm), mu=np.empty(k),
            E=np.zeros((problem_n, k), dtype=bool), E_idx=[None] * k,
            base=[_ints()] * k, base_sigma=np.zeros(k),
            settled=np.zeros((problem_n, k), dtype=bool),
            off_max=np.full(k, np.inf), near=[_ints()] * k, last_w=None, met=[_ints()] * k,
            wmax=np.zeros(k), prev=np.full((2, k), np.inf), turn=np.zeros(k),
            growth=np.zeros(k), last_step=None, last_norm=None,
            saved=[[None, None] for _ in range(k)],
            record=tuple(
                {"dt": float(dt[j]), "margin": float(margin), "estimates": 0, "bounds": 0,
                 "backoffs": 0, "backoff_iterations": 0,
                 "scale_min": np.inf, "scale_max": 0.0} for j in range(k)))

    def indices(self, j: int) -> np.ndarray:
        """The indices of column j's E (kept until E changes)."""
        idx = self.E_idx[j]
        if idx is None:
            idx = self.E_idx[j] = np.flatnonzero(self.E[:, j])
        return idx
