"""One solver call at one tau, measured like the built-ins: one :class:`Trace` per tau.

A user's :func:`benchharness.method` and the peers are not batched: each tau is one call
(:func:`run_each_tau` for the adapters that take the problem, :class:`.method.MethodFunction`
for functions of ``(A, y, tau)``), counted (``Trace.products``: what that call applied).
:class:`PeerColumn` is the record of one such call: the history and the first-reached
iterations use the same :class:`~.history.Recorder` as the built-ins, fed with what the
solver shows:

* libraries with a per-iteration callback (pyproximal) give every iterate, so
  ``first_reached`` is exact as for the built-ins;
* libraries without one (spgl1, scikit-learn, skglm) give only the returned iterate: the
  history has one row, and ``first_reached`` holds the eps that point reaches, at the
  iteration count the library reports (an upper bound of the first iteration that
  reached it).

The residuals and errors of the record are computed on the original problem, outside
the counter and outside ``seconds`` (the call's wall time less the recording's).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import InvalidParameter
from ..problem import Problem
from .batch import check_budget, check_taus
from .history import Recorder
from .products import counting
from .references import References
from .trace import Trace

__all__ = ["PeerResult", "PeerColumn", "run_each_tau", "check_budget", "check_sigma",
           "column_references"]


@dataclass
class PeerResult:
    """What one library call returned, in the harness's words."""

    x: np.ndarray
    iterations: int
    status: str  # "converged" (its own stopping rule was met) or "max_iter"
    message: str = ""
    info: dict[str, Any] = field(default_factory=dict)


def check_sigma(name: str, sigma: Any) -> float:
    """The BPDN bound of a run of method ``name``: a finite number >= 0, or one line."""
    if sigma is None:
        raise InvalidParameter(f"algorithm {name!r} solves bpdn: give sigma, the bound on "
                               "||A x - y||_2 (0 for basis pursuit)")
    if isinstance(sigma, bool) or not isinstance(sigma, (int, float, np.integer, np.floating)
                                                 ) or not (np.isfinite(sigma) and sigma >= 0):
        raise InvalidParameter(f"algorithm {name!r}: sigma must be a finite number >= 0, "
                               f"got {sigma!r}")
    return float(sigma)


class PeerColumn:
    """The record of one tau: iterates in (from a callback), a Trace out."""

    def __init__(self, problem: Problem, tau: float, references: References, *,
                 algorithm: str, objective: str, max_iter: int) -> None:
        self.problem = getattr(problem, "original", problem)  # uncounted: the record's products
        self.tau = float(tau)
        self.algorithm = algorithm
        self.y_norm = float(np.linalg.norm(self.problem.y))
        self.recorder = Recorder(references, 1, taus=np.asarray([self.tau]),
                                 objective=objective, y_norm=self.y_norm, max_iter=max_iter)
        self.last_iteration = 0
        self.last_x: np.ndarray | None = None
        self.last_finite = True  # whether the last iterate handed in was finite
        self.last_residual = 0.0  # ||y - A x|| of the last finite iterate
        self.recording_seconds = 0.0
        self._one = np.zeros(1, dtype=np.int64)

    def _residual_norm(self, x: np.ndarray) -> float:
        return float(np.linalg.norm(self.problem.y - self.problem.matvec(x)))

    def iterate(self, x: np.ndarray, residual_norm: float | None = None) -> None:
        """The next iterate (1, 2, ...), from a library's callback; ``residual_norm``
        ``||y - A x||`` when the caller has it (else one uncounted product here)."""
        start = time.perf_counter()
        x = np.array(x, dtype=self.problem.dtype, copy=True).reshape(-1)
        self.last_iteration += 1
        self.last_finite = bool(np.all(np.isfinite(x)))
        if self.last_finite:
            r_norm = self._residual_norm(x) if residual_norm is None else residual_norm
            self.recorder.observe(self.last_iteration, x[:, None], np.asarray([r_norm]),
                                  self._one, None)
            self.last_x = x
            self.last_residual = r_norm
        self.recording_seconds += time.perf_counter() - start

    def trace(self, result: PeerResult, *, seconds: float, products: int | None,
              info: Mapping[str, Any]) -> Trace:
        """The Trace of the returned iterate (the last history row)."""
        x = np.asarray(result.x, dtype=self.problem.dtype).reshape(-1)
        status, message, iterations = result.status, result.message, int(result.iterations)
        if not np.all(np.isfinite(x)):  # no NaN leaves a method: the last finite iterate
            finite = self.last_x if self.last_x is not None else np.zeros(self.problem.n,
                                                                           self.problem.dtype)
            iterations = self.last_iteration if self.last_x is not None else 0
            status, x = "diverged", finite
            message = (f"{self.algorithm} returned non-finite values; x is iterate "
                       f"{iterations}, the last finite one")
        r_norm = self._residual_norm(x)
        if iterations == self.last_iteration and self.last_x is not None:
            self.recorder.finish_at(iterations, x, r_norm, 0)
        else:  # the returned point at the count the library reports (0: its start)
            self.recorder.observe(iterations, x[:, None], np.asarray([r_norm]), self._one,
                                  np.ones(1, dtype=bool))
        tau_max = self.problem.tau_max
        return Trace(
            algorithm=self.algorithm, x=x, iterations=iterations, status=status,
            tau=self.tau, alpha=self.tau / tau_max if tau_max > 0 else float("nan"),
            history=self.recorder.history(0, iterations), seconds=float(seconds),
            message=message, first_reached=self.recorder.first_reached(0, iterations),
            info={**dict(info), **result.info},
            products=None if products is None else int(products),
        )


def column_references(refs: References, j: int) -> References:
    """The references of tau number ``j`` of a batch: its own x_lasso column (x_bpdn does
    not depend on tau: all of them)."""
    lasso = None if refs.x_lasso is None else refs.x_lasso[:, j:j + 1]
    return References(x_true=refs.x_true, x_bp=refs.x_bp, x_lasso=lasso, x_bpdn=refs.x_bpdn)


Solve = Callable[[Problem, float, PeerColumn], PeerResult]


def run_each_tau(problem: Problem, taus: Any, *, algorithm: str, objective: str,
                 max_iter: int, tol: float, references: References | Mapping[str, Any] | None,
                 solve: Solve, info: Mapping[str, Any] | None = None) -> list[Trace]:
    """Call ``solve(view, tau, column)`` once for each tau; one Trace each.

    ``view`` is the counted view of ``problem``; ``column`` records the iterates a
    callback hands it. A method that does not depend on tau (spgl1's basis pursuit)
    solves again at each tau, so that each trace's products are its own solve's.
    """
    taus = check_taus(taus)
    max_iter, _ = check_budget(max_iter, tol)
    refs = References.coerce(references, problem, taus.size)
    view, counter = counting(problem)
    traces: list[Trace] = []
    for j, tau in enumerate(taus):
        column = PeerColumn(problem, float(tau), column_references(refs, j), algorithm=algorithm,
                            objective=objective, max_iter=max_iter)
        before = counter.products
        start = time.perf_counter()
        result = solve(view, float(tau), column)
        seconds = time.perf_counter() - start - column.recording_seconds
        traces.append(column.trace(result, seconds=seconds, products=counter.products - before,
                                   info={**dict(info or {}), "batch_size": 1}))
    return traces
