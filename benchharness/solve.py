"""``solve``: run one method on one problem, at one alpha/tau or a batch of them, in one call."""

from __future__ import annotations

import dataclasses
import numbers
from collections.abc import Callable, Mapping, Sequence
from typing import Any, overload

import numpy as np

from . import algorithms
from .algorithms.batch import DEFAULT_MAX_ITER, DEFAULT_TOL
from .algorithms.references import References
from .algorithms.trace import Trace
from .errors import InvalidParameter
from .problem import Problem, check_problem
from .vocabulary import Objective

__all__ = ["solve", "check_problem"]


def _is_real(v: Any) -> bool:
    return isinstance(v, (numbers.Real, np.number)) and not isinstance(v, (bool, np.bool_))


def _as_values(name: str, value: Any) -> tuple[np.ndarray, bool]:
    """``value`` as a 1-D float array, and whether it was a scalar.

    Numbers only, as in a case file: ``"2"`` or ``True`` is refused, not converted.
    """
    scalar = np.ndim(value) == 0
    items = [value] if scalar else list(np.asarray(value, dtype=object).ravel())
    if not items:
        raise InvalidParameter(f"{name} must be a number or a non-empty 1-D sequence, "
                               "got an empty sequence")
    bad = next((v for v in items if not _is_real(v)), None)
    if bad is not None:
        raise InvalidParameter(f"{name} must be a number or a sequence of numbers, "
                               f"got {bad!r} ({type(bad).__name__})")
    try:
        arr = np.atleast_1d(np.asarray(value, dtype=float))
    except (TypeError, ValueError):
        raise InvalidParameter(f"{name} must be a number or a sequence of numbers, "
                               f"got {value!r}") from None
    if arr.ndim != 1 or arr.size == 0:
        raise InvalidParameter(f"{name} must be a number or a non-empty 1-D sequence, "
                               f"got shape {np.shape(value)}")
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise InvalidParameter(f"{name} must be positive and finite, got {arr.tolist()}")
    return arr, scalar


# A scalar alpha or tau gives one Trace, a sequence a list (so type checkers narrow).
@overload
def solve(problem: Problem, name: str | Callable[..., Any], *, alpha: float, tau: None = None,
          max_iter: int = ..., tol: float = ...,
          references: References | Mapping[str, Any] | None = ...,
          sigma: float | None = ..., **settings: Any) -> Trace: ...


@overload
def solve(problem: Problem, name: str | Callable[..., Any], *, alpha: None = None, tau: float,
          max_iter: int = ..., tol: float = ...,
          references: References | Mapping[str, Any] | None = ...,
          sigma: float | None = ..., **settings: Any) -> Trace: ...


@overload
def solve(problem: Problem, name: str | Callable[..., Any], *, alpha: Sequence[float] | np.ndarray,
          tau: None = None, max_iter: int = ..., tol: float = ...,
          references: References | Mapping[str, Any] | None = ...,
          sigma: float | None = ..., **settings: Any) -> list[Trace]: ...


@overload
def solve(problem: Problem, name: str | Callable[..., Any], *, alpha: None = None,
          tau: Sequence[float] | np.ndarray, max_iter: int = ..., tol: float = ...,
          references: References | Mapping[str, Any] | None = ...,
          sigma: float | None = ..., **settings: Any) -> list[Trace]: ...


def solve(
    problem: Problem,
    name: str | Callable[..., Any],
    *,
    alpha: float | Sequence[float] | np.ndarray | None = None,
    tau: float | Sequence[float] | np.ndarray | None = None,
    max_iter: int = DEFAULT_MAX_ITER,
    tol: float = DEFAULT_TOL,
    references: References | Mapping[str, Any] | None = None,
    rng: np.random.Generator | int | None = None,
    sigma: float | None = None,
    **settings: Any,
) -> Trace | list[Trace]:
    """Run method ``name`` on ``problem`` at ``alpha`` (or ``tau``); one batched call.

    Parameters
    ----------
    problem : Problem
    name : str or callable
        A built-in method (``gelma``, ``ista``, ``fista``), an installed entry point, a
        ``"module:function"`` reference, or the function itself: a
        :func:`benchharness.method` or one of the common signature (see
        :func:`benchharness.algorithms.get`).
    alpha, tau : float or sequence of floats
        Exactly one of them. ``tau = alpha * ||A^* y||_inf``. A scalar returns one
        Trace; a sequence runs all values as one batch and returns a list. A method that
        solves BPDN, where tau does not enter, may leave both out (alpha = 1).
    max_iter : int
        Iterations at most.
    tol : float
        Practical stop on the relative change of the iterate; ``tol = 0`` turns it off.
    references : References or dict, optional
        ``x_true`` (default: the problem's), ``x_bp``, ``x_lasso`` (one column per value),
        ``x_bpdn`` (one solution, or ``{sigma: solution}``) to measure the iterates against.
    rng : numpy.random.Generator or int, optional
        For a method that takes ``rng`` (as the runner passes it): a generator, or a seed
        for one; default ``numpy.random.default_rng(0)``. Methods without it ignore it.
    sigma : float, optional
        For a method that solves BPDN (and only for one): the absolute bound
        ``||A x - y||_2 <= sigma`` it solves at.
    **settings
        The method's own settings (GeLMA: ``dt``, ``scale``; ISTA/FISTA: ``step``).

    Returns
    -------
    Trace or list of Trace
        With ``alpha`` given, each Trace's ``alpha`` is exactly the value asked for.
        ``Trace.products`` counts the products with A and A* of each tau
        (:mod:`benchharness.algorithms.products`).
    """
    check_problem(problem)
    spec = algorithms.get(name)
    if alpha is None and tau is None and spec.solves == Objective.BPDN:
        alpha = 1.0  # tau does not enter BPDN
    if (alpha is None) == (tau is None):
        raise InvalidParameter("give exactly one of alpha and tau")
    spec.check_settings(settings)
    if alpha is not None:
        alphas, scalar = _as_values("alpha", alpha)
        taus = problem.tau(alphas)
    else:
        taus, scalar = _as_values("tau", tau)
        alphas = None
    if rng is not None and not isinstance(rng, np.random.Generator):
        if isinstance(rng, bool) or not isinstance(rng, (int, np.integer)) or rng < 0:
            raise InvalidParameter(f"rng must be a numpy Generator or a seed >= 0, got {rng!r}")
        rng = np.random.default_rng(int(rng))
    traces = spec.run(problem, taus, max_iter=max_iter, tol=tol, references=references,
                      rng=rng, sigma=sigma, **settings)
    if alphas is not None:
        traces = [dataclasses.replace(t, alpha=float(a)) for t, a in zip(traces, alphas,
                                                                         strict=True)]
    return traces[0] if scalar else traces
