"""Paper-specific reproductions: figures and claim tables built from a finished run folder.

One module per paper, each with ``write(run_dir) -> list[Path]``:

- :mod:`benchharness.reproduce.moscoso2012` — the seed paper's section 3 (array imaging
  with GeLMA; ``cases/moscoso2012.toml``, ``docs/moscoso2012.md``).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from pathlib import Path

__all__ = ["moscoso2012", "REPRODUCTIONS", "for_case"]

#: case name -> the module whose ``write(run_dir)`` reproduces that paper from its run.
REPRODUCTIONS: dict[str, str] = {"moscoso2012": "benchharness.reproduce.moscoso2012"}


def for_case(case_name: str) -> Callable[[Path], list[Path]] | None:
    """The reproduction writer of a case (``run`` calls it after the report), or None."""
    module = REPRODUCTIONS.get(case_name)
    return None if module is None else importlib.import_module(module).write


def __getattr__(name: str):  # lazy: importing the package does not import matplotlib/pandas
    if name == "moscoso2012":  # not `from . import`: that asks this very __getattr__ first
        return importlib.import_module(REPRODUCTIONS[name])
    raise AttributeError(name)
