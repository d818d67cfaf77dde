"""``TauBatch``: k values of tau iterated together, each column stopping on its own.

Every method keeps its iterate as an (n, k) matrix, one column per tau, so an iteration
is two matrix-matrix products. At the top of each iteration it hands the batch the
current iterate ``x_k``, its residual ``y - A x_k`` (from the product it needs anyway)
and ``x_{k-1}``; :meth:`TauBatch.observe` then, per column,

1. detects divergence: a non-finite residual (a non-finite iterate makes ``A x_k``
   non-finite, A having no zero column), or a relative residual ``||A x_k - y|| / ||y||``
   above ``DIVERGENCE_RESIDUAL`` (no method here exceeds a few units when it converges:
   ISTA's residual never exceeds ``||y||``). The column stops with status ``diverged``
   and returns ``x_{k-1}``, the last iterate that passed, so no NaN or Inf leaves the
   method. A step outside the stable region need not blow up: the threshold can clip
   the growing mode into a bounded oscillation, which ends as ``max_iter``;
2. applies the practical stop: the relative change
   ``||x_k - x_{k-1}|| / ||x_k||`` (0 when both are 0), or the larger of it and a
   method's ``extra_change`` (GeLMA passes its multiplier's), at most ``tol`` gives
   ``converged``; ``tol = 0`` turns this off;
3. stops the remaining columns at ``max_iter`` with status ``max_iter``;
4. records the history and the first-reached iterations (:mod:`.history`).

Finished columns are dropped from the active set, so later products are narrower.
Dropping does not change the other columns' arithmetic beyond round-off (a column of a
matrix product does not depend on the other columns).

The loop (:meth:`TauBatch.steps`)
---------------------------------
A method keeps its per-column arrays in a :class:`LiveState` and writes only its
iteration; the batch does the rest: it forms ``A x_k`` (none for ``x_0 = 0``) and the
residual, judges the iterate, narrows every array of the state to the columns that go
on, and hands the method the residual. ISTA is then

.. code-block:: python

    s = batch.live(X=batch.zeros(n))
    for R in batch.steps(s):
        G = batch.adjoint(R)                                # A^*(y - A x_k)
        s.X = threshold_step(s.X, h, G, h * s.tau)           # eta(x_k + h G), in G

``batch.adjoint`` is where the first gradient's round-off is handled, once for every
method: at iteration 1 every method's argument is y itself (x_0 = 0, z_0 = 0), and
``A^* y`` is then the kept product ``Problem.tau_max`` used, so that a tau at or above
``||A^* y||_inf`` thresholds it to exactly 0 (a batched product may round differently by
an ulp). A step assigns a new array to ``s.X`` (the batch keeps the old one as
``x_{k-1}``). :meth:`TauBatch.observe` remains for methods that run their own loop:
it returns the mask of the columns to keep, and the method subsets its state with it.

The clock: ``Trace.seconds`` is the column's share of the batch's iteration time (each
iteration's wall time divided among the columns live in it), recording excluded; the
stop and divergence tests are part of the method and are timed.

Memory: the batch changes nothing in the process; a long run at large n may want
:func:`.allocator.retain_freed_memory` (the runner's workers call it).
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable, Iterator, Mapping
from typing import Any

import numpy as np

from ..errors import InvalidParameter, SolverError
from ..problem import Problem, check_taus  # check_taus: re-exported here too
from ..vocabulary import TraceStatus
from .column_state import LiveState  # re-exported: the loop hands it to a method
from .fused import warm_up
from .history import Recorder
from .norms import column_norms, relative_norms
from .products import adjoint_y, counting, matrix_products
from .prox import gradient_step  # re-exported: part of the loop's vocabulary
from .references import References
from .trace import Trace

__all__ = [
    "LiveState",
    "gradient_step",
    "DEFAULT_MAX_ITER",
    "DEFAULT_TOL",
    "DIVERGENCE_RESIDUAL",
    "TauBatch",
    "check_taus",
]

#: Iteration bound when none is given (the case files' default too).
DEFAULT_MAX_ITER = 1000

#: Practical stop on the relative change of the iterate (the case files' default too).
DEFAULT_TOL = 1e-10

#: A relative residual ``||A x - y|| / ||y||`` above this is a blow-up.
DIVERGENCE_RESIDUAL = 1e3


def check_budget(max_iter: Any, tol: Any) -> tuple[int, float]:
    """``(max_iter, tol)`` checked: a positive integer and a number >= 0 (0: no practical
    stop). Every method's budget goes through here, the batch's and the per-tau peers'."""
    if isinstance(max_iter, bool) or not isinstance(max_iter, (int, np.integer)) or max_iter < 1:
        raise InvalidParameter(f"max_iter must be a positive integer, got {max_iter!r}")
    if isinstance(tol, bool) or not isinstance(tol, (int, float, np.floating)) or not (
        np.isfinite(tol) and tol >= 0
    ):
        raise InvalidParameter(f"tol must be a number >= 0 (0: no practical stop), got {tol!r}")
    return int(max_iter), float(tol)


class TauBatch:
    """The bookkeeping of one batched run: live columns, stopping, timing, recording.

    Parameters
    ----------
    problem : Problem
    taus : array_like of shape (k,)
        Absolute tau values (validated by :func:`check_taus`).
    algorithm : str
        Name written into the traces.
    objective : {"l1", "lasso"}
        The method's own objective for the history (see :class:`.history.Recorder`).
    max_iter, tol : int, float
        Iteration bound and practical-stop tolerance (``tol = 0``: off).
    references : References, dict or None
        What to measure against; ``x_true`` is taken from the problem when absent.
    info : dict, optional
        Facts common to every column (step sizes, scaling, ...), copied into each
        ``Trace.info``.
    """

    def __init__(self, problem: Problem, taus: Any, *, algorithm: str, objective: str,
                 max_iter: int, tol: float, references: References | Mapping[str, Any] | None,
                 info: Mapping[str, Any] | None = None) -> None:
        #: The problem as a counted view (:func:`.products.counting`): the batch's own
        #: products go through it, so does anything a method does with it.
        self.problem, self.counter = counting(problem)
        uncounted = getattr(self.problem, "original", self.problem)
        self._forward, self._adjoint = matrix_products(uncounted)
        self.taus = check_taus(taus)
        self.max_iter, self.tol = check_budget(max_iter, tol)
        self.algorithm = algorithm
        self.k = self.taus.size
        self.references = References.coerce(references, problem, self.k)
        self.y_norm = float(np.linalg.norm(problem.y))
        self._residual_bound = DIVERGENCE_RESIDUAL * (self.y_norm if self.y_norm > 0 else 1.0)
        self.recorder = Recorder(self.references, self.k, taus=self.taus, objective=objective,
                                 y_norm=self.y_norm, max_iter=self.max_iter)
        self.info = dict(info or {})
        #: Original column indices of the live columns, in order.
        self.active = np.arange(self.k)
        #: The index of the iterate the next ``observe`` judges.
        self.iteration = 0
        self._x: list[np.ndarray | None] = [None] * self.k
        self._dual: list[np.ndarray | None] = [None] * self.k
        self._status = [""] * self.k
        self._iters = np.zeros(self.k, dtype=np.int64)
        self._message = [""] * self.k
        self._extra: list[dict[str, Any]] = [{} for _ in range(self.k)]
        self._seconds = np.zeros(self.k)
        self._share = 0.0
        self._residual = np.full(self.k, self.y_norm)  # of the live columns; x_0 = 0: y
        self._batch_seconds = 0.0
        self._products = np.zeros(self.k, dtype=np.int64)  # of the stopped columns
        self._live_products = np.zeros(self.k, dtype=np.int64)  # of the live ones
        self._uniform = 0  # per live column, not yet added to _live_products
        self._accounted = self.counter.products  # counter reading already attributed
        warm_up()  # the compiled loops' loading, once a process: not any run's time
        self._clock = time.perf_counter()

    @property
    def tau(self) -> np.ndarray:
        """Taus of the live columns."""
        return self.taus[self.active]

    @property
    def residual_norm(self) -> np.ndarray:
        """``||y - A x_k||`` of the live columns at the last ``observe`` (``||y||`` before)."""
        return self._residual

    @property
    def done(self) -> bool:
        return self.active.size == 0

    def adjoint_y(self, cols: np.ndarray | None = None) -> np.ndarray:
        """``A^* y`` for every live column (or the live columns ``cols``), (n, live).

        The first gradient, since x_0 = 0: one matrix-vector product kept by the problem,
        the same as ``Problem.tau_max`` uses, so that a tau ``>= ||A^* y||_inf``
        thresholds it to exactly 0 (a batched product may round differently by an ulp,
        which matters only at alpha = 1 exactly). Counted as one product per column.
        """
        width = self.active.size if cols is None else len(cols)
        before = self.counter.products
        g = adjoint_y(self.problem, width)
        self._charge(cols, self.counter.products - before)
        return np.repeat(g[:, None], width, axis=1)

    def matvec(self, X: np.ndarray, cols: np.ndarray | None = None) -> np.ndarray:
        """``A X`` for X (n, width) of the live columns (or of the live columns ``cols``),
        counted."""
        width = X.shape[1]
        self.counter.forward += width  # as the view would count it, without its detour
        self._charge_product(cols, width)
        return self._forward(X)

    def rmatvec(self, R: np.ndarray, cols: np.ndarray | None = None) -> np.ndarray:
        """``A^* R`` for R (m, width) of the live columns (or of the live columns
        ``cols``), counted."""
        width = R.shape[1]
        self.counter.adjoint += width
        self._charge_product(cols, width)
        return self._adjoint(R)

    def _charge_product(self, cols: np.ndarray | None, width: int) -> None:
        if cols is None and width == self.active.size:  # one for every live column
            self._accounted += width
            self._uniform += 1
        else:
            self._charge(cols, width)

    def _charge(self, cols: np.ndarray | None, products: int) -> None:
        """Attribute ``products`` (one per column of the product) to live columns."""
        self._accounted += products
        width = self.active.size if cols is None else len(cols)
        if width:
            each, rest = divmod(products, width)
            if cols is None and not rest:  # the common case: a Python int, no array op
                self._uniform += each
                return
            self._flush_products()
            if cols is None:
                self._live_products += each
                self._live_products[:rest] += 1
            else:
                self._live_products[cols] += each
                self._live_products[np.asarray(cols)[:rest]] += 1

    def _flush_products(self) -> None:
        """Add the products charged equally to every live column since the last flush."""
        if self._uniform:
            self._live_products += self._uniform
            self._uniform = 0

    def _settle_products(self) -> None:
        """Products made outside :meth:`matvec`/:meth:`rmatvec` since the last call (a
        norm estimate for the whole batch, or a method's own products on ``problem``):
        shared equally by the live columns (the first ones take the remainder)."""
        extra = self.counter.products - self._accounted
        if extra > 0:
            self._charge(None, extra)
        self._accounted = self.counter.products

    def zeros(self, rows: int) -> np.ndarray:
        """A zero (rows, live columns) matrix of the problem's dtype."""
        return np.zeros((rows, self.active.size), dtype=self.problem.dtype)

    def live(self, **arrays: Any) -> LiveState:
        """The method's per-column state (``X`` at least), with ``tau`` of the live columns."""
        if "X" not in arrays:
            raise TypeError("the live state needs the iterate X")
        X = arrays["X"]
        if not isinstance(X, np.ndarray) or X.ndim != 2 or X.shape[0] != self.problem.n:
            raise InvalidParameter(
                f"algorithm {self.algorithm!r}: the iterate X must be an (n, live) = "
                f"({self.problem.n}, {self.active.size}) array, got "
                f"{getattr(X, 'shape', type(X).__name__)}")
        live = self.active.size
        for name, value in arrays.items():
            if isinstance(value, np.ndarray) and (value.ndim == 0 or value.shape[-1] != live):
                raise InvalidParameter(
                    f"algorithm {self.algorithm!r}: live state {name!r} has shape "
                    f"{value.shape}; every array of the live state has the {live} live "
                    "columns on its last axis ((n, live), (m, live) or (live,)); keep an "
                    "array shared by the columns out of live()")
        return LiveState(tau=self.tau, **arrays)

    def steps(self, s: LiveState, *, delta: bool = False,
              dual: str | Callable[[LiveState, np.ndarray], np.ndarray] | None = None,
              extra_change: Callable[[LiveState], np.ndarray] | None = None,
              held: Callable[[], list[np.ndarray]] | None = None,
              ) -> Iterator[np.ndarray]:
        """The iteration loop: yields ``R = y - A x_k`` of the live columns, k = 0, 1, ...

        Before each yield the iterate ``s.X`` is judged (:meth:`observe`) and the state
        narrowed to the columns that go on; the loop ends when none does. The method
        then takes its step, assigning ``x_{k+1}`` to ``s.X``.

        Parameters
        ----------
        delta : bool
            Form ``s.D = x_k - x_{k-1}`` for the method too (FISTA's momentum), once for
            it and the stop test.
        dual : str or callable, optional
            The state attribute added to R for the dual estimate (GeLMA's ``"Z"``), or
            ``f(s, R)`` giving that shift (a method whose multiplier is the estimate
            itself, as linearized Bregman's w, returns ``s.W - R``).
        extra_change : callable, optional
            ``f(s)``: another relative change for the stop test (from iteration 1, when
            ``tol > 0``); ``batch.residual_norm`` is then still ``||y - A x_{k-1}||``.
        held : callable, optional
            ``f()``: per live column, sorted row indices that hold every nonzero of
            ``s.X`` when it is judged (GeLMA's E on its fast paths): the history measures
            those rows instead of all n. A row left out would be measured as 0.
        """
        y = self.problem.y[:, None]
        self.recorder.held = held
        X_prev = s.X
        s.AX = self.zeros(self.problem.m)  # x_0 = 0: no product
        if self.tol == 0:
            extra_change = None
        # a shift f(s, R) is needed only by the columns that stop: formed then
        shift_attr, shift_of = (dual, None) if isinstance(dual, str) else (None, dual)
        while True:
            R = y - s.AX
            D = s.X - X_prev if delta else None
            extra = (extra_change(s) if extra_change is not None and self.iteration > 0
                     else None)
            shift = (getattr(s, shift_attr) if shift_attr is not None else
                     None if shift_of is None else functools.partial(shift_of, s, R))
            keep = self.observe(s.X, R, X_prev, extra_change=extra, delta=D,
                                dual_shift=shift)
            if delta:
                s.D = D
            if keep is not None:
                if self.done:
                    return
                s.keep(keep)
                R, X_prev = R[:, keep], X_prev[:, keep]
                s.tau = self.tau
            s.X_prev, X_prev = X_prev, s.X  # x_{k-1} for the step; x_k for the next test
            yield R
            if s.X is X_prev:
                raise RuntimeError("a step must assign the new iterate to s.X")
            if s.X.shape != X_prev.shape:
                raise SolverError(
                    f"algorithm {self.algorithm!r} assigned s.X of shape {s.X.shape}; "
                    f"the iterate is {X_prev.shape} (n, live columns)")
            s.AX = self.matvec(s.X)

    def adjoint(self, W: np.ndarray) -> np.ndarray:
        """``A^* W`` of the live columns, counted; at iteration 1, where W is y in every
        column, the kept ``A^* y`` (module notes)."""
        if self.iteration == 1 and np.array_equal(W, np.broadcast_to(
                self.problem.y[:, None], W.shape)):
            return self.adjoint_y()
        return self.rmatvec(W)

    def observe(self, X: np.ndarray, R: np.ndarray, X_prev: np.ndarray, *,
                extra_change: np.ndarray | None = None,
                delta: np.ndarray | None = None,
                dual_shift: np.ndarray | Callable[[], np.ndarray] | None = None,
                ) -> np.ndarray | None:
        """Judge iterate ``x_k`` (``k = self.iteration``) of every live column.

        Parameters
        ----------
        X, X_prev : ndarray of shape (n, live)
            ``x_k`` and ``x_{k-1}`` (anything for k = 0).
        R : ndarray of shape (m, live)
            ``y - A x_k``.
        extra_change : ndarray of shape (live,), optional
            Another relative change that must also be below ``tol`` (GeLMA's ``z``).
        delta : ndarray of shape (n, live), optional
            ``X - X_prev``, when the method forms it anyway (FISTA's momentum), so the
            stop test does not form it again.
        dual_shift : ndarray of shape (m, live), or a function giving it, optional
            The method's dual estimate at ``x_k`` is ``R + dual_shift`` (GeLMA's ``z``),
            else R; kept as ``Trace.dual`` for the columns that stop here (a function is
            called only when some column does).

        Returns
        -------
        None when every live column goes on, else the boolean mask (over the live
        columns) of those that go on; ``done`` is then True when none does.
        """
        now = time.perf_counter()
        counter = self.counter
        if counter.forward + counter.adjoint != self._accounted:
            self._settle_products()
        k = self.iteration
        self.iteration = k + 1
        live = self.active
        if k == 0:
            self._tick(now, live.size)
            return None
        return self._judge(k, X, R, X_prev, extra_change, delta, dual_shift)

    def _judge(self, k: int, X: np.ndarray, R: np.ndarray, X_prev: np.ndarray,
               extra_change: np.ndarray | None, delta: np.ndarray | None,
               dual_shift: np.ndarray | Callable[[], np.ndarray] | None) -> np.ndarray | None:
        live = self.active
        r_norm = column_norms(R)
        # A non-finite x makes A x non-finite (A has no zero column), so the residual's
        # norm sees it; NaN fails the comparison. On Python floats: k numbers, and a
        # numpy reduction costs more than the comparisons.
        bound = self._residual_bound
        all_ok = all(r <= bound for r in r_norm.tolist())
        change = None
        if self.tol > 0:
            change = relative_norms(X - X_prev if delta is None else delta, X)
            if extra_change is not None:
                change = np.maximum(change, extra_change)
        tol = self.tol
        at_max = k >= self.max_iter
        # every column goes on, the common case (tested on Python floats, as above)
        if all_ok and not at_max and (change is None or
                                      not any(c <= tol for c in change.tolist())):
            self._tick(time.perf_counter(), live.size)
            self.recorder.observe(k, X, r_norm, live, None)
            self._residual = r_norm
            self._clock = time.perf_counter()
            return None
        self._flush_products()
        ok = (r_norm <= bound) & np.all(np.isfinite(X), axis=0)
        diverged = ~ok
        converged = (change <= tol) & ok if change is not None else np.zeros(live.size, bool)
        finishing = converged | (ok & at_max)
        stop = diverged | finishing
        self._tick(time.perf_counter(), live.size)

        self.recorder.observe(k, X, r_norm, live, finishing)
        if callable(dual_shift):
            dual_shift = dual_shift()
        for i in np.flatnonzero(stop):
            col = int(live[i])
            self._seconds[col] = self._share
            self._products[col] = self._live_products[i]
            if diverged[i]:
                self._finish_diverged(col, k, X_prev[:, i], r_norm[i], self._residual[i],
                                      bool(np.all(np.isfinite(X[:, i]))))
            else:
                self._x[col] = X[:, i].copy()
                dual = R[:, i].copy()
                if dual_shift is not None:
                    dual += dual_shift[:, i]
                self._dual[col] = dual
                self._iters[col] = k
                self._status[col] = (TraceStatus.CONVERGED if converged[i]
                                     else TraceStatus.MAX_ITER)
        keep = ~stop
        self.active = live[keep]
        self._live_products = self._live_products[keep]
        self._residual = r_norm[keep]
        self._clock = time.perf_counter()
        return keep

    def _finish_diverged(self, col: int, k: int, x_prev: np.ndarray, r_norm: float,
                         prev_r_norm: float, x_finite: bool) -> None:
        rel = r_norm / self.y_norm if self.y_norm > 0 else r_norm
        what = "non-finite values" if not (np.isfinite(rel) and x_finite) else (
            f"relative residual {rel:.3g} > {DIVERGENCE_RESIDUAL:g}")
        self._x[col] = x_prev.copy()
        self._iters[col] = k - 1
        self._status[col] = TraceStatus.DIVERGED
        self._message[col] = (f"diverged at iteration {k} ({what}); x is iterate {k - 1}, "
                              "the last that passed")
        self._extra[col]["diverged_at"] = k
        self.recorder.finish_at(k - 1, x_prev, float(prev_r_norm), col)

    def _tick(self, until: float, n_live: int) -> None:
        """Charge the time from the last mark to ``until`` to the live columns, equally.

        ``_share`` is the time each column live from the start has been charged; a
        column's seconds are the share when it leaves.
        """
        spent = until - self._clock
        self._batch_seconds += spent
        self._share += spent / n_live
        self._clock = until

    def traces(self, extra_info: Callable[[int], Mapping[str, Any]] | None = None
               ) -> list[Trace]:
        """One Trace per tau, in the order of ``taus`` (after the loop has ended).

        ``extra_info(j)``: facts of column j for its ``Trace.info`` beyond the batch's
        (what a step rule did), so each Trace is built complete.
        """
        if not self.done:
            raise RuntimeError("traces() before every column has stopped")
        tau_max = self.problem.tau_max
        out = []
        for j in range(self.k):
            x = self._x[j]
            assert x is not None
            last = int(self._iters[j])
            info = {**self.info, **self._extra[j], "batch_size": self.k,
                    "seconds_batch": self._batch_seconds,
                    **(extra_info(j) if extra_info is not None else {})}
            out.append(Trace(
                algorithm=self.algorithm,
                x=x,
                iterations=last,
                status=self._status[j],
                tau=float(self.taus[j]),
                alpha=float(self.taus[j] / tau_max) if tau_max > 0 else float("nan"),
                history=self.recorder.history(j, last),
                seconds=float(self._seconds[j]),
                message=self._message[j],
                first_reached=self.recorder.first_reached(j, last),
                info=info,
                dual=self._dual[j],
                products=int(self._products[j]),
            ))
        return out
