"""Paper-specific reproductions: figures and claim tables built from a finished run folder.

One module per paper, each with ``write(run_dir) -> list[Path]``:

- :mod:`benchharness.reproduce.moscoso2012` — the seed paper's section 3 (array imaging
  with GeLMA; ``cases/moscoso2012.toml``, ``docs/moscoso2012.md``).
"""

from __future__ import annotations

__all__ = ["moscoso2012"]


def __getattr__(name: str):  # lazy: importing the package does not import matplotlib/pandas
    if name == "moscoso2012":
        from . import moscoso2012

        return moscoso2012
    raise AttributeError(name)
