"""The algorithm registry: built-in methods in a stated order, plus plugins.

A method is a plain function with the common signature

    fn(problem, taus, *, max_iter, tol, references=None, **settings) -> list[Trace]

(taus a 1-D array of k absolute tau values run as one batch, one Trace per tau, in
order; ``max_iter`` the iterations per column at most; ``tol`` the practical stop on
``||x_k - x_{k-1}|| / ||x_k||``, 0 for none; ``references`` a :class:`.References` or a
dict of ``x_true`` (default: the problem's), ``x_bp``, ``x_lasso`` (one column per tau),
``x_bpdn`` (one per sigma) to measure the iterates against). A method that solves BPDN
also takes the keyword ``sigma``, the absolute bound ``||A x - y||_2 <= sigma`` of the
run (one sigma a run; 0 is basis pursuit). :func:`get` resolves a name in this order:

1. a built-in name (:data:`REGISTRY`): ``gelma``, ``ista``, ``fista``, the baselines
   ``linearized_bregman`` and ``admm_bp``, and the peer adapters of ``docs/peers.md``
   (``spgl1_bp``, ..., ``pyproximal_admm``; their libraries are the extra ``peers``);
2. an entry point of the group ``benchharness.algorithms`` (an installed package
   declares ``[project.entry-points."benchharness.algorithms"] mymethod =
   "mypkg.module:function"``); built-in names cannot be overridden;
3. a ``"module:function"`` reference, imported as is (the module must be importable:
   installed, or on ``sys.path``).

A plugin says which problem it solves with a ``solves`` attribute on the function,
``"bp"``, ``"lasso"`` or ``"bpdn"``; without one it is taken to solve ``"lasso"``
(methods that take a regularization weight usually do). That decides which exact truth
the harness measures it against (``x_bp``, ``x_lasso(tau)``, ``x_bpdn(sigma)``) and, for
``"bpdn"``, that it is given ``sigma``. Its summary is the first line of its docstring.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from importlib.metadata import entry_points
from typing import Any

import numpy as np
import pandas as pd

from ..errors import InvalidParameter, SolverError, UnknownAlgorithm
from ..problem import Problem
from ..vocabulary import Objective
from .admm_bp import admm_bp
from .fista import fista
from .gelma import gelma
from .ista import ista
from .linearized_bregman import linearized_bregman
from .method import MethodFunction
from .peers.celer_lasso import celer_lasso
from .peers.pyproximal_admm import pyproximal_admm
from .peers.pyproximal_fista import pyproximal_fista
from .peers.skglm_lasso import skglm_lasso
from .peers.sklearn_lars import sklearn_lars
from .peers.sklearn_lasso import sklearn_lasso
from .peers.spgl1_bp import spgl1_bp
from .peers.spgl1_bpdn import spgl1_bpdn
from .peers.spgl1_lasso import spgl1_lasso
from .per_tau import check_sigma
from .products import counting
from .references import References
from .trace import HISTORY_COLUMNS, TRACE_STATUSES, Trace

__all__ = [
    "AlgorithmSpec",
    "REGISTRY",
    "ENTRY_POINT_GROUP",
    "PLUGIN_DEFAULT_SOLVES",
    "COMMON_KEYWORDS",
    "SOLVES",
    "get",
    "available",
]

#: The entry-point group through which installed packages register methods.
ENTRY_POINT_GROUP = "benchharness.algorithms"

#: What a method can solve: basis pursuit, the LASSO at its tau, or BPDN at its sigma.
SOLVES: tuple[str, ...] = tuple(Objective)

#: ``solves`` of a plugin function without a ``solves`` attribute.
PLUGIN_DEFAULT_SOLVES = Objective.LASSO

#: Keyword arguments every method takes (``rng``: optional, a ``numpy.random.Generator``
#: the runner passes to methods that accept one; ``sigma``: the BPDN bound, passed to the
#: methods that solve BPDN and only to them); the other keyword-only ones are settings.
COMMON_KEYWORDS = ("max_iter", "tol", "references", "rng", "sigma")


@dataclass(frozen=True)
class AlgorithmSpec:
    """A registered method: its name, function, the problem it solves and a one-line summary."""

    name: str
    function: Callable[..., Any]
    solves: str
    summary: str

    @property
    def settings(self) -> dict[str, Any]:
        """The method's own keyword settings and their defaults (``dt``, ``step``, ...)."""
        sig = inspect.signature(self.function)
        return {
            k: p.default
            for k, p in sig.parameters.items()
            if p.kind is p.KEYWORD_ONLY and k not in COMMON_KEYWORDS
            and p.default is not p.empty
        }

    @property
    def takes_rng(self) -> bool:
        """Whether the function accepts ``rng`` (then every caller passes one)."""
        try:
            return "rng" in inspect.signature(self.function).parameters
        except (TypeError, ValueError):
            return False

    def run(self, problem: Problem, taus: np.ndarray, *, max_iter: int, tol: float,
            references: References | Mapping[str, Any] | None = None,
            rng: np.random.Generator | None = None, sigma: float | None = None,
            **settings: Any) -> list[Trace]:
        """Call the method the way the runner and :func:`benchharness.solve` both do.

        ``sigma`` (absolute) is required by a method that solves BPDN and refused by the
        others (:class:`InvalidParameter`): a bound they would ignore is a mistake.

        The method gets a counted view of ``problem`` (:func:`.products.counting`). Each
        trace keeps the products it carries (the batch's per-column ledger, a
        :func:`benchharness.method`'s per-tau count, or None: not counted) when they
        account for at least what the view saw; products the view saw that the traces
        do not carry (a plugin that builds its traces by hand) are shared equally by the
        traces, the first ones taking the remainder. A function taking ``rng`` gets ``rng``, or
        ``numpy.random.default_rng(0)`` when none is given. A return value that is not
        one complete Trace per tau is a :class:`SolverError` naming the method.
        """
        kwargs = dict(settings)
        if self.solves == Objective.BPDN:
            kwargs["sigma"] = check_sigma(self.name, sigma)
        elif sigma is not None:
            raise InvalidParameter(f"algorithm {self.name!r} solves {self.solves}, not bpdn: "
                                   f"it takes no sigma (got sigma = {sigma!r})")
        view, counter = counting(problem)
        if self.takes_rng:
            kwargs["rng"] = rng if rng is not None else np.random.default_rng(0)
        traces = self.function(view, taus, max_iter=max_iter, tol=tol, references=references,
                               **kwargs)
        k = int(np.size(taus))
        if not isinstance(traces, (list, tuple)) or len(traces) != k or not all(
            isinstance(t, Trace) for t in traces
        ):
            got = (f"{type(traces).__name__} of length {len(traces)}"
                   if isinstance(traces, (list, tuple)) else type(traces).__name__)
            raise SolverError(f"algorithm {self.name!r} must return a list of {k} Trace "
                              f"(one per tau), got {got}")
        for j, t in enumerate(traces):
            _check_trace(self.name, j, t, problem.n)
        carried = sum(int(t.products) for t in traces if t.products is not None)
        total = counter.products
        if carried >= total:
            return list(traces)
        each, rest = divmod(total - carried, k)
        return [dataclasses.replace(t, products=(t.products or 0) + each + (1 if j < rest else 0))
                for j, t in enumerate(traces)]

    def check_settings(self, settings: dict[str, Any]) -> None:
        """Raise :class:`InvalidParameter` for a setting the method does not take."""
        sig = inspect.signature(self.function)
        if any(p.kind is p.VAR_KEYWORD for p in sig.parameters.values()):
            return
        named = {k for k, p in sig.parameters.items()
                 if p.kind is p.KEYWORD_ONLY and k not in COMMON_KEYWORDS}
        unknown = sorted(set(settings) - named)
        if unknown:
            raise InvalidParameter(
                f"algorithm {self.name!r} has no setting {', '.join(map(repr, unknown))}; "
                f"its settings: {', '.join(k for k in sig.parameters if k in named) or '(none)'}"
            )


def _check_trace(name: str, j: int, t: Trace, n: int) -> None:
    """One line naming the method for a trace the metrics could not read."""
    where = f"algorithm {name!r}, trace {j}"
    x = np.asarray(t.x)
    if x.shape != (n,):
        raise SolverError(f"{where}: x has shape {x.shape}; expected ({n},)")
    if not isinstance(t.history, pd.DataFrame) or "iteration" not in t.history.columns:
        raise SolverError(f"{where}: the Trace has no history (a DataFrame with the columns "
                          f"{', '.join(HISTORY_COLUMNS)}, one row per recorded iteration); "
                          "build traces with TauBatch, or write the solver with bh.method")
    missing = [c for c in HISTORY_COLUMNS if c not in t.history.columns]
    if missing:
        raise SolverError(f"{where}: the Trace's history lacks {', '.join(missing)}")
    if t.status not in TRACE_STATUSES:
        raise SolverError(f"{where}: status {t.status!r} is not one of "
                          f"{', '.join(TRACE_STATUSES)}")


def _summary(fn: Callable[..., Any]) -> str:
    doc = inspect.getdoc(fn) or ""
    return doc.strip().splitlines()[0] if doc.strip() else ""


def _builtin(name: str, fn: Callable[..., Any], summary: str) -> AlgorithmSpec:
    """A built-in's entry: what it solves is the function's own ``solves`` (said once)."""
    return AlgorithmSpec(name, fn, Objective(fn.solves), summary)  # type: ignore[attr-defined]


#: Built-in methods, in the order ``available()`` and ``list`` show them.
REGISTRY: dict[str, AlgorithmSpec] = {
    spec.name: spec
    for spec in (
        _builtin("gelma", gelma,
                 "GeLMA, exact basis pursuit for every tau (Moscoso et al., eq. fd2bis2)"),
        _builtin("ista", ista, "ISTA, proximal gradient for the LASSO, step 1/L"),
        _builtin("fista", fista,
                 "FISTA, accelerated proximal gradient for the LASSO (Beck-Teboulle)"),
        _builtin("linearized_bregman", linearized_bregman,
                 "Linearized Bregman for basis pursuit (Yin, Osher, Goldfarb, Darbon)"),
        _builtin("admm_bp", admm_bp,
                 "ADMM on the dual of basis pursuit, as in YALL1 (Yang-Zhang)"),
        # peers (optional extra "peers"; docs/peers.md)
        _builtin("spgl1_bp", spgl1_bp, "spgl1 spg_bp, SPG basis pursuit (peer)"),
        _builtin("spgl1_lasso", spgl1_lasso,
                 "spgl1 spg_lasso at the radius solving LASSO(tau) (peer)"),
        _builtin("spgl1_bpdn", spgl1_bpdn,
                 "spgl1 spg_bpdn, SPG basis pursuit denoising at sigma (peer)"),
        _builtin("sklearn_lasso", sklearn_lasso,
                 "scikit-learn Lasso, coordinate descent, alpha = tau/m (peer)"),
        _builtin("sklearn_lars", sklearn_lars,
                 "scikit-learn LassoLars, homotopy, alpha = tau/m (peer)"),
        _builtin("skglm_lasso", skglm_lasso,
                 "skglm Lasso, working-set coordinate descent, alpha = tau/m (peer)"),
        _builtin("celer_lasso", celer_lasso,
                 "celer Lasso, working sets with dual extrapolation, alpha = tau/m (peer)"),
        _builtin("pyproximal_fista", pyproximal_fista,
                 "pyproximal ProximalGradient with FISTA acceleration (peer)"),
        _builtin("pyproximal_admm", pyproximal_admm,
                 "pyproximal LinearizedADMM for basis pursuit (peer)"),
    )
}


def _check_signature(ref: str, fn: Any, solves: str) -> None:
    if not callable(fn):
        raise UnknownAlgorithm(f"algorithm {ref!r} is not a function (got {type(fn).__name__})")
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):
        return
    bpdn = solves == Objective.BPDN
    try:
        sig.bind(None, None, max_iter=1, tol=0.0, references=None,
                 **({"sigma": 0.0} if bpdn else {}))
    except TypeError as exc:
        raise UnknownAlgorithm(
            f"algorithm {ref!r} does not have the common signature fn(problem, taus, *, "
            f"max_iter, tol, references=None, {'sigma, ' if bpdn else ''}**settings): {exc}; "
            f"a function of (A, y, tau) is made a method with @bh.method(solves=...)"
        ) from None


def _spec_of(name: str, fn: Any) -> AlgorithmSpec:
    solves = getattr(fn, "solves", PLUGIN_DEFAULT_SOLVES)
    if solves not in SOLVES:
        raise UnknownAlgorithm(
            f"algorithm {name!r} declares solves={solves!r}; it must be one of "
            f"{', '.join(map(repr, SOLVES))}"
        )
    if not isinstance(fn, MethodFunction):  # bh.method checked its box when it made it
        _check_signature(name, fn, solves)
    return AlgorithmSpec(name, fn, Objective(solves), _summary(fn))


def _entry_points() -> dict[str, Any]:
    return {ep.name: ep for ep in entry_points(group=ENTRY_POINT_GROUP)}


def _load_reference(ref: str) -> Any:
    module_name, _, attr = ref.partition(":")
    if not module_name or not attr:
        raise UnknownAlgorithm(f"algorithm reference {ref!r} must be 'module:function'")
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise UnknownAlgorithm(
            f"cannot import module {module_name!r} of algorithm {ref!r}: {exc}; "
            "install it or put its folder on PYTHONPATH"
        ) from exc
    obj: Any = module
    for part in attr.split("."):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            raise UnknownAlgorithm(
                f"module {module_name!r} has no {attr!r} (algorithm {ref!r})"
            ) from None
    return obj


def get(name: str | Callable[..., Any]) -> AlgorithmSpec:
    """The :class:`AlgorithmSpec` for a built-in name, an entry point, a ``module:function``
    or a function itself (a :func:`benchharness.method`, or one of the common signature).

    Raises :class:`UnknownAlgorithm` (saying what is available) when nothing matches
    or a plugin cannot be loaded.
    """
    if callable(name) and not isinstance(name, str):
        fn = name
        return _spec_of(str(getattr(fn, "name", None) or getattr(fn, "__name__", repr(fn))), fn)
    if not isinstance(name, str) or not name:
        raise UnknownAlgorithm(f"an algorithm must be a name or a function, got {name!r}")
    if name in REGISTRY:
        return REGISTRY[name]
    eps = _entry_points()
    if name in eps:
        try:
            fn = eps[name].load()
        except Exception as exc:
            raise UnknownAlgorithm(
                f"cannot load algorithm {name!r} from entry point {eps[name].value!r}: {exc}"
            ) from exc
        return _spec_of(name, fn)
    if ":" in name:
        return _spec_of(name, _load_reference(name))
    raise UnknownAlgorithm(
        f"unknown algorithm {name!r}; available: {', '.join(available())}; a plugin is "
        f"named 'module:function' or installed under the entry-point group "
        f"{ENTRY_POINT_GROUP!r}"
    )


def available() -> list[str]:
    """Built-in names in registry order, then installed entry points (sorted)."""
    plugins = sorted(set(_entry_points()) - set(REGISTRY))
    return [*REGISTRY, *plugins]
