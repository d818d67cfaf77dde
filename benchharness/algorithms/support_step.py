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

The rule (per tau column of the batch)
--------------------------------------
1. **Look-ahead support.** The step is sized for the support it acts on, before it is
   taken. For ``x_i = 0`` the new entry ``eta_{mu tau}(mu g_i)`` is nonzero iff
   ``|g_i| > tau``, whatever ``mu`` is, so the coordinates a step brings in are known
   from the gradient ``g = A^*(zeta + r)`` alone. The rule keeps a set ``E`` (the
   estimated support, always containing the iterate's support) and ``sigma = ||A_E||_2``;
   when a step would leave ``E``, ``E`` grows by the new coordinates and ``sigma`` is
   recomputed before the step is taken, at the new ``mu``: no product is spent on a
   step that is thrown away.
2. **The step on E**: ``mu = 2 margin / (sigma^2 (1 - dt/2))``, i.e. ``c = T / sigma``
   with ``T^2 = 2 margin / (dt (1 - dt/2))`` and ``margin =`` :data:`SUPPORT_MARGIN`.
3. **Settling.** The support of the early iterations is wider than the final one; when
   the iterate's support has been the same over :data:`SETTLE` iterations and is
   smaller than ``E``, ``E`` becomes that support and the step grows back.
4. **dt by alpha** (and by whether the data are complex). For ``alpha >= 1`` x stays 0
   for ``(alpha - 1) / dt`` iterations and
   the multiplier then drifts towards its limit at the rate ``dt`` (``||A^* zeta|| ~
   tau``), so iterations grow like ``alpha / dt``; the slow modes favour small dt
   (their decay ``mu sigma_min^2 (1 - dt) / 2`` at the bound is ``(1 - dt) / (1 - dt/2)``
   times ``margin sigma_min^2 / sigma^2``). :func:`default_dt` trades the two:
   real data ``dt = 0.5`` up to ``alpha = 2``, 0.75 at 20 and 0.9 from 200 on; complex
   data one knot earlier (0.75 at 2, 0.9 from 20).
5. **Back-off.** Every :data:`WINDOW` iterations the column's state is saved while its
   largest relative residual ``||y - A x|| / ||y||`` over the window is not growing.
   An unstable mode has a real eigenvalue below -1, so it shows as steps that reverse
   at every iteration; the threshold can clip it into a bounded oscillation instead of
   a blow-up. Either is caught: steps that reverse on average and do not shrink over
   the last iterations of a window while the residual does not fall, two successive
   doublings of the window's
   largest residual, or a relative residual above :data:`BLOWUP` (GeLMA's integral
   action overshoots by far less). The column then goes back to the state saved two
   windows earlier (before the growth began), halves its margin and goes on. The
   iterations between are spent, and counted.

Changing ``c`` never needs a rescaling of the multiplier: in the problem's units the
iteration is ``x' = eta_{mu tau}(x + mu A^*(zeta + r))``, ``zeta' = zeta + dt r``, whose
fixed points (``r = 0``, ``A^* zeta in tau d||x||_1``) do not depend on ``mu`` or dt,
so ``zeta`` carries over as it is (``z = c zeta`` in the scaled units of the paper).

``||A_E||_2`` is exact for a dense A (the eigenvalues of the smaller Gram matrix of
``A_E``); for an operator, or a support too large to slice, it is a power iteration on
``P_E A^* A P_E`` (a lower bound, hence the back-off), never above ``||A||``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import scipy.sparse.linalg

from ..problem import Problem
from .fused import FUSED_MIN_ROWS, rows_above_outside, takes_fused
from .norms import column_norms

__all__ = ["SupportStep", "SupportNorm", "default_dt", "SUPPORT_MARGIN", "SETTLE", "WINDOW",
           "BLOWUP", "BACKOFF"]

#: Fraction of the stability bound on E the rule aims at. Below the whole-matrix rule's
#: 0.9 because E is exact, not an upper bound, and because it tames the overshoot when x
#: enters after the multiplier has accumulated (alpha >= 1): at 0.9 the error to x_true
#: peaked at 1.50 on noisy Gaussian data, at 0.8 at 1.36, for 1-7 % more iterations.
SUPPORT_MARGIN = 0.8

#: Iterations over which an unchanged support counts as settled.
SETTLE = 10

#: Iterations per back-off window (state saved at the end of each).
WINDOW = 25

#: A relative residual above this is a blow-up (GeLMA's overshoot stays below ~2).
BLOWUP = 10.0

#: Factor applied to the margin at each back-off.
BACKOFF = 0.5

#: Iterations at the end of each window at which the step's reversals are sampled.
_FLIP_SAMPLES = 4

#: Relative residual below which a column counts as converged for the back-off's tests.
_FLOOR = 1e-9

#: Relative slack of the look-ahead test ``|g_i| > tau (1 - rtol)``: far above the few
#: ulps by which the rounding of ``mu g_i`` and ``mu tau`` can move the threshold's test.
_LOOKAHEAD_RTOL = 1e-12

#: The transforms' round-off in the look-ahead's bound, relative to ``||A|| ||W||`` (an FFT
#: of length n rounds to about ``log2(n)`` eps; 10^-12 is far above it).
_DRIFT_ROUNDOFF = 1e-12

#: Between two exact ``||A_E||`` of a column, E grows under an upper bound
#: (:meth:`SupportNorm.bound`) while its square stays within this fraction of the last
#: exact value: the step is then at most this fraction below the exact rule's.
REESTIMATE = 0.1

#: More new columns than this since the last exact estimate: estimate exactly.
_BOUND_NEW_MAX = 256

#: The bound stands in for the exact ``||A_E||`` only once E has this many columns: below,
#: the exact eigenvalue problem (``|E|^3`` work) costs less than a product at the sizes
#: where it matters, and the step stays the exact rule's (the iterates of small problems
#: are those of the exact rule).
BOUND_MIN_SUPPORT = 256

#: Relative residual of the Lanczos top eigenvalue of large Gram blocks (:meth:`SupportNorm._top`).
_LANCZOS_RTOL = 1e-8

#: Entries kept for the exact ``||A_E||``, at most: of the columns met (m x |K|, a dense A
#: or an operator with ``columns``) and of their Gram matrix (|K|^2): 400 MB each.
_KEPT_ENTRIES = 50_000_000


def default_dt(alpha: float, *, complex_data: bool = False) -> float:
    """The dt of the support rule at ``alpha``, piecewise linear in ``log10(alpha)``.

    Real data: 0.5 up to alpha = 2, 0.75 at 20, 0.9 from 200. Complex data: 0.5 up to
    alpha = 1, 0.75 at 2, 0.9 from 20 (one knot earlier). The knots are the best dt of
    the grid {0.25, 0.5, 0.75, 0.9} measured at alpha = 0.5, 2, 20 and 200 over the
    families of ``benchmarks/bench_gelma_step.py``: on every complex instance (Gaussian,
    certified, the imaging matrices) the best dt at alpha = 2 and 20 was a knot above
    that of every real one.
    """
    knots = _DT_KNOTS_COMPLEX if complex_data else _DT_KNOTS_REAL
    return float(np.interp(math.log10(alpha), knots, _DT_VALUES))


_DT_VALUES = (0.5, 0.5, 0.75, 0.9)
_DT_KNOTS_REAL = (0.0, math.log10(2.0), math.log10(20.0), math.log10(200.0))
_DT_KNOTS_COMPLEX = (-1.0, 0.0, math.log10(2.0), math.log10(20.0))


class SupportNorm:
    """``||A_E||_2`` for index sets E of one problem.

    Exact when the Gram matrix of A can be had cheaply: from an operator's
    ``gram(left, right)`` closed form (the partial DCT: two lookups per entry), or from
    the columns of a dense A or of an operator with ``columns(idx)``. The Gram matrix of
    the columns met so far is kept and extended by the new ones only (``|K| |N|`` entries
    for N new columns, K kept, each a lookup or an m-term product), so the successive E
    of a run never recompute a block; ``||A_E||^2`` is the top eigenvalue of its E
    block: all eigenvalues below :data:`BOUND_MIN_SUPPORT` columns, above by Lanczos
    warm-started from the last top eigenvector (:meth:`_top`). Otherwise, or once the
    kept Gram matrix would pass :data:`_KEPT_ENTRIES`, a power iteration on
    ``P_E A^* A P_E`` warm-started from the last vector (a lower bound, hence the back-off
    and a 2 % inflation). Never above ``||A||``.
    """

    def __init__(self, problem: Problem) -> None:
        self.problem = problem
        A = problem.A
        self._columns = ((lambda idx: A[:, idx]) if not problem.is_operator
                         else getattr(A, "columns", None))
        self._gram = getattr(A, "gram", None) if problem.is_operator else None
        self.norm = float(problem.norm)
        self._pos = np.full(problem.n, -1, dtype=np.int64)  # index -> row of the Gram
        self._kept = np.empty(0, dtype=np.int64)  # the indices of the Gram's rows
        self._B = np.empty((problem.m, 0), dtype=problem.dtype)  # room for the columns met
        # room for the kept Gram matrix, grown geometrically: it is the (used x used)
        # top-left corner (_G), extended in place instead of copied at each growth
        self._room = np.empty((0, 0), dtype=problem.dtype)
        self._top_vector = np.empty(0, dtype=problem.dtype)  # over the Gram's rows
        self._v: np.ndarray | None = None  # the power iteration's last vector

    def __call__(self, E: np.ndarray) -> float:
        """``||A_E||_2`` for E a boolean mask (n,) or its indices, ascending."""
        idx = _as_indices(E)
        if idx.size == 0:
            return 0.0
        if idx.size >= BOUND_MIN_SUPPORT and self._extend(idx) and idx.size == self._kept.size:
            # E is every column kept (E only grew): its Gram block is the kept matrix
            # itself in the kept order (a permutation of E's, the same spectrum), copied
            # whole instead of gathered (Lanczos on the strided view runs 2x slower)
            kept = np.ascontiguousarray(self._G)
            return min(math.sqrt(max(self._top(kept, self._kept), 0.0)), self.norm)
        G = self._block(idx, idx)
        if G is not None:
            return min(math.sqrt(max(self._top(G, idx), 0.0)), self.norm)
        return self._power(idx)

    def _top(self, G: np.ndarray, idx: np.ndarray) -> float:
        """The top eigenvalue of the Gram block G of the columns idx.

        Small blocks: every eigenvalue (``|E|^3`` work, exact to round-off). From
        :data:`BOUND_MIN_SUPPORT` columns on, Lanczos (ARPACK) to a residual of
        :data:`_LANCZOS_RTOL`, started from the last top eigenvector on the columns it
        shares with idx: the successive E of a run differ by a few columns, so it
        converges in a few restarts, where the dense problem costs ``|E|^3`` each time.
        Lanczos finds the top of the spectrum first and the residual bounds the distance
        to an eigenvalue, so the value is raised by it; a value short of the top (only if
        the start vector nearly misses its eigenvector) makes the step too large by the
        gap, as the power iteration of operators without a Gram matrix can, and the
        back-off is there for both. An ARPACK failure falls back to the dense problem.
        """
        if idx.size < BOUND_MIN_SUPPORT:
            return float(np.linalg.eigvalsh(G)[-1])
        pos = self._pos[idx]
        kept = bool(np.all(pos >= 0))  # else G came from the operator's gram directly
        v0 = self._top_vector[pos] if kept else np.zeros(0)
        if not np.any(v0):
            v0 = np.ones(idx.size, dtype=G.dtype)
        try:
            vals, vecs = scipy.sparse.linalg.eigsh(G, k=1, which="LA", v0=v0,
                                                   tol=_LANCZOS_RTOL)
        except scipy.sparse.linalg.ArpackError:  # no convergence, or no shift applied
            return float(np.linalg.eigvalsh(G)[-1])
        if kept:
            self._top_vector[:] = 0
            self._top_vector[pos] = vecs[:, 0]
        top = float(vals[0])
        return top * (1.0 + _LANCZOS_RTOL)

    @property
    def _G(self) -> np.ndarray:
        """The kept Gram matrix (a view of its room)."""
        used = self._kept.size
        return self._room[:used, :used]

    def _block(self, left: np.ndarray, right: np.ndarray) -> np.ndarray | None:
        """The Gram block ``(A^* A)[left][:, right]`` from the kept Gram matrix, extended
        as needed; from the operator's ``gram`` directly once the kept one would be too
        large; None when neither ``gram`` nor columns are available."""
        if self._extend(np.union1d(left, right)):
            return self._G[np.ix_(self._pos[left], self._pos[right])]
        if self._gram is not None and left.size * right.size <= _KEPT_ENTRIES:
            return np.asarray(self._gram(left, right), dtype=self.problem.dtype)
        return None

    def bound(self, base: np.ndarray, E: np.ndarray, base_norm: float) -> float | None:
        """An upper bound on ``||A_E||_2`` from ``||A_B||_2 = base_norm`` of a subset
        ``B = base`` of E, without an eigenvalue problem of E's size (B and E boolean
        masks or indices, ascending).

        With ``N = E \\ B``, the Gram matrix of ``A_E`` is ``[[G_BB, G_BN], [G_NB, G_NN]]``
        and its top eigenvalue is at most that of ``[[a I, Q], [Q^*, b I]]``, ``a =
        ||A_B||^2``, ``b = ||A_N||^2``, ``||Q||_2 <= q = ||G_BN||_F``:
        ``(a + b) / 2 + sqrt(((a - b) / 2)^2 + q^2)``. None when no Gram block can be
        had (an operator without ``gram`` or ``columns``, too many kept) or N is large.
        """
        base = _as_indices(base)
        new = np.setdiff1d(_as_indices(E), base, assume_unique=True)
        if new.size == 0:
            return base_norm
        if new.size > _BOUND_NEW_MAX:
            return None
        G_nn = self._block(new, new)
        G_bn = self._block(base, new)
        if G_nn is None or G_bn is None:
            return None
        b = max(float(np.linalg.eigvalsh(G_nn)[-1]), 0.0)
        q = float(np.linalg.norm(G_bn))
        a = base_norm * base_norm
        top = (a + b) / 2.0 + math.sqrt(((a - b) / 2.0) ** 2 + q * q)
        return min(math.sqrt(top), self.norm)

    def _extend(self, idx: np.ndarray) -> bool:
        """Make every column of idx part of the kept Gram matrix; False if too large or
        neither ``gram`` nor columns are available."""
        new = idx[self._pos[idx] < 0]
        if new.size == 0:
            return True
        if self._gram is None and self._columns is None:
            return False
        used, m = self._kept.size, self.problem.m
        total = used + new.size
        if total * total > _KEPT_ENTRIES or (self._gram is None and m * total > _KEPT_ENTRIES):
            return False
        if self._gram is not None:  # the closed form: no columns needed
            BC = np.asarray(self._gram(self._kept, new), dtype=self.problem.dtype)
            CC = np.asarray(self._gram(new, new), dtype=self.problem.dtype)
        else:
            if total > self._B.shape[1]:  # grow the room geometrically: no copy a call
                room = min(max(2 * total, 16), max(_KEPT_ENTRIES // m, total))
                B = np.empty((m, room), dtype=self.problem.dtype, order="F")
                B[:, :used] = self._B[:, :used]
                self._B = B
            C = np.asarray(self._columns(new), dtype=self.problem.dtype)  # type: ignore[misc]
            BC = self._B[:, :used].conj().T @ C
            CC = C.conj().T @ C
            self._B[:, used:total] = C
        if total > self._room.shape[0]:
            cap = min(max(2 * total, 64), max(math.isqrt(_KEPT_ENTRIES), total))
            room = np.empty((cap, cap), dtype=self.problem.dtype)
            room[:used, :used] = self._room[:used, :used]
            self._room = room
        self._room[:used, used:total] = BC
        self._room[used:total, :used] = BC.conj().T
        self._room[used:total, used:total] = CC
        self._pos[new] = used + np.arange(new.size)
        self._kept = np.concatenate([self._kept, new])
        self._top_vector = np.concatenate([self._top_vector, np.zeros(new.size, self._room.dtype)])
        return True

    def _power(self, idx: np.ndarray, steps: int = 30, rtol: float = 1e-3) -> float:
        p = self.problem
        mask = np.zeros(p.n, dtype=bool)
        mask[idx] = True
        v = self._v
        if v is None or not np.any(v[mask]):
            v = np.random.default_rng(0).standard_normal(p.n).astype(p.dtype)
        v = np.where(mask, v, 0)
        v /= _norm(v)
        est = 0.0
        for _ in range(steps):
            w = p.rmatvec(p.matvec(v)) * mask
            wn = _norm(w)
            if wn == 0.0:
                return 0.0
            new = math.sqrt(wn)
            v = w / wn
            if abs(new - est) <= rtol * new:
                est = new
                break
            est = new
        self._v = v
        return min(1.02 * est, self.norm)  # a power iteration approaches from below


def _as_indices(E: np.ndarray) -> np.ndarray:
    """The indices of a boolean mask, or E itself when it holds indices already."""
    return np.flatnonzero(E) if E.dtype == bool else E


def _norm(v: np.ndarray) -> float:
    """``||v||_2`` of a long vector on the calling thread (see :mod:`.norms`)."""
    return float(column_norms(v[:, None])[0])


class SupportStep:
    """The per-column state of the support rule for one batched GeLMA run.

    Arrays are over the live columns; :meth:`keep` narrows them with the batch. The
    facts a trace reports (scales used, estimates, back-offs) are kept per original
    column in :attr:`record`.
    """

    def __init__(self, problem: Problem, taus: np.ndarray, alphas: np.ndarray, *,
                 dt: float | None, margin: float) -> None:
        k = taus.size
        self.problem = problem
        self.support_norm = SupportNorm(problem)
        self.tau = taus.astype(float)
        self.dt = np.array([default_dt(a, complex_data=problem.is_complex) if dt is None
                            else dt for a in alphas])
        self.margin = np.full(k, float(margin))
        self.sigma = np.full(k, self.support_norm.norm)  # before any support: ||A||
        self.E = np.zeros((problem.n, k), dtype=bool)
        self._E_idx: list[np.ndarray | None] = [None] * k  # see _indices
        # E (its indices) and ||A_E|| at each column's last exact estimate (0: none yet)
        self._base: list[np.ndarray] = [np.empty(0, dtype=np.int64)] * k
        self._base_sigma = np.zeros(k)
        self._settled = np.zeros((problem.n, k), dtype=bool)
        self.cols = np.arange(k)  # original column of each live column
        self.mu = np.empty(k)
        self._set_mu(np.arange(k))
        # back-off state
        self._wmax = np.zeros(k)  # largest relative residual in the current window
        self._prev = np.full((2, k), np.inf)  # the two previous windows' maxima
        self._turn = np.zeros(k)  # summed cosines between successive sampled steps
        self._growth = np.zeros(k)  # summed log length ratios of the same
        # the look-ahead's bound on max |g_i| off E per column (inf: none) and the W of
        # the last look-ahead, with an upper bound on ||A|| (look_ahead)
        self._off_max = np.full(k, np.inf)
        self._last_w: np.ndarray | None = None
        estimate = problem.norm_estimate
        self._norm_bound = (estimate.value / (1.0 - estimate.rtol) if estimate.rtol < 1
                            else np.inf)
        # the last sampled step: (n, k), or per column (rows, values) on large problems
        self._last_step: Any = None
        self._last_norm: Any = None  # column_norms(self._last_step)
        # Large problems sample the step on the rows the iterates can occupy (see
        # _sample_flip): per column, every row of E since the last sample
        self._rows_steps = problem.n >= FUSED_MIN_ROWS
        self._met: list[np.ndarray] = [np.empty(0, dtype=np.int64)] * k
        self._saved: list[list[tuple[np.ndarray, np.ndarray, np.ndarray, int] | None]] = [
            [None, None] for _ in range(k)]
        self.record: list[dict[str, Any]] = [
            {"dt": float(self.dt[j]), "margin": float(margin), "estimates": 0, "bounds": 0,
             "backoffs": 0, "backoff_iterations": 0,
             "scale_min": math.inf, "scale_max": 0.0} for j in range(k)]
        for j in range(k):
            self._note(j)

    # -- the loop's hooks (gelma) -----------------------------------------------------
    def prepare(self, iteration: int, rel_residual: np.ndarray, s: Any, R: np.ndarray) -> None:
        """Before the step from iterate ``iteration``: the back-off's watch (which may
        restore ``s.X``, ``s.Z`` and R of a column in place) and the settling of E."""
        self.watch(iteration, rel_residual, s.X, s.X_prev, s.Z, R)
        self.settle(s.X, iteration)

    @property
    def threshold(self) -> np.ndarray:
        """``mu tau`` of the live columns: the step's threshold."""
        return self.mu * self.tau

    # -- the step ------------------------------------------------------------------------
    def target(self, j: np.ndarray | int) -> np.ndarray:
        """``T = ||c A_E||`` aimed at: ``T^2 dt (1 - dt/2) = 2 margin``."""
        dt = self.dt[j]
        return np.sqrt(2.0 * self.margin[j] / (dt * (1.0 - dt / 2.0)))

    def _set_mu(self, js: np.ndarray) -> None:
        c = self.target(js) / np.maximum(self.sigma[js], np.finfo(float).tiny)
        self.mu[js] = c * c * self.dt[js]

    def _note(self, j: int) -> None:
        rec = self.record[self.cols[j]]
        c = float(math.sqrt(self.mu[j] / self.dt[j]))
        rec["scale_min"] = min(rec["scale_min"], c)
        rec["scale_max"] = max(rec["scale_max"], c)
        rec["scale"] = c
        rec["support_norm"] = float(self.sigma[j])
        rec["margin_final"] = float(self.margin[j])

    def look_ahead(self, G: np.ndarray, W: np.ndarray) -> np.ndarray:
        """Before the step from the gradient ``G = A^*(zeta + r)`` (n, live), ``W = zeta + r``
        (m, live): the columns whose step would bring in coordinates outside E. E takes
        them in, sigma and mu follow, so the step is taken once, at the mu of the support
        it acts on.

        Outside E the iterate is 0, and ``eta_{mu tau}(mu g_i)`` is nonzero only if
        ``|g_i| > tau``; the test allows for the rounding of ``mu g_i`` and ``mu tau``
        (:data:`_LOOKAHEAD_RTOL`), so E may take in a coordinate the step leaves at 0,
        never miss one it brings in. Returns the columns' indices (over the live ones).

        From :data:`.fused.FUSED_MIN_ROWS` rows on, a column whose gradient provably
        stays below tau off E skips the pass over n: ``max_{i off E} |g_i|`` was at most
        ``b`` at the last look-ahead, and ``|g_i - g'_i| <= ||A|| ||W - W'||`` (the upper
        bound of ``Problem.norm_estimate``), so it is now at most ``b + ||A|| ||W - W'||``
        plus the transforms' round-off (:data:`_DRIFT_ROUNDOFF` of ``||A|| ||W||``), an
        m-sized computation; E only grows between passes (settling, which shrinks it,
        forgets the bound). As GeLMA converges W settles and the pass is rarely needed.
        """
        thr = self.tau * (1.0 - _LOOKAHEAD_RTOL)
        if not takes_fused(G):
            js = [j for j in range(G.shape[1]) if self._outside_max(G[:, j], j) > thr[j]]
            for j in js:
                self.E[:, j] |= np.abs(G[:, j]) > thr[j]
                self._E_idx[j] = None
                self._meet(j)
                self._estimate(int(j), grown=True)
            return np.asarray(js, dtype=np.int64)
        # large G: one compiled pass over the rows off E finds the new rows (.fused),
        # and E's indices are extended, not searched again, unless the bound rules them out
        if self._last_w is not None and self._last_w.shape == W.shape:
            drift = self._norm_bound * (column_norms(W - self._last_w)
                                        + _DRIFT_ROUNDOFF * column_norms(W))
            self._off_max += drift
        else:
            self._off_max[:] = np.inf
        self._last_w = W
        js = []
        for j in range(G.shape[1]):
            if self._off_max[j] < thr[j]:
                continue
            skip = self._indices(j)
            new, self._off_max[j] = rows_above_outside(G, j, skip, float(thr[j]))
            if new.size:
                self.E[new, j] = True
                self._E_idx[j] = np.union1d(skip, new)
                self._meet(j)
                self._estimate(j, grown=True)
                js.append(j)
        return np.asarray(js, dtype=np.int64)

    def _outside_max(self, g: np.ndarray, j: int) -> float:
        """``max |g_i|`` over the coordinates outside column j's E (0 when none).

        E is small and its indices are kept: its entries are set aside, the largest
        modulus of the rest taken (real data: the larger of ``max g`` and ``-min g``, two
        reductions and no temporary), and put back exactly.
        """
        idx = self._indices(j)
        saved = g[idx]
        g[idx] = 0
        try:
            if np.iscomplexobj(g):
                return float(np.max(np.abs(g)))
            return float(max(g.max(), -g.min()))
        finally:
            g[idx] = saved

    def _meet(self, j: int) -> None:
        """Column j's E has grown: its rows join those the iterates may occupy."""
        if self._rows_steps:
            self._met[j] = np.union1d(self._met[j], self._indices(j))

    def _E_count(self, j: int) -> int:
        return int(self._indices(j).size)

    def _indices(self, j: int) -> np.ndarray:
        """The indices of column j's E (kept until E changes)."""
        idx = self._E_idx[j]
        if idx is None:
            idx = self._E_idx[j] = np.flatnonzero(self.E[:, j])
        return idx

    def settle(self, X: np.ndarray, iteration: int) -> None:
        """Every SETTLE iterations: a support unchanged since the last call and smaller
        than E becomes E (the step grows back)."""
        if iteration % SETTLE:
            return
        S = X != 0
        same = ~np.not_equal(S, self._settled).any(axis=0)
        smaller = np.not_equal(S, self.E).any(axis=0)
        for j in np.flatnonzero(same & smaller):
            self.E[:, j] = S[:, j]
            self._E_idx[j] = None
            self._off_max[j] = np.inf  # E shrank: the rows off it are more
            self._estimate(int(j))
        self._settled = S

    def _estimate(self, j: int, *, grown: bool = False) -> None:
        """Re-size column j's step for its E: from the upper bound of a grown E while it
        is within :data:`REESTIMATE` of the last exact value, else exactly. An upper bound
        only makes the step smaller, so the stability condition on E still holds."""
        rec = self.record[self.cols[j]]
        if grown and self._base_sigma[j] > 0 and self._E_count(j) >= BOUND_MIN_SUPPORT:
            bound = self.support_norm.bound(self._base[j], self._indices(j),
                                            float(self._base_sigma[j]))
            if bound is not None and bound * bound <= (1.0 + REESTIMATE) * self._base_sigma[j] ** 2:
                self.sigma[j] = bound
                self._set_mu(np.array([j]))
                rec["bounds"] += 1
                self._note(j)
                return
        sigma = self.support_norm(self._indices(j))
        if sigma > 0:
            self.sigma[j] = sigma
            self._set_mu(np.array([j]))
            self._base[j] = self._indices(j)
            self._base_sigma[j] = sigma
        rec["estimates"] += 1
        self._note(j)

    # -- the back-off --------------------------------------------------------------------
    def watch(self, iteration: int, rel_residual: np.ndarray, X: np.ndarray,
              X_prev: np.ndarray, Z: np.ndarray, R: np.ndarray) -> np.ndarray:
        """Judge iterate ``iteration``; back off the columns whose modes grow or flip.

        Restores (in place) X, Z, R of the columns that back off and returns their
        indices; saves the state of the others at the end of each window.
        """
        np.maximum(self._wmax, rel_residual, out=self._wmax)
        blown = ~(rel_residual <= BLOWUP)
        phase = iteration % WINDOW
        if phase == 0 or phase >= WINDOW - _FLIP_SAMPLES:
            self._sample_flip(phase, X, X_prev)
        end = phase == 0
        if end:
            # at round-off level (a converged column) steps and residuals are noise
            above = self._wmax > _FLOOR
            growing = (self._wmax > 2.0 * self._prev[1]) & (self._prev[1] > 2.0 * self._prev[0])
            growing &= above
            # steps reversing on average (mean cosine below -1/2), not shrinking (mean
            # length ratio at least 0.97), and the residual not falling
            flipping = ((self._turn < -0.5 * _FLIP_SAMPLES)
                        & (self._growth >= _FLIP_SAMPLES * math.log(0.97))
                        & (self._wmax > 0.7 * self._prev[1]) & above)
            blown |= growing | flipping
        js = np.flatnonzero(blown)
        for b in js:
            self._back_off(int(b), iteration, X, Z, R)
        if end:
            self._prev[0] = self._prev[1]
            self._prev[1] = self._wmax
            self._wmax = np.zeros_like(self._wmax)
            self._turn = np.zeros_like(self._turn)
            self._growth = np.zeros_like(self._growth)
            backed = set(js.tolist())
            for j in range(X.shape[1]):
                if j not in backed:
                    slots = self._saved[j]
                    slots[0], slots[1] = slots[1], (X[:, j].copy(), Z[:, j].copy(),
                                                    R[:, j].copy(), iteration)
        return js

    def _sample_flip(self, phase: int, X: np.ndarray, X_prev: np.ndarray) -> None:
        """Sample how the step turns: the cosine between successive steps and the log
        of their length ratio, summed over the window's last iterations.

        An unstable GeLMA mode has a real eigenvalue below -1: its steps reverse and do
        not shrink, also when the threshold clips it into a bounded (often irregular)
        oscillation. Stable modes near the bound turn by more than 90 degrees per
        iteration too (at dt = 0.9 and margin 0.8 by 122, modulus 0.84), but shrink;
        the two sums together tell them apart (:meth:`watch`).

        From :data:`.fused.FUSED_MIN_ROWS` rows on the step is taken on the rows the
        two iterates can occupy, not over n: an iterate lives on the E of the step that
        made it (the look-ahead sees to that, a back-off adds its restored support), so
        every row of E since the last sample (``_met``: E then, and each growth since;
        settling only shrinks E) holds both supports; off them the step is exactly 0.
        Norms and inner products are then the same terms, zeros left out.
        """
        sampled = phase != WINDOW - _FLIP_SAMPLES and self._last_step is not None
        inner: np.ndarray | None
        if self._rows_steps:
            D, now, inner = self._rows_step(X, X_prev, sampled)
        else:
            D = X - X_prev
            now = column_norms(D)
            # real data: D itself, not the copy conj() makes of a real array
            inner = np.einsum("ij,ij->j", D.conj() if D.dtype.kind == "c" else D,
                              self._last_step).real if sampled else None
        if sampled:
            before = self._last_norm  # the norms of the last step, kept with it
            moving = (now > 0) & (before > 0)
            with np.errstate(divide="ignore", invalid="ignore"):
                self._turn += np.where(moving, inner / (now * before), 0.0)
                self._growth += np.where(moving, np.log(now / before), -np.inf)
        self._last_step, self._last_norm = (None, None) if phase == 0 else (D, now)

    def _rows_step(self, X: np.ndarray, X_prev: np.ndarray, sampled: bool
                   ) -> tuple[list[tuple[np.ndarray, np.ndarray]], np.ndarray, np.ndarray]:
        """:meth:`_sample_flip`'s step on the rows met: per column (rows, x_k - x_{k-1}
        there), its norms and, when ``sampled``, ``Re <D, last>`` (on the last step's own
        rows); the rows met start again from E."""
        k = X.shape[1]
        steps = []
        now = np.empty(k)
        inner = np.zeros(k)
        for j in range(k):
            rows = self._met[j]
            d = X[rows, j] - X_prev[rows, j]
            now[j] = math.sqrt(np.vdot(d, d).real)
            if sampled:
                last_rows, last = self._last_step[j]
                inner[j] = np.vdot(X[last_rows, j] - X_prev[last_rows, j], last).real
            steps.append((rows, d))
            self._met[j] = self._indices(j)
        return steps, now, inner

    def _back_off(self, j: int, iteration: int, X: np.ndarray, Z: np.ndarray,
                  R: np.ndarray) -> None:
        state = self._saved[j][0] or self._saved[j][1]
        rec = self.record[self.cols[j]]
        if state is None:  # nothing saved yet: start over from x = 0, z = 0
            X[:, j] = 0
            Z[:, j] = 0
            R[:, j] = self.problem.y
            since = 0
        else:
            X[:, j], Z[:, j], R[:, j], saved_at = state
            since = int(saved_at)
        rec["backoffs"] += 1
        rec["backoff_iterations"] += iteration - since
        self._saved[j] = [None, None] if state is None else [state, None]
        self.margin[j] *= BACKOFF
        self._wmax[j] = 0.0
        self._prev[:, j] = np.inf
        self._turn[j] = 0.0
        self._growth[j] = 0.0
        self.E[:, j] |= X[:, j] != 0
        self._E_idx[j] = None
        self._meet(j)
        self._estimate(j, grown=True)

    # -- bookkeeping ---------------------------------------------------------------------
    def keep(self, keep: np.ndarray) -> None:
        """Narrow the live columns with the batch's mask."""
        self.cols = self.cols[keep]
        self.tau = self.tau[keep]
        self.dt = self.dt[keep]
        self.margin = self.margin[keep]
        self.sigma = self.sigma[keep]
        self.mu = self.mu[keep]
        self.E = self.E[:, keep]
        self._base = [b for b, k in zip(self._base, keep, strict=True) if k]
        self._E_idx = [e for e, k in zip(self._E_idx, keep, strict=True) if k]
        self._base_sigma = self._base_sigma[keep]
        self._settled = self._settled[:, keep]
        self._wmax = self._wmax[keep]
        self._prev = self._prev[:, keep]
        self._turn = self._turn[keep]
        self._growth = self._growth[keep]
        self._met = [m for m, k in zip(self._met, keep, strict=True) if k]
        self._off_max = self._off_max[keep]
        if self._last_w is not None:
            self._last_w = self._last_w[:, keep]
        if isinstance(self._last_step, list):  # per column: its own norm stays
            self._last_step = [d for d, k in zip(self._last_step, keep, strict=True) if k]
            self._last_norm = self._last_norm[keep]
        elif self._last_step is not None:
            self._last_step = self._last_step[:, keep]
            self._last_norm = column_norms(self._last_step)  # as of the narrowed columns
        self._saved = [s for s, k in zip(self._saved, keep, strict=True) if k]

    def info(self, col: int, tau: float) -> dict[str, Any]:
        """The facts of original column ``col`` for its ``Trace.info``."""
        rec = dict(self.record[col])
        c = rec["scale"]
        rec.update(step_rule="support", scaled_norm=c * rec["support_norm"],
                   primal_step=c * c * rec["dt"], tau_scaled=c * c * tau,
                   stability=rec["dt"] * (c * rec["support_norm"]) ** 2
                   * (1.0 - rec["dt"] / 2.0) / 2.0)
        return rec
