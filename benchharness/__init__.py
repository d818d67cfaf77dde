"""benchharness: cross-validate sparse-recovery solvers against certified exact solutions."""

from __future__ import annotations

from . import errors, instances, truth
from .problem import Problem
from .store import load, load_history

__version__ = "0.1.0"

__all__ = [
    "Problem",
    "errors",
    "instances",
    "load",
    "load_history",
    "truth",
    "__version__",
]
