"""Case files: the TOML schema of a sweep, its validation, and its expansion into cells.

A case names instance families and their parameters, noise levels ``beta``, seeds,
algorithms with their ``alpha`` grids, and the run settings (``docs/cases.md`` has the
format with a commented example). :func:`load_case` reads and validates a file;
every problem is an :class:`InvalidCase` whose message names the file, the key and
what is wrong. :meth:`Case.cells` expands the grid

    instance x beta x seed x algorithm x alpha

into :class:`Cell` objects, each with a stable id (:attr:`Cell.cell_id`, a hash of its
inputs, independent of the case and of the order of the grid) and a
``numpy.random.SeedSequence`` derived from that id.

One job per module: :mod:`.schema` is the TOML schema and its messages,
:mod:`.cells` the validated case and its grid, :mod:`.build` turns the one into the
other, :mod:`.files` finds and reads case files.
"""

from __future__ import annotations

from .build import parse_case
from .cells import (
    DEFAULT_POINT,
    AlgorithmGrid,
    Case,
    Cell,
    InstanceGroup,
    InstanceSpec,
    ProblemKey,
    TruthTable,
    is_path_param,
    problem_key,
    settings_label,
)
from .files import CASES_DIR, find_case, load_case, source_checkout

__all__ = [
    "Case",
    "Cell",
    "InstanceSpec",
    "InstanceGroup",
    "AlgorithmGrid",
    "TruthTable",
    "load_case",
    "parse_case",
    "find_case",
    "source_checkout",
    "CASES_DIR",
    "DEFAULT_POINT",
    "is_path_param",
    "problem_key",
    "ProblemKey",
    "settings_label",
]
