"""GeLMA's default step: sized for the support the iterate lives on, with a back-off.

Why not the whole matrix
------------------------
On a fixed support S GeLMA is a linear map, stable exactly when ``dt < 1`` and
``mu ||A_S||^2 (1 - dt/2) < 2`` (``mu = c^2 dt``, the x-step in the problem's units;
derivation in :func:`.steps.gelma_step`). Bounding ``||A_S||`` by ``||A||`` is safe but
slow: the iterate lives on sparse supports, where ``||A_S||`` is close to the largest
column norm for incoherent columns and far below ``||A||`` (the paper's imaging matrix:
``||A||^2 ~ 56 ||A_S||^2``), and the slowest modes decay like ``1 - mu sigma_min^2
(1 - dt) / 2``, so a step 7x too small costs 7x the iterations.

The rule in three parts
-----------------------
One per-column state (:class:`.support_state.SupportState`, narrowed by the batch field by
field) is shared by

- the ``||A_E||`` oracle (:mod:`.support_norm`): exact, Lanczos or power estimates of the
  norm of a column set, and an upper bound of a grown one;
- the step rule (this module, :class:`SupportStep`): the look-ahead, the step on E,
  settling and dt by alpha, below;
- the back-off watcher (:mod:`.backoff`).

Their tuned numbers are the fields of one frozen :class:`.step_settings.SupportSettings`
(:data:`.step_settings.SETTINGS`), each with where it was measured.

The step rule (per tau column of the batch)
-------------------------------------------
1. **Look-ahead support.** The step is sized for the support it acts on, before it is
   taken. For ``x_i = 0`` the new entry ``eta_{mu tau}(mu g_i)`` is nonzero iff
   ``|g_i| > tau``, whatever ``mu`` is, so the coordinates a step brings in are known
   from the gradient ``g = A^*(zeta + r)`` alone. The rule keeps a set ``E`` (the
   estimated support, always containing the iterate's support) and ``sigma = ||A_E||_2``;
   when a step would leave ``E``, ``E`` grows by the new coordinates and ``sigma`` is
   recomputed before the step is taken, at the new ``mu``: no product is spent on a
   step that is thrown away. Between exact estimates a grown E is sized by an upper
   bound of its norm (:meth:`.SupportNorm.bound`) while the bound is within
   ``reestimate`` of the last exact value.
2. **The step on E**: ``mu = 2 margin / (sigma^2 (1 - dt/2))``, i.e. ``c = T / sigma``
   with ``T^2 = 2 margin / (dt (1 - dt/2))`` and ``margin =`` :data:`SUPPORT_MARGIN`.
3. **Settling.** The support of the early iterations is wider than the final one; when
   the iterate's support has been the same over :data:`SETTLE` iterations and is
   smaller than ``E``, ``E`` becomes that support and the step grows back.
4. **dt by alpha** (and by whether the data are complex). For ``alpha >= 1`` x stays 0
   for ``(alpha - 1) / dt`` iterations and the multiplier then drifts towards its limit
   at the rate ``dt`` (``||A^* zeta|| ~ tau``), so iterations grow like ``alpha / dt``;
   the slow modes favour small dt (their decay ``mu sigma_min^2 (1 - dt) / 2`` at the
   bound is ``(1 - dt) / (1 - dt/2)`` times ``margin sigma_min^2 / sigma^2``).
   :func:`default_dt` trades the two: real data ``dt = 0.5`` up to ``alpha = 2``, 0.75
   at 20 and 0.9 from 200 on; complex data one knot earlier (0.75 at 2, 0.9 from 20).
5. **Back-off** (:mod:`.backoff`): a column whose modes grow goes back to a saved state
   with half its margin; E takes in the restored support and the step is re-sized.

Changing ``c`` never needs a rescaling of the multiplier: in the problem's units the
iteration is ``x' = eta_{mu tau}(x + mu A^*(zeta + r))``, ``zeta' = zeta + dt r``, whose
fixed points (``r = 0``, ``A^* zeta in tau d||x||_1``) do not depend on ``mu`` or dt,
so ``zeta`` carries over as it is (``z = c zeta`` in the scaled units of the paper).

The fast paths (one switch, :attr:`.SupportSettings.fast_paths`; on by default from
:data:`.fused.FUSED_MIN_ROWS` unknowns): the look-ahead's compiled pass and its drift
bound (:meth:`SupportStep.look_ahead`) and the back-off's steps on the rows met. They
give the plain paths' iterates.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from ..problem import Problem
from .backoff import BackOff
from .fused import above_outside, fused_layout, rows_above_outside, small_route
from .norms import column_norms
from .step_settings import SETTINGS as _DEFAULTS
from .step_settings import SupportSettings
from .support_norm import SupportNorm
from .support_state import SupportState

_NO_ROWS = np.empty(0, dtype=np.int64)
_NO_ROWS.setflags(write=False)

__all__ = ["SupportStep", "SupportNorm", "SupportSettings", "SupportState", "default_dt",
           "SETTINGS", "SUPPORT_MARGIN", "SETTLE", "WINDOW", "BLOWUP", "BACKOFF"]

#: The settings :class:`SupportStep` uses unless given others.
SETTINGS = _DEFAULTS

# the public names of earlier versions, read from the settings
SUPPORT_MARGIN = SETTINGS.margin
SETTLE = SETTINGS.settle
WINDOW = SETTINGS.window
BLOWUP = SETTINGS.blowup
BACKOFF = SETTINGS.backoff


def default_dt(alpha: float, *, complex_data: bool = False,
               settings: SupportSettings | None = None) -> float:
    """The dt of the support rule at ``alpha``, piecewise linear in ``log10(alpha)``.

    Real data: 0.5 up to alpha = 2, 0.75 at 20, 0.9 from 200. Complex data: 0.5 up to
    alpha = 1, 0.75 at 2, 0.9 from 20 (one knot earlier); where the knots come from:
    :attr:`.SupportSettings.dt_values`.
    """
    cfg = SETTINGS if settings is None else settings
    knots = cfg.dt_knots_complex if complex_data else cfg.dt_knots_real
    return float(np.interp(math.log10(alpha), knots, cfg.dt_values))


class SupportStep:
    """The support rule for one batched GeLMA run: the step on E of each live column.

    Its per-column values are in :attr:`state` (which the batch narrows); the facts a
    trace reports (scales used, estimates, back-offs) are kept per original column in
    ``state.record``.
    """

    def __init__(self, problem: Problem, taus: np.ndarray, alphas: np.ndarray, *,
                 dt: float | None, margin: float,
                 settings: SupportSettings | None = None) -> None:
        cfg = self.settings = SETTINGS if settings is None else settings
        self.problem = problem
        self.support_norm = SupportNorm(problem, cfg)
        dts = np.array([default_dt(a, complex_data=problem.is_complex, settings=cfg)
                        if dt is None else dt for a in alphas])
        self.state = SupportState.start(problem.n, problem.m, taus, dts, margin,
                                        self.support_norm.norm)
        self.fast = cfg.fast(problem.n)
        self._ahead = cfg.ahead if problem.n >= cfg.ahead_min_rows else 0.0
        self.backoff = BackOff(self.state, cfg, problem.y, fast=self.fast)
        # an upper bound on ||A|| for the look-ahead's drift bound (its round-off term)
        estimate = problem.norm_estimate
        self._norm_bound = (estimate.value / (1.0 - estimate.rtol) if estimate.rtol < 1
                            else np.inf)
        # and on every column's norm, for its drift term: ||A|| where no better is known
        self._column_bound = (min(_largest_column_norm(problem), self._norm_bound)
                              if self.fast else self._norm_bound)
        self._set_mu(np.arange(taus.size))
        for j in range(taus.size):
            self._note(j)

    # -- the loop's hooks (gelma) -----------------------------------------------------
    def prepare(self, iteration: int, rel_residual: np.ndarray, s: Any, R: np.ndarray) -> None:
        """Before the step from iterate ``iteration``: the back-off's watch (which may
        restore ``s.X``, ``s.Z`` and R of a column in place; E then takes in the
        restored support) and the settling of E."""
        for j in self.backoff.watch(iteration, rel_residual, s.X, s.X_prev, s.Z, R):
            self._grow(int(j), s.X[:, j] != 0)
        self.settle(s.X, iteration)

    @property
    def mu(self) -> np.ndarray:
        """The x-step ``c^2 dt`` of the live columns."""
        return self.state.mu

    @property
    def dt(self) -> np.ndarray:
        """dt of the live columns."""
        return self.state.dt

    @property
    def threshold(self) -> np.ndarray:
        """``mu tau`` of the live columns: the step's threshold."""
        return self.state.mu * self.state.tau

    # -- the step ------------------------------------------------------------------------
    def target(self, j: np.ndarray | int) -> np.ndarray:
        """``T = ||c A_E||`` aimed at: ``T^2 dt (1 - dt/2) = 2 margin``."""
        dt = self.state.dt[j]
        return np.sqrt(2.0 * self.state.margin[j] / (dt * (1.0 - dt / 2.0)))

    def _set_mu(self, js: np.ndarray) -> None:
        st = self.state
        c = self.target(js) / np.maximum(st.sigma[js], np.finfo(float).tiny)
        st.mu[js] = c * c * st.dt[js]

    def _note(self, j: int) -> None:
        st = self.state
        rec = st.record[st.cols[j]]
        c = float(math.sqrt(st.mu[j] / st.dt[j]))
        rec["scale_min"] = min(rec["scale_min"], c)
        rec["scale_max"] = max(rec["scale_max"], c)
        rec["scale"] = c
        rec["support_norm"] = float(st.sigma[j])
        rec["margin_final"] = float(st.margin[j])

    def look_ahead(self, G: np.ndarray, W: np.ndarray) -> np.ndarray:
        """Before the step from the gradient ``G = A^*(zeta + r)`` (n, live), ``W = zeta + r``
        (m, live): the columns whose step would bring in coordinates outside E. E takes
        them in, sigma and mu follow, so the step is taken once, at the mu of the support
        it acts on.

        Outside E the iterate is 0, and ``eta_{mu tau}(mu g_i)`` is nonzero only if
        ``|g_i| > tau``; the test allows for the rounding of ``mu g_i`` and ``mu tau``
        (:attr:`.SupportSettings.lookahead_rtol`), so E may take in a coordinate the step
        leaves at 0, never miss one it brings in. A column that grows takes in every row
        with ``|g_i| > tau (1 - ahead)`` (from ``ahead_min_rows`` unknowns on; the rows of
        its next growths). Returns the columns' indices (over the live ones).

        On the fast paths, a column whose gradient provably stays below tau off E skips
        the pass over n. The rows the last pass found near tau (above the admission
        share, below tau: ``state.near``) are read from G; every other row off E had
        ``|g_i|`` at most ``b`` at the last look-ahead,
        and ``|g_i - g'_i| = |a_i^* (W - W')| <= ||a_i|| ||W - W'||``, so it is now at most
        ``b + max_i ||a_i|| ||W - W'||`` plus the transforms' round-off (``drift_roundoff``
        of ``||A|| ||W||``, by the upper bound of ``Problem.norm_estimate``), an m-sized
        computation; E only grows between passes (settling, which shrinks it, forgets the
        bound). As GeLMA converges W settles and the pass is rarely needed.
        """
        st, cfg = self.state, self.settings
        # the share of tau above which a row leaves E's complement; a column that grows
        # takes in the rows near tau too (SupportSettings.ahead)
        leave_share = 1.0 - cfg.lookahead_rtol
        admit_share = 1.0 - max(self._ahead, cfg.lookahead_rtol)
        if not (self.fast and fused_layout(G)):
            # on Python floats: the products numpy would form, without its calls on k
            # numbers, the common case being no growth
            js = [j for j, tau in enumerate(st.tau.tolist())
                  if self._leaves(G, j, tau * leave_share)]
            for j in js:
                self._grow(j, np.abs(G[:, j]) > float(st.tau[j]) * admit_share)
            return np.asarray(js, dtype=np.int64)
        thr = st.tau * leave_share
        admit = st.tau * admit_share
        # one compiled pass over the rows off E finds the new rows (.fused), and E's
        # indices are extended, not searched again, unless the bound rules them out
        if st.last_w is not None and st.last_w.shape == W.shape:
            drift = (self._column_bound * column_norms(W - st.last_w)
                     + self._norm_bound * cfg.drift_roundoff * column_norms(W))
            st.off_max += drift
        else:
            st.off_max[:] = np.inf
        st.last_w = W
        grown = []
        for j in range(G.shape[1]):
            rows_near = st.near[j]
            if st.off_max[j] < thr[j] and not (
                    rows_near.size and float(np.max(np.abs(G[rows_near, j]))) > thr[j]):
                continue
            skip = st.indices(j)
            new, st.off_max[j] = rows_above_outside(G, j, skip, float(admit[j]))
            st.near[j] = new
            if not new.size:
                continue
            top = float(np.max(np.abs(G[new, j])))
            if top <= thr[j]:  # only rows near tau: no growth; they are read, the rest bounded
                continue
            st.near[j] = _NO_ROWS
            st.E[new, j] = True
            st.E_idx[j] = np.union1d(skip, new)
            self._meet(j)
            self._estimate(j, grown=True)
            grown.append(j)
        return np.asarray(grown, dtype=np.int64)

    @property
    def held(self) -> Callable[[], list[np.ndarray]] | None:
        """On the fast paths, the rows of each live column's E, which hold the iterate's
        nonzeros after every step (the look-ahead sees to that; a back-off's restored
        support and settling keep it so), for the history's measures; else None."""
        return self._held if self.fast else None

    def _held(self) -> list[np.ndarray]:
        st = self.state
        return [st.indices(j) for j in range(st.tau.size)]

    def _grow(self, j: int, rows: np.ndarray) -> None:
        """Column j's E takes in the rows of the mask ``rows``; its step is re-sized."""
        st = self.state
        st.E[:, j] |= rows
        st.E_idx[j] = None
        self._meet(j)
        self._estimate(j, grown=True)

    def _leaves(self, G: np.ndarray, j: int, thr: float) -> bool:
        """Whether ``max |G[i, j]|`` over the coordinates outside column j's E is above
        ``thr``: by one compiled pass where small iterates take the compiled loops
        (:func:`.fused.above_outside`, numpy's answer), else, or when that pass leaves
        it open, by :meth:`_outside_max`."""
        if fused_layout(G) and small_route():
            above = above_outside(G, j, self.state.indices(j), thr)
            if above is not None:
                return above
        return self._outside_max(G[:, j], j) > thr

    def _outside_max(self, g: np.ndarray, j: int) -> float:
        """``max |g_i|`` over the coordinates outside column j's E (0 when none).

        E is small and its indices are kept: the moduli are taken once, E's set to 0 and
        the largest read (three numpy calls, each costing microseconds on a small problem,
        where setting E aside in g and putting it back took five; the same maximum).
        """
        moduli = np.abs(g)
        moduli[self.state.indices(j)] = 0
        return float(moduli.max())

    def _meet(self, j: int) -> None:
        """Column j's E has grown: its rows join those the iterates may occupy."""
        if self.fast:
            st = self.state
            st.met[j] = np.union1d(st.met[j], st.indices(j))

    def settle(self, X: np.ndarray, iteration: int) -> None:
        """Every ``settle`` iterations: a support unchanged since the last call and
        smaller than E becomes E (the step grows back)."""
        if iteration % self.settings.settle:
            return
        st = self.state
        S = X != 0
        same = ~np.not_equal(S, st.settled).any(axis=0)
        smaller = np.not_equal(S, st.E).any(axis=0)
        for j in np.flatnonzero(same & smaller):
            st.E[:, j] = S[:, j]
            st.E_idx[j] = None
            st.off_max[j] = np.inf  # E shrank: the rows off it are more
            self._estimate(int(j))
        st.settled = S

    def _estimate(self, j: int, *, grown: bool = False) -> None:
        """Re-size column j's step for its E: from the upper bound of a grown E while it
        is within ``reestimate`` of the last exact value, else exactly. An upper bound
        only makes the step smaller, so the stability condition on E still holds."""
        st, cfg = self.state, self.settings
        rec = st.record[st.cols[j]]
        E = st.indices(j)
        if grown and st.base_sigma[j] > 0 and E.size >= cfg.bound_min_support:
            bound = self.support_norm.bound(st.base[j], E, float(st.base_sigma[j]))
            limit = (1.0 + cfg.reestimate) * st.base_sigma[j] ** 2
            if bound is not None and bound * bound <= limit:
                st.sigma[j] = bound
                self._set_mu(np.array([j]))
                rec["bounds"] += 1
                self._note(j)
                return
        sigma = self.support_norm(E)
        if sigma > 0:
            st.sigma[j] = sigma
            self._set_mu(np.array([j]))
            st.base[j] = E
            st.base_sigma[j] = sigma
        rec["estimates"] += 1
        self._note(j)

    def info(self, col: int, tau: float) -> dict[str, Any]:
        """The facts of original column ``col`` for its ``Trace.info``."""
        rec = dict(self.state.record[col])
        c = rec["scale"]
        rec.update(step_rule="support", scaled_norm=c * rec["support_norm"],
                   primal_step=c * c * rec["dt"], tau_scaled=c * c * tau,
                   stability=rec["dt"] * (c * rec["support_norm"]) ** 2
                   * (1.0 - rec["dt"] / 2.0) / 2.0)
        return rec


#: Relative allowance for the round-off of a largest column norm computed from A.
_COLUMN_NORM_RTOL = 1e-12


def _largest_column_norm(problem: Problem) -> float:
    """An upper bound on ``max_i ||a_i||`` from an operator's ``column_norms()`` closed
    form (the partial DCT: ``sqrt(m / n)`` against ``||A|| = 1``, so the look-ahead's
    pass is skipped that much sooner); inf otherwise, and the caller keeps ``||A||``. A
    dense A's columns would cost a pass over A, a product's work, where a skipped pass
    saves a pass over n."""
    A = getattr(problem, "original", problem).A  # a counted view's: reading A is no product
    norms = getattr(A, "column_norms", None) if problem.is_operator else None
    if norms is None:
        return math.inf
    return float(np.max(norms())) * (1.0 + _COLUMN_NORM_RTOL)
