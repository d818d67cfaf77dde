"""benchharness: cross-validate sparse-recovery solvers against certified exact solutions."""

from __future__ import annotations

from . import algorithms, errors, instances, truth
from .algorithms.method import Result, method
from .problem import Problem
from .solve import solve
from .store import load, load_history

__version__ = "0.1.0"

__all__ = [
    "Problem",
    "Result",
    "algorithms",
    "errors",
    "instances",
    "load",
    "load_history",
    "method",
    "solve",
    "truth",
    "__version__",
]
