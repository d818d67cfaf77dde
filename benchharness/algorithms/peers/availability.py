"""What a peer needs before it runs: its package installed, and data it can take.

A missing package is :class:`~benchharness.errors.MethodUnavailable` (cell status
``unavailable``), naming the extra that installs it; complex data given to a real-only
library is :class:`~benchharness.errors.UnsupportedProblem` (cell status
``unsupported``). Both are one line, raised before any work is done.
"""

from __future__ import annotations

import importlib
from types import ModuleType
from typing import Any

import numpy as np

from ...errors import MethodUnavailable, UnsupportedProblem
from ...problem import Problem

__all__ = ["PEERS_EXTRA", "require", "require_real", "require_real_data"]

#: The optional dependency group that installs every peer library.
PEERS_EXTRA = "peers"


def require(module: str, method: str) -> ModuleType:
    """Import ``module`` for ``method``, or raise :class:`MethodUnavailable`."""
    try:
        return importlib.import_module(module)
    except ImportError:
        raise MethodUnavailable(
            f"{method} needs the package {module.split('.')[0]!r}, which is not installed: "
            f"pip install 'benchharness[{PEERS_EXTRA}]'"
        ) from None


def require_real_data(dtype: Any, method: str) -> None:
    """Raise :class:`UnsupportedProblem` when the data's dtype is complex."""
    if np.iscomplexobj(np.empty(0, dtype)):
        raise UnsupportedProblem(f"{method} solves real problems only; this problem is complex")


def require_real(problem: Problem, method: str) -> None:
    """Raise :class:`UnsupportedProblem` when ``problem`` is complex."""
    if problem.is_complex:
        raise UnsupportedProblem(f"{method} solves real problems only; this problem is complex")
