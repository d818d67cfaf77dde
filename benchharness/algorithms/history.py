"""Per-iteration bookkeeping of a batch: the history rows and the exact first-reached iterations.

What is recorded
----------------
* **History rows** (``Trace.history``, columns ``HISTORY_COLUMNS``, then one
  ``err_x_bpdn@<sigma>`` per BPDN reference: a run shared by several sigmas carries the
  curve of each) at every iteration
  ``1..RECORD_ALL_UNTIL``, then at ``LOG_POINTS_PER_DECADE`` log-spaced iterations per
  decade, at every iteration budget of ``vocabulary.BUDGETS`` and at ``max_iter``; and
  always at the iterate a column returns (its last row is ``Trace.iterations``).
* **First-reached** (``Trace.first_reached[ref][eps]``): the first iteration whose
  relative error to the reference is ``<= eps``, for every ``eps`` in
  ``vocabulary.EPSILONS``. Exact at every iteration, also where the history is
  subsampled: the errors (``O(n)`` per column and reference) are computed at every
  iteration while some ``eps`` is still unreached for a live column, and only at the
  history's iterations afterwards.

The errors, the objective and the support size cost ``O(n)`` per column; the residual
comes for free from the product ``A x_k`` every method forms anyway. The batch's clock
(``TauBatch``) is paused while this module works, so ``Trace.seconds`` leaves it out.
A method that knows rows holding each column's nonzeros (GeLMA's E on its fast paths)
gives them as :attr:`Recorder.held` (``batch.steps(s, held=f)``): a large iterate is
then measured on those rows and the references' (:func:`.fused.scan_held_columns`), the
same terms as over n summed in another order.

Deferred rows
-------------
While every column of a batch is live, a small C-order iterate (below
:data:`.fused.FUSED_MIN_ROWS` rows) is kept as a copy, to be measured in a block of up
to :data:`DEFER_ROWS` rows: when the block is full, before a column's last row, and
before any result is read. On the paper's 100 x 1681 imaging matrix the ten or so numpy
calls of a row cost about a third of the iteration's two products; on a block they are
made a few times for all its rows. The values are those of the row-by-row route bit for
bit (each row through the same functions, on the same contiguous data;
``tests/algorithms/test_history.py`` compares the two), and the first-reached
iterations stay exact: every deferred row has its errors. The copies are kept by
:class:`.deferred_rows.DeferredRows`; the measures of a row or a block are in
:mod:`.row_measures`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import pandas as pd

from ..vocabulary import BUDGETS, EPSILONS, Objective
from .deferred_rows import DeferredRows
from .fused import (
    FUSED_MIN_ROWS,
    fused_layout,
    scan_block,
    scan_columns,
    scan_held_columns,
    small_route,
)
from .references import REFERENCE_NAMES, References, bpdn_reference
from .row_measures import (
    Reference,
    ScanReferences,
    block_errors,
    count_columns,
    dense_l1,
    relative_errors,
    sparse_support,
)
from .trace import HISTORY_COLUMNS

__all__ = [
    "RECORD_ALL_UNTIL",
    "LOG_POINTS_PER_DECADE",
    "DEFER_ROWS",
    "DEFER_BYTES",
    "record_schedule",
    "relative_errors",
    "sparse_support",
    "Recorder",
]

#: Every iteration up to this one is in the history.
RECORD_ALL_UNTIL = 5000

#: Beyond ``RECORD_ALL_UNTIL``: this many log-spaced iterations per decade.
LOG_POINTS_PER_DECADE = 100

#: Most rows of a deferred block (module notes; 0: every row measured when observed),
#: and the most bytes a block may hold.
DEFER_ROWS = 64
DEFER_BYTES = 2**22

_FIELDS = HISTORY_COLUMNS[1:]  # every column but "iteration"
_RESIDUAL = _FIELDS.index("residual")
_OBJECTIVE = _FIELDS.index("objective")
_SUPPORT = _FIELDS.index("support_size")


def record_schedule(max_iter: int, *, every_until: int | None = None,
                    per_decade: int | None = None,
                    budgets: Sequence[int] = BUDGETS) -> np.ndarray:
    """The iterations (sorted, in ``1..max_iter``) at which every live column is recorded.

    All of ``1..min(every_until, max_iter)``, then ``round(every_until * 10**(j /
    per_decade))`` for ``j = 1, 2, ...`` up to ``max_iter``, every budget of
    ``vocabulary.BUDGETS`` not above ``max_iter``, and ``max_iter`` itself. The defaults
    are :data:`RECORD_ALL_UNTIL` and :data:`LOG_POINTS_PER_DECADE`.
    """
    every_until = RECORD_ALL_UNTIL if every_until is None else every_until
    per_decade = LOG_POINTS_PER_DECADE if per_decade is None else per_decade
    head = np.arange(1, min(every_until, max_iter) + 1, dtype=np.int64)
    parts = [head, np.asarray([b for b in budgets if b <= max_iter], dtype=np.int64),
             np.asarray([max_iter], dtype=np.int64)]
    if max_iter > every_until:
        decades = np.log10(max_iter / every_until)
        j = np.arange(1, int(np.ceil(decades * per_decade)) + 1)
        tail = np.round(every_until * 10.0 ** (j / per_decade)).astype(np.int64)
        parts.append(tail[tail <= max_iter])
    return np.unique(np.concatenate(parts))


def _scanned(X: np.ndarray) -> bool:
    """Whether an (n, k) iterate is measured by the compiled scan (:mod:`.fused`): of its
    layout, and large or where small iterates take the compiled loops."""
    return fused_layout(X) and (X.shape[0] >= FUSED_MIN_ROWS or small_route())


class Recorder:
    """History rows and first-reached iterations of the k columns of one batch.

    Parameters
    ----------
    references : References
        Validated (``References.coerce``) for this batch of k columns.
    k : int
        Columns (taus) in the batch.
    taus : ndarray of shape (k,)
        For the LASSO objective.
    objective : {"bp", "lasso", "bpdn"}
        ``bp`` (or its old name ``l1``) and ``bpdn``: ``||x||_1`` (basis pursuit, and
        BPDN, whose constraint the residual column shows); ``lasso``:
        ``tau ||x||_1 + ||A x - y||^2 / 2``.
    y_norm : float
        ``||y||``, for the relative residual.
    max_iter : int
        The batch's iteration bound (sets the schedule).
    epsilons, budgets : sequences, optional
        The accuracies whose first-reached iterations are kept and the iteration budgets
        always in the history; default ``vocabulary.EPSILONS`` and ``BUDGETS`` (the
        results' columns).
    """

    def __init__(self, references: References, k: int, *, taus: np.ndarray, objective: str,
                 y_norm: float, max_iter: int, epsilons: Sequence[float] = EPSILONS,
                 budgets: Sequence[int] = BUDGETS) -> None:
        try:
            self.objective = Objective(objective)
        except ValueError:
            raise ValueError(f"objective must be 'bp' (or 'l1'), 'lasso' or 'bpdn', got "
                             f"{objective!r}") from None
        self.k = k
        self._eps = np.asarray(sorted(epsilons, reverse=True), dtype=float)
        self._eps_ascending = self._eps[::-1].copy()
        self.taus = np.asarray(taus, dtype=float)
        self._y_scale = y_norm if y_norm > 0 else 1.0
        schedule = record_schedule(max_iter, budgets=budgets)
        self._scheduled = frozenset(schedule.tolist())
        # references present: (name, field row in the value block, array, norms per
        # column, its rows when sparse)
        self._refs: list[Reference] = []
        # the fixed columns, then one error column per BPDN reference (one per sigma)
        bpdn = [(bpdn_reference(sigma), x) for sigma, x in references.x_bpdn]
        self._fields: tuple[str, ...] = (*_FIELDS, *(f"err_{name}" for name, _ in bpdn))
        given = [(name, getattr(references, name)) for name in REFERENCE_NAMES]
        for name, arr in [*given, *bpdn]:
            if arr is None:
                continue
            # a reference equal to an earlier one (x_bp = x_true on certified instances)
            # shares its array, whose errors observe() then computes once
            arr = next((a for _, _, a, _, _ in self._refs
                        if a.shape == arr.shape and np.array_equal(a, arr)), arr)
            norms = np.linalg.norm(arr, axis=0) * np.ones(k)
            norms[norms == 0] = 1.0
            self._refs.append((name, self._fields.index(f"err_{name}"), arr, norms,
                               sparse_support(arr)))
        #: ref name -> (len(EPSILONS), k) first iteration reaching each eps; 0 = not yet.
        self._first = {name: np.zeros((self._eps.size, k), dtype=np.int64)
                       for name, *_ in self._refs}
        #: ref name -> (k,) how many eps (a prefix of the descending EPSILONS) are reached.
        self._level = {name: np.zeros(k, dtype=np.int64) for name, *_ in self._refs}
        #: ref name -> per column, the eps its error must reach next (-1 once all are):
        #: compared on Python floats at every iteration, where numpy calls on k numbers
        #: cost more than the comparisons.
        first_eps = float(self._eps[0]) if self._eps.size else -1.0
        self._next_eps = {name: [first_eps] * k for name, *_ in self._refs}
        rows = schedule.size + k + 1
        self._iter = np.zeros(rows, dtype=np.int64)
        self._values = np.full((rows, len(self._fields), k), np.nan)
        self._present = np.zeros((rows, k), dtype=bool)
        self._n_rows = 0
        self._last_row = np.full(k, -1, dtype=np.int64)  # iteration of each column's last row
        self._nonzero = np.empty(0, dtype=bool)  # scratch for X != 0 (see _mask)
        self._absolute = np.empty(0)  # and for |X| (see _scratch)
        # per iterate dtype, made on the first scanned iterate
        self._scan_refs: dict[np.dtype, ScanReferences | None] = {}
        self._deferred = DeferredRows()  # module notes
        #: The rows that hold every nonzero of each live column of the iterates observed,
        #: when the method knows them (GeLMA's E on its fast paths): ``held()`` gives them
        #: per live column, sorted; the scan then reads those rows, not all n.
        self.held: Callable[[], list[np.ndarray]] | None = None

    # -- per iteration -----------------------------------------------------------------
    def scheduled(self, iteration: int) -> bool:
        return iteration in self._scheduled

    def _pending(self, active: np.ndarray) -> bool:
        live = active.tolist()
        return any(next_eps[c] >= 0 for next_eps in self._next_eps.values() for c in live)

    def observe(self, iteration: int, X: np.ndarray, residual_norm: np.ndarray,
                active: np.ndarray, finishing: np.ndarray | None) -> None:
        """Iterate ``iteration`` of the live columns ``active`` (original indices).

        ``X`` is (n, len(active)); ``residual_norm`` holds ``||A x - y||`` per live
        column; ``finishing`` marks the live columns that return this iterate (their
        last row), None when none does.
        """
        full = iteration in self._scheduled
        ending = finishing is not None and bool(finishing.any())
        if not (full or ending or (self._refs and self._pending(active))):
            return
        if (DEFER_ROWS and not ending and active.size == self.k
                and X.shape[0] < FUSED_MIN_ROWS and X.flags.c_contiguous):
            self._defer(iteration, X, residual_norm, full)
            return
        self._flush()
        # Every column live (the common case) needs no fancy indexing, which would copy
        # the (n, k) references at every iteration.
        every = active.size == self.k
        live = range(self.k) if every else active.tolist()
        # one compiled pass gives the nonzeros, the l1 norms and the errors to every
        # reference (.fused)
        scan = self._scan(X, active, every) if _scanned(X) else None
        refs = self._scan_refs.get(X.dtype)
        slot = {} if scan is None or refs is None else refs.index
        errors: list[tuple[int, np.ndarray]] = []  # (field row, error per live column)
        seen: dict[int, np.ndarray] = {}  # one reference given twice (x_bp = x_true): once
        for name, row, arr, norms, support in self._refs:
            ref_norms = norms if every else norms[active]
            if id(arr) in seen:
                err = seen[id(arr)]
            elif scan is not None:
                err = np.sqrt(scan[2][slot[id(arr)]]) / ref_norms
            elif every:
                err = relative_errors(X, arr, norms, support)
            else:
                err = relative_errors(X, arr[:, active] if arr.ndim == 2 else arr, ref_norms,
                                      support)
            seen[id(arr)] = err
            errors.append((row, err))
            next_eps = self._next_eps[name]
            if any(e <= next_eps[c] for e, c in zip(err.tolist(), live, strict=True)):
                # eps reached by err: the EPSILONS >= err, a prefix of the descending tuple
                reached = self._eps.size - np.searchsorted(self._eps_ascending, err,
                                                           side="left")
                level = self._level[name]
                up = reached > (level if every else level[active])
                first = self._first[name]
                for i in np.flatnonzero(up):
                    col = active[i]
                    first[level[col]:reached[i], col] = iteration
                    level[col] = reached[i]
                    next_eps[col] = (float(self._eps[reached[i]]) if reached[i] < self._eps.size
                                     else -1.0)
        l1_count = None if scan is None else (scan[1], scan[0])
        if full:
            self._store(iteration, X, residual_norm, active, errors, l1_count)
        elif ending:
            assert finishing is not None
            cols = np.flatnonzero(finishing)
            l1, count = self._l1_and_count(X) if l1_count is None else l1_count
            self._store(iteration, X[:, cols], residual_norm[cols], active[cols],
                        [(row, err[cols]) for row, err in errors], (l1[cols], count[cols]))

    def _defer(self, iteration: int, X: np.ndarray, residual_norm: np.ndarray,
               full: bool) -> None:
        """Keep iterate ``iteration`` (every column live) in the deferred block."""
        if not self._deferred.fits(X):
            self._flush()
            self._deferred.reset(X, DEFER_ROWS, DEFER_BYTES)
        if self._deferred.add(iteration, X, residual_norm, full):
            self._flush()

    def _flush(self) -> None:
        """Measure the deferred rows: errors and first-reached on every one, the history
        row on those of the schedule. Each number as the row-by-row route forms it: the
        compiled scan of each row, or where the scan is not taken (module notes), the
        distances :func:`.norms.column_norms` of each row's difference (one column: a
        BLAS dot product over it) and the l1 norms :func:`.row_measures.dense_l1` of each
        row's moduli (one column: numpy's pairwise sum of a contiguous vector)."""
        block = self._deferred.take()
        if block is None:
            return
        B, iters = block.iterates, block.iterations  # (b, n, k), (b,)
        refs = self._scan_references(B.dtype) if _scanned(B[0]) else None
        errors: list[tuple[int, np.ndarray]] = []
        if refs is not None:  # one compiled pass over the block, each row as alone
            count, l1, err2 = scan_block(B, refs.rows, refs.values, refs.all_cols)
            for name, row, arr, norms, _ in self._refs:
                err = np.sqrt(err2[:, refs.index[id(arr)]]) / norms  # (b, k)
                errors.append((row, err))
                self._reach(name, err, iters)
        else:
            absolute = self._scratch(B.shape)  # |B| first: the errors may use B in place
            np.abs(B, out=absolute)
            seen: dict[int, np.ndarray] = {}
            for name, row, arr, norms, support in self._refs:
                err = seen.get(id(arr))
                if err is None:
                    ref = arr if arr.ndim == 2 else arr[:, None]
                    err = block_errors(B, ref, support) / norms  # (b, k)
                    seen[id(arr)] = err
                errors.append((row, err))
                self._reach(name, err, iters)
        rows = np.flatnonzero(block.scheduled)
        if not rows.size:
            return
        every = rows.size == iters.size
        if refs is None:
            moduli = absolute if every else absolute[rows]
            if moduli.shape[2] == 1:
                l1 = moduli[:, :, 0].sum(axis=1)[:, None]
            else:
                l1 = np.stack([dense_l1(m) for m in moduli])
            count = np.count_nonzero(moduli, axis=1)  # |v| = 0 iff v = 0
        elif not every:
            l1, count = l1[rows], count[rows]
        residual = block.residual_norms if every else block.residual_norms[rows]
        r, f = self._n_rows, rows.size
        self._grow(r + f)
        self._n_rows = r + f
        self._iter[r:r + f] = iters if every else iters[rows]
        values = self._values[r:r + f]  # (f, fields, k)
        for row, err in errors:
            values[:, row] = err if every else err[rows]
        if self.objective == "lasso":
            objective = self.taus * l1
            objective += 0.5 * residual**2
            values[:, _OBJECTIVE] = objective
        else:
            values[:, _OBJECTIVE] = l1
        values[:, _RESIDUAL] = residual / self._y_scale
        values[:, _SUPPORT] = count
        self._present[r:r + f] = True
        self._last_row[:] = self._iter[r + f - 1]

    def _reach(self, name: str, err: np.ndarray, iters: np.ndarray) -> None:
        """First-reached iterations of reference ``name`` from a block's errors (b, k)."""
        level, first, next_eps = self._level[name], self._first[name], self._next_eps[name]
        for j in range(err.shape[1]):
            for i in range(int(level[j]), self._eps.size):  # eps descending: stop at a miss
                hit = np.flatnonzero(err[:, j] <= self._eps[i])
                if not hit.size:
                    break
                first[i, j] = iters[hit[0]]
                level[j] = i + 1
            next_eps[j] = float(self._eps[level[j]]) if level[j] < self._eps.size else -1.0

    def _grow(self, rows: int) -> None:
        """Room for ``rows`` history rows (more finishing rows than foreseen)."""
        while rows > self._iter.size:
            grow = max(16, self._iter.size // 4)
            self._iter = np.concatenate([self._iter, np.zeros(grow, dtype=np.int64)])
            self._values = np.concatenate(
                [self._values, np.full((grow, len(self._fields), self.k), np.nan)])
            self._present = np.concatenate([self._present, np.zeros((grow, self.k), bool)])

    def _l1_and_count(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``||X[:, j]||_1`` and the number of nonzeros of every column, by dense passes
        (in buffers kept across rows when X is C-order, whose sums are those over fresh
        arrays); or the compiled scan's pass against no reference (module notes)."""
        if _scanned(X):
            count, l1, _ = scan_columns(X, np.empty(0, dtype=np.int64),
                                        np.empty((0, 0, 1), dtype=X.dtype),
                                        np.zeros(X.shape[1], dtype=np.int64))
            return l1, count
        if not X.flags.c_contiguous:
            return dense_l1(np.abs(X)), count_columns(X != 0)
        absolute = self._scratch(X.shape)
        np.abs(X, out=absolute)
        nonzero = self._mask(X.shape)
        np.not_equal(X, 0, out=nonzero)
        return dense_l1(absolute), count_columns(nonzero)

    def _scan(self, X: np.ndarray, active: np.ndarray, every: bool
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """:func:`.fused.scan_columns` of X (which is :func:`_scanned`) against the
        references: (nonzeros (k,), l1 (k,), squared errors (references, k)); None when
        the references cannot be (:meth:`_scan_references`)."""
        refs = self._scan_references(X.dtype)
        if refs is None:
            return None
        cols = refs.all_cols if every else refs.all_cols[active]
        if self.held is not None:
            return scan_held_columns(X, self.held(), refs.rows, refs.values, cols)
        return scan_columns(X, refs.rows, refs.values, cols)

    def _scan_references(self, dtype: np.dtype) -> ScanReferences | None:
        """The references as the scan of an iterate of ``dtype`` takes them, made once;
        None for a complex reference and a real iterate (the dense passes measure it)."""
        if dtype not in self._scan_refs:
            self._scan_refs[dtype] = ScanReferences.of(self._refs, dtype, self.k)
        return self._scan_refs[dtype]

    def finish_at(self, iteration: int, x: np.ndarray, residual_norm: float, col: int) -> None:
        """Make ``x`` (iterate ``iteration`` of column ``col``) that column's last row.

        For a column that returns an earlier iterate than the one just observed (a
        diverged column returns the last iterate that passed the checks); nothing is
        added when that row is already there.
        """
        self._flush()
        if self._last_row[col] == iteration:
            return
        one = np.asarray([col])
        errors = [(row, relative_errors(x[:, None], arr[:, one] if arr.ndim == 2 else arr,
                                        norms[one]))
                  for _, row, arr, norms, _ in self._refs]
        self._store(iteration, x[:, None], np.asarray([residual_norm]), one, errors)

    def _store(self, iteration: int, X: np.ndarray, residual_norm: np.ndarray,
               cols: np.ndarray, errors: list[tuple[int, np.ndarray]],
               l1_count: tuple[np.ndarray, np.ndarray] | None = None) -> None:
        r = self._n_rows
        self._grow(r + 1)
        self._n_rows = r + 1
        self._iter[r] = iteration
        # Every column (they stay in order): the row itself, all NaN so far, is written in
        # place; a few columns: a block of their own, scattered into the row at the end.
        # Each numpy call counts here, recording being a per-iteration cost on k numbers.
        every = cols.size == self.k
        block = self._values[r] if every else np.full((len(self._fields), cols.size), np.nan)
        for row, err in errors:
            block[row] = err
        l1, count = self._l1_and_count(X) if l1_count is None else l1_count
        if self.objective == "lasso":
            np.multiply(self.taus if every else self.taus[cols], l1, out=block[_OBJECTIVE])
            block[_OBJECTIVE] += 0.5 * residual_norm**2
        else:
            block[_OBJECTIVE] = l1
        np.divide(residual_norm, self._y_scale, out=block[_RESIDUAL])
        block[_SUPPORT] = count
        if every:
            self._present[r] = True
            self._last_row[:] = iteration
        else:
            self._values[r][:, cols] = block
            self._present[r, cols] = True
            self._last_row[cols] = iteration

    def _mask(self, shape: tuple[int, ...]) -> np.ndarray:
        """A C-order boolean buffer of ``shape`` kept across rows: at n = 10^5..10^6 a
        fresh temporary per iteration is a fresh mapping for the allocator to fault in.
        A new one only when the live columns change."""
        if self._nonzero.shape != shape:
            self._nonzero = np.empty(shape, dtype=bool)
        return self._nonzero

    def _scratch(self, shape: tuple[int, ...]) -> np.ndarray:
        """A C-order float buffer of ``shape`` kept across rows, as :meth:`_mask`."""
        if self._absolute.shape != shape:
            self._absolute = np.empty(shape)
        return self._absolute

    # -- results -------------------------------------------------------------------------
    def history(self, col: int, last: int) -> pd.DataFrame:
        """Column ``col``'s history: its rows up to iteration ``last``, in order."""
        self._flush()
        rows = np.flatnonzero(self._present[: self._n_rows, col])
        rows = rows[self._iter[rows] <= last]
        order = np.argsort(self._iter[rows], kind="stable")
        rows = rows[order]
        data: dict[str, np.ndarray] = {"iteration": self._iter[rows].copy()}
        vals = self._values[rows][:, :, col]
        for i, name in enumerate(self._fields):
            data[name] = vals[:, i].copy()
        data["support_size"] = data["support_size"].astype(np.int64)
        return pd.DataFrame(data, columns=["iteration", *self._fields])

    def first_reached(self, col: int, last: int) -> dict[str, dict[float, int]]:
        """``{ref: {eps: first iteration}}`` for column ``col`` (iterations up to ``last``)."""
        self._flush()
        out: dict[str, dict[float, int]] = {}
        for name, first in self._first.items():
            out[name] = {float(e): int(first[i, col]) for i, e in enumerate(self._eps)
                         if 0 < first[i, col] <= last}
        return out
