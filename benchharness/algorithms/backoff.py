"""The back-off watcher of GeLMA's support rule: undo the columns whose modes grow.

Every :attr:`.SupportSettings.window` iterations a column's state is saved while its
largest relative residual ``||y - A x|| / ||y||`` over the window is not growing. An
unstable mode has a real eigenvalue below -1, so it shows as steps that reverse at every
iteration; the threshold can clip it into a bounded oscillation instead of a blow-up.
Either is caught: steps that reverse on average and do not shrink over the last
iterations of a window while the residual does not fall, two successive doublings of the
window's largest residual, or a relative residual above ``blowup`` (GeLMA's integral
action overshoots by far less). The column then goes back to the state saved two windows
earlier (before the growth began) and halves its margin; the step rule re-sizes it
(:meth:`.SupportStep.prepare`). The iterations between are spent, and counted.
"""

from __future__ import annotations

import math

import numpy as np

from .norms import column_norms
from .step_settings import SupportSettings
from .support_state import SupportState

__all__ = ["BackOff"]

_NO_COLUMNS = np.empty(0, dtype=np.int64)
_NO_COLUMNS.setflags(write=False)


class BackOff:
    """Watches the live columns of one run (its state is shared with the step rule)."""

    def __init__(self, state: SupportState, settings: SupportSettings, y: np.ndarray, *,
                 fast: bool) -> None:
        self.state = state
        self.settings = settings
        self.y = y
        #: sample the steps on the rows met instead of over n (:meth:`_sample_flip`)
        self.rows_steps = fast

    def watch(self, iteration: int, rel_residual: np.ndarray, X: np.ndarray,
              X_prev: np.ndarray, Z: np.ndarray, R: np.ndarray) -> np.ndarray:
        """Judge iterate ``iteration``; back off the columns whose modes grow or flip.

        Restores (in place) X, Z, R of the columns that back off and returns their
        indices; saves the state of the others at the end of each window.
        """
        st, cfg = self.state, self.settings
        np.maximum(st.wmax, rel_residual, out=st.wmax)
        phase = iteration % cfg.window
        if phase == 0 or phase >= cfg.window - cfg.flip_samples:
            self._sample_flip(phase, X, X_prev)
        end = phase == 0
        # the common case, inside a window and nothing blown up, tested on Python floats:
        # on k numbers each numpy call costs more than the comparisons (NaN fails them)
        if not end and all(r <= cfg.blowup for r in rel_residual.tolist()):
            return _NO_COLUMNS
        blown = ~(rel_residual <= cfg.blowup)
        if end:
            blown |= self._growing() | self._flipping()
        js = np.flatnonzero(blown)
        for b in js:
            self._back_off(int(b), iteration, X, Z, R)
        if end:
            st.prev[0] = st.prev[1]
            st.prev[1] = st.wmax
            st.wmax = np.zeros_like(st.wmax)
            st.turn = np.zeros_like(st.turn)
            st.growth = np.zeros_like(st.growth)
            backed = set(js.tolist())
            for j in range(X.shape[1]):
                if j not in backed:
                    slots = st.saved[j]
                    slots[0], slots[1] = slots[1], (X[:, j].copy(), Z[:, j].copy(),
                                                    R[:, j].copy(), iteration)
        return js

    def _above_floor(self) -> np.ndarray:
        # at round-off level (a converged column) steps and residuals are noise
        return self.state.wmax > self.settings.floor

    def _growing(self) -> np.ndarray:
        """Two successive growths of the window's largest residual by ``growth_factor``."""
        st, f = self.state, self.settings.growth_factor
        return (st.wmax > f * st.prev[1]) & (st.prev[1] > f * st.prev[0]) & self._above_floor()

    def _flipping(self) -> np.ndarray:
        """Steps reversing on average, not shrinking, and the residual not falling."""
        st, cfg = self.state, self.settings
        return ((st.turn < cfg.flip_cosine * cfg.flip_samples)
                & (st.growth >= cfg.flip_samples * math.log(cfg.flip_shrink))
                & (st.wmax > cfg.flip_residual * st.prev[1]) & self._above_floor())

    def _sample_flip(self, phase: int, X: np.ndarray, X_prev: np.ndarray) -> None:
        """Sample how the step turns: the cosine between successive steps and the log
        of their length ratio, summed over the window's last iterations.

        An unstable GeLMA mode has a real eigenvalue below -1: its steps reverse and do
        not shrink, also when the threshold clips it into a bounded (often irregular)
        oscillation. Stable modes near the bound turn by more than 90 degrees per
        iteration too, but shrink; the two sums together tell them apart.

        On the fast paths the step is taken on the rows the two iterates can occupy, not
        over n: an iterate lives on the E of the step that made it (the look-ahead sees
        to that, a back-off adds its restored support), so every row of E since the last
        sample (``met``: E then, and each growth since; settling only shrinks E) holds
        both supports; off them the step is exactly 0. Norms and inner products are then
        the same terms, zeros left out.
        """
        st = self.state
        sampled = (phase != self.settings.window - self.settings.flip_samples
                   and st.last_step is not None)
        inner: np.ndarray | None
        if self.rows_steps:
            D, now, inner = self._rows_step(X, X_prev, sampled)
        else:
            D = X - X_prev
            now = column_norms(D)
            # real data: D itself, not the copy conj() makes of a real array
            inner = np.einsum("ij,ij->j", D.conj() if D.dtype.kind == "c" else D,
                              st.last_step).real if sampled else None
        if sampled:
            before = st.last_norm  # the norms of the last step, kept with it
            moving = (now > 0) & (before > 0)
            with np.errstate(divide="ignore", invalid="ignore"):
                st.turn += np.where(moving, inner / (now * before), 0.0)
                st.growth += np.where(moving, np.log(now / before), -np.inf)
        st.last_step, st.last_norm = (None, None) if phase == 0 else (D, now)

    def _rows_step(self, X: np.ndarray, X_prev: np.ndarray, sampled: bool
                   ) -> tuple[list[tuple[np.ndarray, np.ndarray]], np.ndarray, np.ndarray]:
        """:meth:`_sample_flip`'s step on the rows met: per column (rows, x_k - x_{k-1}
        there), its norms and, when ``sampled``, ``Re <D, last>`` (on the last step's own
        rows); the rows met start again from E."""
        st = self.state
        k = X.shape[1]
        steps = []
        now = np.empty(k)
        inner = np.zeros(k)
        for j in range(k):
            rows = st.met[j]
            d = X[rows, j] - X_prev[rows, j]
            now[j] = math.sqrt(np.vdot(d, d).real)
            if sampled:
                last_rows, last = st.last_step[j]
                inner[j] = np.vdot(X[last_rows, j] - X_prev[last_rows, j], last).real
            steps.append((rows, d))
            st.met[j] = st.indices(j)
        return steps, now, inner

    def _back_off(self, j: int, iteration: int, X: np.ndarray, Z: np.ndarray,
                  R: np.ndarray) -> None:
        st = self.state
        state = st.saved[j][0] or st.saved[j][1]
        rec = st.record[st.cols[j]]
        if state is None:  # nothing saved yet: start over from x = 0, z = 0
            X[:, j] = 0
            Z[:, j] = 0
            R[:, j] = self.y
            since = 0
        else:
            X[:, j], Z[:, j], R[:, j], saved_at = state
            since = int(saved_at)
        rec["backoffs"] += 1
        rec["backoff_iterations"] += iteration - since
        st.saved[j] = [None, None] if state is None else [state, None]
        st.margin[j] *= self.settings.backoff
        st.wmax[j] = 0.0
        st.prev[:, j] = np.inf
        st.turn[j] = 0.0
        st.growth[j] = 0.0
