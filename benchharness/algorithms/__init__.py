"""The methods under test: GeLMA, ISTA and FISTA, batched over tau, and the registry.

>>> from benchharness import algorithms
>>> algorithms.available()[:3]
['gelma', 'ista', 'fista']
>>> spec = algorithms.get("fista")          # AlgorithmSpec(name, function, solves, summary)
>>> traces = spec.run(problem, taus, max_iter=500, tol=1e-10)   # one Trace per tau, counted

``docs/algorithms.md`` documents the step rules and how to plug in a method of one's own.
"""

from __future__ import annotations

from .batch import (  # noqa: F401  (importable, not advertised: see __all__)
    DEFAULT_MAX_ITER,
    DEFAULT_TOL,
    DIVERGENCE_RESIDUAL,
    LiveState,
    TauBatch,
    check_taus,
    gradient_step,
)
from .fista import fista
from .fused import threshold_step
from .gelma import gelma
from .history import LOG_POINTS_PER_DECADE, RECORD_ALL_UNTIL, record_schedule  # noqa: F401
from .ista import ista
from .measured import MeasuredMatrix
from .method import MethodFunction, Result, ToleranceWarning, method
from .products import ProductCounter, counting
from .prox import soft_threshold, soft_threshold_positive
from .references import REFERENCE_NAMES, References  # noqa: F401
from .registry import (  # noqa: F401
    ENTRY_POINT_GROUP,
    PLUGIN_DEFAULT_SOLVES,
    REGISTRY,
    SOLVES,
    AlgorithmSpec,
    available,
    get,
)
from .steps import (  # noqa: F401
    GELMA_DT,
    GELMA_MARGIN,
    GelmaStep,
    StepSizeWarning,
    gelma_step,
    lipschitz,
)
from .trace import HISTORY_COLUMNS, TRACE_STATUSES, Trace  # noqa: F401

#: What the README and docs/algorithms.md name. The other names above stay importable
#: for code written against earlier versions; their modules are where they belong.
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
