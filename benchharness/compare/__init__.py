"""Baseline vs run: the regression gate behind ``python -m benchharness compare``.

A *baseline* is a compact CSV of the columns the gate reads (``BASELINE_COLUMNS``,
written by ``write_baseline``) or a whole run folder. Cells are matched by ``cell_id``,
and where an id changed by ``schema.KEY_COLUMNS``. Each matched cell is judged by
``Thresholds``; every judgement that differs from the baseline becomes a ``Finding``
(data, not text: :mod:`.render` renders them as Markdown and JUnit XML).

A matched cell regresses when

* ``err_own`` exceeds ``max(err_factor * baseline, err_floor)`` (or became NaN),
* an ``iters_own_<eps>`` exceeds ``baseline * (1 + iter_share) + iter_slack``,
* an ``eps`` the baseline reached is no longer reached,
* ``status`` was ``converged`` and is not, or ``truth_status`` was ``certified`` and is not,
* only with ``gate_time``: ``seconds_algorithm`` exceeds ``gate_time * max(baseline,
  time_floor)``.

The mirror images are improvements. A baseline cell absent from the run regresses;
a run cell absent from the baseline is new, and fails only under ``strict`` (the
command's default when baseline and run were made from the same case file).

A baseline file ends in a trailer line, ``# benchharness baseline: rows=N sha256=H
case_sha256=C``: its row count, the SHA-256 of every byte before the trailer, and that
of the case text it was made from. ``read_baseline`` verifies it, so a truncated or
edited file is refused (exit 2) instead of being compared on what is left of it; a row
with an empty key field is refused the same way. Read one with pandas as
``pd.read_csv(path, comment="#")``.

The package: :mod:`.thresholds` (when a difference is a regression), :mod:`.baseline`
(the two sides read, and baselines written), :mod:`.gate` (the judgement) and
:mod:`.render` (Markdown, JUnit XML, the CI step summary).
"""

from __future__ import annotations

from .baseline import BASELINE_COLUMNS, read_baseline, read_run, write_baseline
from .gate import Comparison, compare
from .render import reason, to_markdown, write_junit
from .thresholds import Thresholds, thresholds_from_case

#: What the docs name; the rest is in the submodules.
__all__ = [
    "BASELINE_COLUMNS",
    "Thresholds",
    "thresholds_from_case",
    "read_baseline",
    "read_run",
    "write_baseline",
    "compare",
    "Comparison",
    "reason",
    "to_markdown",
    "write_junit",
]
