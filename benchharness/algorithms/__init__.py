"""The methods under test: GeLMA, ISTA and FISTA, batched over tau, and the registry.

>>> from benchharness import algorithms
>>> algorithms.available()[:3]
['gelma', 'ista', 'fista']
>>> spec = algorithms.get("fista")          # AlgorithmSpec(name, function, solves, summary)
>>> traces = spec.run(problem, taus, max_iter=500, tol=1e-10)   # one Trace per tau, counted

``docs/algorithms.md`` documents the step rules and how to plug in a method of one's own.
"""

from __future__ import annotations

from .batch import DEFAULT_MAX_ITER, DEFAULT_TOL, LiveState, TauBatch, gradient_step
from .fista import fista
from .fused import threshold_step
from .gelma import gelma
from .ista import ista
from .measured import MeasuredMatrix
from .method import MethodFunction, Result, ToleranceWarning, method
from .products import ProductCounter, counting
from .prox import soft_threshold, soft_threshold_positive
from .references import References
from .registry import AlgorithmSpec, available, get
from .steps import StepSizeWarning, lipschitz
from .trace import HISTORY_COLUMNS, Trace

#: What the README and docs/algorithms.md name; everything else is imported from the
#: module it belongs to (``algorithms.registry.REGISTRY``, ``algorithms.steps.GELMA_DT``).
__all__ = [
    "AlgorithmSpec",
    "get",
    "available",
    "gelma",
    "ista",
    "fista",
    "Trace",
    "HISTORY_COLUMNS",
    "References",
    "TauBatch",
    "LiveState",
    "gradient_step",
    "threshold_step",
    "soft_threshold",
    "soft_threshold_positive",
    "lipschitz",
    "StepSizeWarning",
    "DEFAULT_MAX_ITER",
    "DEFAULT_TOL",
    "ProductCounter",
    "counting",
    "method",
    "Result",
    "MethodFunction",
    "MeasuredMatrix",
    "ToleranceWarning",
]
