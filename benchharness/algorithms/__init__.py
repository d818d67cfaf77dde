"""The methods under test: GeLMA, ISTA and FISTA, batched over tau, and the registry.

>>> from benchharness import algorithms
>>> algorithms.available()
['gelma', 'ista', 'fista']
>>> spec = algorithms.get("fista")          # AlgorithmSpec(name, function, solves, summary)
>>> traces = spec.function(problem, taus, max_iter=500, tol=1e-10)   # one Trace per tau

``docs/algorithms.md`` documents the step rules and how to plug in a method of one's own.
"""

from __future__ import annotations

from .batch import DEFAULT_MAX_ITER, DEFAULT_TOL, DIVERGENCE_RESIDUAL, TauBatch, check_taus
from .fista import fista
from .gelma import gelma
from .ista import ista
from .prox import soft_threshold
from .recording import LOG_POINTS_PER_DECADE, RECORD_ALL_UNTIL, record_schedule
from .references import REFERENCE_NAMES, References
from .registry import (
    ENTRY_POINT_GROUP,
    PLUGIN_DEFAULT_SOLVES,
    REGISTRY,
    SOLVES,
    AlgorithmSpec,
    available,
    get,
)
from .steps import GELMA_DT, GELMA_MARGIN, GelmaStep, StepSizeWarning, gelma_step, lipschitz
from .trace import HISTORY_COLUMNS, TRACE_STATUSES, Trace

__all__ = [
    "AlgorithmSpec",
    "REGISTRY",
    "SOLVES",
    "ENTRY_POINT_GROUP",
    "PLUGIN_DEFAULT_SOLVES",
    "get",
    "available",
    "gelma",
    "ista",
    "fista",
    "soft_threshold",
    "References",
    "REFERENCE_NAMES",
    "Trace",
    "TRACE_STATUSES",
    "HISTORY_COLUMNS",
    "TauBatch",
    "check_taus",
    "DEFAULT_MAX_ITER",
    "DEFAULT_TOL",
    "DIVERGENCE_RESIDUAL",
    "RECORD_ALL_UNTIL",
    "LOG_POINTS_PER_DECADE",
    "record_schedule",
    "GelmaStep",
    "gelma_step",
    "lipschitz",
    "GELMA_DT",
    "GELMA_MARGIN",
    "StepSizeWarning",
]
