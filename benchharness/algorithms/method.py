"""``bh.method``: a solver written as a plain function of ``(A, y, tau)``, judged as built-ins.

>>> import benchharness as bh
>>> @bh.method(solves="lasso")
... def my_ista(A, y, tau, *, max_iter, callback, step=None):
...     ...                      # A counts its products; callback(x) records x and says stop
...     return x                 # or bh.Result(x, iterations=..., converged=...)
>>> trace = bh.solve(problem, my_ista, alpha=0.1)

The decorated object is a method of the common signature
``fn(problem, taus, *, max_iter, tol, references=None, **settings) -> list[Trace]``, so it
goes wherever a method name goes: :func:`benchharness.solve`, a case file's
``[algorithms."module:function"]``, the entry-point group. For each tau the harness

* hands the box ``A``, a :class:`.measured.MeasuredMatrix` (``A @ v``, ``A.T``, ``A.H``,
  ``matvec``/``rmatvec``, ...) whose every product is counted, ``y``, and ``tau`` (a
  basis-pursuit box may ignore it);
* times the whole call, set-up included, less the recording the callback does;
* records every iterate handed to ``callback(x)`` as the built-ins' are (``first_reached``
  exact), and answers True when the box should stop: the harness's practical stop (the
  relative change ``||x_k - x_{k-1}|| / ||x_k|| <= tol``), the budget (``max_iter``
  iterates) or divergence. ``callback(x, residual=r)`` with ``r = y - A x``, when the box
  has it, spares the harness one (uncounted) product for the history's residual;
* judges the returned ``x`` (or :class:`Result`): its ``converged`` is the box's own claim,
  kept as the trace's status and audited against the exact truth in the report.

Products the counter cannot see (the box took ``np.asarray(A)`` or indexed ``A``) are not
guessed: ``Trace.products`` is None ("not counted") unless the decorator declares the
box's products per iteration (``products=2``: ``2 * iterations``).
"""

from __future__ import annotations

import inspect
import math
import time
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import BenchharnessError, InvalidParameter, SolverError
from ..problem import Problem
from ..vocabulary import Objective, TraceStatus
from .batch import DEFAULT_MAX_ITER, DEFAULT_TOL, DIVERGENCE_RESIDUAL, check_taus
from .measured import MeasuredMatrix, close
from .per_tau import PeerColumn, PeerResult, check_budget, check_sigma, column_references
from .products import ProductCounter
from .references import References
from .trace import Trace

__all__ = ["Result", "method", "ToleranceWarning", "MethodFunction", "own_stopping_rule"]

#: The box's own keywords, filled in by the harness (not settings); ``sigma`` only for a
#: box that solves BPDN, which must take it.
BOX_KEYWORDS = ("max_iter", "callback", "tol", "rng", "sigma")

_TINY = 1e-300


class ToleranceWarning(UserWarning):
    """``tol`` was given to a method that has its own stopping rule and cannot take it."""


@dataclass(frozen=True)
class Result:
    """What a box may return instead of a bare ``x``.

    ``iterations``: its own count (default: the iterates it handed to ``callback``);
    ``converged``: its own claim that its stopping rule was met (None: no claim; the
    status is then the harness's: ``converged`` if its practical stop fired,
    ``diverged`` if the residual blew up, else ``max_iter``); ``message``: anything it
    wants in the trace.
    """

    x: Any
    iterations: int | None = None
    converged: bool | None = None
    message: str = ""
    #: products the box made on the entries of A (invisible to the counter), by its own
    #: count: added to those the counted A saw (None: it states none)
    products: int | None = None
    #: facts for ``Trace.info`` (a duality gap, a count of epochs, ...)
    info: Mapping[str, Any] = field(default_factory=dict)


class _Callback:
    """``callback(x)`` of one tau: records the iterate, answers whether to stop."""

    def __init__(self, column: PeerColumn, *, tol: float, max_iter: int) -> None:
        self.column = column
        self.tol = tol
        self.max_iter = max_iter
        self.calls = 0
        self.stopped_by = ""  # the TraceStatus of the harness's first "stop", "" before
        problem = column.problem
        # x_0 = 0, as for the built-ins: an x_1 = 0 (tau >= ||A^* y||_inf) stops at once
        self._prev: np.ndarray = np.zeros(problem.n, dtype=problem.dtype)
        self._bound = DIVERGENCE_RESIDUAL * (column.y_norm if column.y_norm > 0 else 1.0)
        self._n, self._m = problem.n, problem.m
        self._real = not problem.is_complex
        #: set when the call it was made for has returned (see _Access.closed)
        self.closed = ""

    def __call__(self, x: Any, residual: Any = None) -> bool:
        start = time.perf_counter()
        column = self.column
        if self.closed:
            raise SolverError(self.closed)
        x = _vector(column.algorithm, "handed callback an iterate", x, self._n, self._real)
        self.calls += 1
        r_norm = None
        if residual is not None:
            r = np.asarray(residual)
            if r.size != self._m or r.ndim > 2:
                raise SolverError(f"method {column.algorithm!r} handed callback a residual of "
                                  f"shape {r.shape}; expected y - A x, ({self._m},)")
            r_norm = float(np.linalg.norm(r))
        column.recording_seconds += time.perf_counter() - start
        column.iterate(x, residual_norm=r_norm)  # times itself
        start = time.perf_counter()
        xk = column.last_x
        stop = ""
        if xk is None or column.last_residual > self._bound or not column.last_finite:
            stop = TraceStatus.DIVERGED
        elif self.calls >= self.max_iter:
            stop = TraceStatus.MAX_ITER
        elif self.tol > 0:
            change = float(np.linalg.norm(xk - self._prev)) / max(float(np.linalg.norm(xk)),
                                                                   _TINY)
            if change <= self.tol:
                stop = TraceStatus.CONVERGED
        if xk is not None:
            self._prev = xk
        if stop and not self.stopped_by:
            self.stopped_by = stop
        column.recording_seconds += time.perf_counter() - start
        return bool(stop)


def own_stopping_rule(method: str, tol: float, setting: str, value: Any) -> None:
    """Warn that ``tol`` does nothing for a method that stops by its own ``setting``.

    For boxes that take ``tol`` only to say so: the default ``tol`` stays silent, any
    other value is named with the setting that does the job.
    """
    if tol != DEFAULT_TOL:
        warnings.warn(f"{method} stops by its own rule ({setting}={value!r}); tol={tol:g} "
                      f"does not apply to it: set {setting} instead", ToleranceWarning,
                      stacklevel=4)


def _status(result: Result, callback: _Callback) -> str:
    """The box's claim when it makes one; else how the harness's stop ended it."""
    if result.converged is not None:
        return TraceStatus.CONVERGED if result.converged else TraceStatus.MAX_ITER
    if callback.stopped_by in (TraceStatus.CONVERGED, TraceStatus.DIVERGED):
        return callback.stopped_by
    return TraceStatus.MAX_ITER


def _vector(name: str, what: str, v: Any, n: int, real: bool) -> np.ndarray:
    """An iterate of n entries ((n,), or (n, 1) and (1, n) flattened), or one error line;
    complex entries on real data only with zero imaginary parts (dropped)."""
    v = np.asarray(v)
    if v.ndim == 2 and 1 in v.shape:
        v = v.reshape(-1)
    if v.shape != (n,):
        raise SolverError(f"method {name!r} {what} of shape {v.shape}; expected ({n},)")
    if real and np.iscomplexobj(v):
        if np.any(v.imag):
            raise SolverError(f"method {name!r} {what} with complex entries; the data are "
                              "real, and so is x")
        v = v.real
    return v


def _as_result(name: str, out: Any, n: int, real: bool) -> Result:
    """The box's return as a :class:`Result` with a finite (n,) x, or one error line."""
    if isinstance(out, Trace) or (isinstance(out, (list, tuple)) and out
                                  and isinstance(out[0], Trace)):
        raise SolverError(f"method {name!r} returned a Trace; a function of (A, y, tau) "
                          "returns x or bh.Result(x, ...) (the harness builds the Trace)")
    result = out if isinstance(out, Result) else Result(out)
    try:
        x = np.asarray(result.x)
    except Exception:
        x = np.asarray(None)
    if x.dtype == object or not np.issubdtype(x.dtype, np.number):
        raise SolverError(f"method {name!r} returned {type(result.x).__name__}; expected x, "
                          f"an array of {n} numbers, or bh.Result(x, ...)")
    x = _vector(name, "returned x", x, n, real)
    bad = int(np.count_nonzero(~np.isfinite(x)))
    if bad:
        raise SolverError(f"method {name!r} returned x with {bad} non-finite "
                          f"entr{'y' if bad == 1 else 'ies'} (of {n})")
    if result.converged is not None and not isinstance(result.converged, (bool, np.bool_)):
        raise SolverError(f"method {name!r} returned converged={result.converged!r}; "
                          "expected True, False or None")
    try:
        info = dict(result.info)
    except (TypeError, ValueError):
        raise SolverError(f"method {name!r} returned info={result.info!r}; expected a "
                          "mapping of names to values") from None
    return Result(x, _count(name, "iterations", result.iterations),
                  None if result.converged is None else bool(result.converged),
                  str(result.message), _count(name, "products", result.products), info)


def _count(name: str, field_name: str, value: Any) -> int | None:
    """A count the box returned (``iterations``, ``products``) as an int, or one line."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise SolverError(f"method {name!r} returned {field_name}={value!r}; "
                          "expected an int >= 0")
    return int(value)


class MethodFunction:
    """A box made a method (:func:`method`): callable with the common signature.

    ``box`` is the user's function, ``solves`` what it is judged against, ``products`` its
    declared products per iteration (None: counted).
    """

    def __init__(self, box: Callable[..., Any], *, solves: str, name: str | None,
                 products: float | None) -> None:
        self.box = box
        self.solves = Objective(solves)
        self.name = name or getattr(box, "__name__", type(box).__name__)
        self.products = products
        self.__name__ = self.name
        self.__qualname__ = getattr(box, "__qualname__", self.name)
        self.__module__ = getattr(box, "__module__", __name__)
        self.__doc__ = inspect.getdoc(box) or ""
        params = inspect.signature(box).parameters
        self._takes = {k for k in BOX_KEYWORDS if k in params}
        self._var_keyword = any(p.kind is p.VAR_KEYWORD for p in params.values())
        settings = [p for k, p in params.items()
                    if p.kind is p.KEYWORD_ONLY and k not in BOX_KEYWORDS]
        P = inspect.Parameter
        common = [P("problem", P.POSITIONAL_OR_KEYWORD), P("taus", P.POSITIONAL_OR_KEYWORD),
                  P("max_iter", P.KEYWORD_ONLY, default=DEFAULT_MAX_ITER),
                  P("tol", P.KEYWORD_ONLY, default=DEFAULT_TOL),
                  P("references", P.KEYWORD_ONLY, default=None)]
        if "rng" in self._takes:
            common.append(P("rng", P.KEYWORD_ONLY, default=None))
        if self.solves == Objective.BPDN:
            common.append(P("sigma", P.KEYWORD_ONLY, default=None))
        extra = [P("settings", P.VAR_KEYWORD)] if self._var_keyword else []
        self.__signature__ = inspect.Signature([*common, *settings, *extra])

    def __repr__(self) -> str:
        return f"<method {self.name!r} (solves {self.solves.value}) of {self.box!r}>"

    def __call__(self, problem: Problem, taus: Any, *, max_iter: int = DEFAULT_MAX_ITER,
                 tol: float = DEFAULT_TOL,
                 references: References | Mapping[str, Any] | None = None,
                 rng: np.random.Generator | None = None, sigma: float | None = None,
                 **settings: Any) -> list[Trace]:
        taus = check_taus(taus)
        max_iter, _ = check_budget(max_iter, tol)
        refs = References.coerce(references, problem, taus.size)
        base = getattr(problem, "original", problem)  # a counted view's data: ours counts
        kwargs = dict(settings)
        if "max_iter" in self._takes:
            kwargs["max_iter"] = max_iter
        if "tol" in self._takes:
            kwargs["tol"] = tol
        if "rng" in self._takes:
            kwargs["rng"] = rng if rng is not None else np.random.default_rng(0)
        if self.solves == Objective.BPDN:
            kwargs["sigma"] = check_sigma(self.name, sigma)
        elif sigma is not None:
            raise InvalidParameter(f"method {self.name!r} solves {self.solves}, not bpdn: "
                                   f"it takes no sigma (got sigma = {sigma!r})")
        traces = [self._one_tau(base, float(tau), column_references(refs, j), max_iter, tol,
                                kwargs) for j, tau in enumerate(taus)]
        return traces

    def _one_tau(self, problem: Problem, tau: float, refs: References, max_iter: int,
                 tol: float, kwargs: dict[str, Any]) -> Trace:
        counter = ProductCounter()
        A = MeasuredMatrix.of(problem, counter)
        column = PeerColumn(problem, tau, refs, algorithm=self.name,
                            objective=self.solves, max_iter=max_iter)
        callback = _Callback(column, tol=tol, max_iter=max_iter)
        if "callback" in self._takes:
            kwargs = {**kwargs, "callback": callback}
        y = np.array(problem.y, copy=True)
        y.flags.writeable = False
        start = time.perf_counter()
        try:
            out = self.box(A, y, tau, **kwargs)
        except BenchharnessError:  # the harness's own (unsupported data, a bad iterate...)
            raise
        except SystemExit as exc:  # not the end of the run: a failed cell
            raise SolverError(f"method {self.name!r} called sys.exit({exc.code!r}) at "
                              f"tau = {tau:.6g}") from exc
        except Exception as exc:
            raise SolverError(f"method {self.name!r} raised {type(exc).__name__} at "
                              f"tau = {tau:.6g}: {exc}") from exc
        finally:  # what the box kept of this call counts on this trace, or fails loudly
            stale = (f"method {self.name!r} used the A or callback of its call at tau = "
                     f"{tau:.6g} after that call returned; each call gets its own")
            close(A, stale)
            callback.closed = stale
        seconds = time.perf_counter() - start - column.recording_seconds
        result = _as_result(self.name, out, problem.n, not problem.is_complex)
        if result.iterations is not None and result.iterations < callback.calls:
            # the history has a row per iterate handed over: fewer iterations than rows
            # would end it before its own last rows
            raise SolverError(f"method {self.name!r} returned iterations="
                              f"{result.iterations} after handing callback "
                              f"{callback.calls} iterates; expected at least as many (or "
                              "None: the callbacks are counted)")
        iterations = result.iterations if result.iterations is not None else callback.calls
        declared_unknown = ""
        if self.products is not None:
            products: int | None = max(int(round(self.products * iterations)),
                                       counter.products)  # never below what A counted
            if result.iterations is None and not callback.calls:  # per iteration of none
                products = None if A.raw_access or not counter.products else counter.products
                if products is None:
                    declared_unknown = (f"products={self.products:g} is per iteration, and "
                                        "the method reported no iterations (no callback, "
                                        "no Result.iterations)")
        elif result.products is not None:
            products = counter.products + result.products
        elif A.raw_access:
            products = None
        else:
            products = counter.products
        if (tol != DEFAULT_TOL and not callback.calls and "tol" not in self._takes):
            warnings.warn(f"method {self.name!r} neither takes tol nor calls callback: "
                          f"tol={tol:g} had no effect (its own stopping rule decided)",
                          ToleranceWarning, stacklevel=3)
        status = _status(result, callback)
        info: dict[str, Any] = dict(result.info)  # the harness's own facts win
        info.update({"batch_size": 1, "callback_calls": callback.calls,
                     "claims_converged": result.converged})
        if declared_unknown:
            info["products_not_counted"] = declared_unknown
        if A.raw_access and self.products is None and result.products is None:
            info["products_not_counted"] = (f"the method took the entries of A "
                                            f"({A.raw_access}): its products are invisible")
        peer = PeerResult(result.x, iterations, status, result.message)
        return column.trace(peer, seconds=seconds, products=products, info=info)


def method(fn: Callable[..., Any] | None = None, *, solves: str = "lasso",
           name: str | None = None, products: float | None = None) -> Any:
    """Make ``fn(A, y, tau, *, max_iter, callback, **settings)`` a method of the harness.

    Parameters
    ----------
    solves : {"lasso", "bp", "bpdn"}
        Which exact answer it is judged against: ``x_lasso(tau)``, ``x_bp`` or
        ``x_bpdn(sigma)``. A ``"bpdn"`` box takes the keyword ``sigma``, the absolute
        bound ``||A x - y||_2 <= sigma`` it is to solve at (it may ignore ``tau``).
    name : str, optional
        Its name in traces and reports (default: the function's name).
    products : float, optional
        Its products with A and A* per iteration, for a box that works on the entries of
        A (``np.asarray(A)``): then ``Trace.products = products * iterations``. Without
        it, the products are those the counted ``A`` saw, or None (not counted) when the
        box took the entries.

    The box's keywords ``max_iter``, ``callback``, ``tol``, ``rng`` (and ``sigma``) are
    filled in by the harness when it declares them; its other keyword-only parameters are
    its settings (case files and :func:`benchharness.solve` pass them by name).
    """
    try:
        objective = Objective(solves)
    except ValueError:
        raise InvalidParameter(f"bh.method(solves={solves!r}): expected 'lasso', 'bp' or "
                               "'bpdn'") from None
    if products is not None and (isinstance(products, bool) or not isinstance(
            products, (int, float)) or not math.isfinite(products) or products < 0):
        raise InvalidParameter(f"bh.method(products={products!r}): expected the products "
                               "with A and A* per iteration, a number >= 0")

    def decorate(box: Callable[..., Any]) -> MethodFunction:
        if not callable(box):
            raise InvalidParameter(f"bh.method decorates a function, got "
                                   f"{type(box).__name__}")
        try:
            inspect.signature(box).bind_partial(None, None, 0.0)
        except TypeError as exc:
            raise InvalidParameter(
                f"bh.method: {getattr(box, '__name__', box)!r} must take (A, y, tau) "
                f"positionally, then keyword-only max_iter, callback, settings: {exc}"
            ) from None
        params = inspect.signature(box).parameters
        takes_sigma = "sigma" in params or any(p.kind is p.VAR_KEYWORD
                                               for p in params.values())
        label = getattr(box, "__name__", box)
        if objective == Objective.BPDN and not takes_sigma:
            raise InvalidParameter(f"bh.method(solves='bpdn'): {label!r} must take the "
                                   "keyword sigma, the bound ||A x - y||_2 <= sigma it solves at")
        if objective != Objective.BPDN and "sigma" in params:
            raise InvalidParameter(f"bh.method(solves={objective.value!r}): {label!r} takes "
                                   "sigma, the BPDN bound, which only a box with "
                                   "solves='bpdn' is given")
        return MethodFunction(box, solves=objective, name=name, products=products)

    return decorate(fn) if fn is not None else decorate
