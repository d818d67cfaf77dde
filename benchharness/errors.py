"""The exception hierarchy: every error the package raises on purpose is a ``BenchharnessError``.

The CLI turns any of these into one ``error: ...`` line and exit status 2; anything
else is a bug and keeps its traceback.
"""

from __future__ import annotations

__all__ = [
    "BenchharnessError",
    "InvalidProblem",
    "InvalidCase",
    "InvalidBaseline",
    "InvalidRun",
    "StaleRun",
    "UnknownAlgorithm",
    "UnknownFamily",
    "SolverError",
    "InvalidParameter",
    "UnsupportedProblem",
    "MethodUnavailable",
    "BasisPursuitWarning",
    "CaseWarning",
]


class BenchharnessError(Exception):
    """Base class of the errors raised on purpose by benchharness."""


class InvalidProblem(BenchharnessError, ValueError):
    """A problem's data cannot define a basis-pursuit instance (shapes, NaN, infeasible...)."""


class InvalidCase(BenchharnessError, ValueError):
    """A case file is malformed or names something that does not exist."""


class InvalidBaseline(BenchharnessError, ValueError):
    """A baseline or run folder cannot be compared (unreadable, wrong schema, other case)."""


class InvalidRun(BenchharnessError, ValueError):
    """A run folder is missing, unreadable or not a benchharness run."""


class StaleRun(InvalidRun):
    """A run folder made by an older case or version lacks what is asked of it (a column,
    a cell, a stored iterate); the message names what, and a fresh run has it."""


class UnknownAlgorithm(BenchharnessError, KeyError):
    """No algorithm is registered under that name."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class UnknownFamily(BenchharnessError, KeyError):
    """No instance family is registered under that name."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


class SolverError(BenchharnessError, RuntimeError):
    """A third-party solver failed in a way that is not a well-defined status."""


class InvalidParameter(BenchharnessError, ValueError):
    """A family or algorithm was given a parameter it does not have, or a bad value."""


class UnsupportedProblem(BenchharnessError, ValueError):
    """A method cannot take this kind of problem (a real-only library on complex data).

    The runner records the cell with the status ``unsupported`` and this message."""

    status = "unsupported"


class MethodUnavailable(BenchharnessError, ImportError):
    """A method's package is not installed; the message names the extra that installs it.

    The runner records the cell with the status ``unavailable`` and this message."""

    status = "unavailable"


class BasisPursuitWarning(UserWarning):
    """The data define no basis-pursuit solution as posed (y outside the range of A, or
    m >= n): a recorded fact, not an error. The BP truth is ``infeasible`` (or, for a
    tall A, the unique solution of A x = y), and the LASSO cells run as usual."""


class CaseWarning(UserWarning):
    """A case setting that is valid but meaningless (e.g. ISTA/FISTA at alpha >= 1, where
    the LASSO solution is 0): the cells run, the report marks them. The CLI shows these."""
