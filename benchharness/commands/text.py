"""Docstrings as a terminal shows them: ``--help`` and ``list`` print plain text."""

from __future__ import annotations

import re

__all__ = ["plain"]

#: reStructuredText markup of docstrings: a role (``:func:`x` ``) or backquotes around a name
_ROLE = re.compile(r":\w+:`~?([^`]+)`")
_QUOTED = re.compile(r"``([^`]+)``|`([^`]+)`")


def _role(m: re.Match[str]) -> str:
    name = m.group(1)
    if "~" in m.group(0):  # :func:`~a.b.c` reads as c
        name = name.rsplit(".", 1)[-1]
    return name.lstrip(".")


def plain(text: str) -> str:
    """A docstring's text as a terminal shows it: without reStructuredText markup."""
    text = _ROLE.sub(_role, text)
    return _QUOTED.sub(lambda m: m.group(1) or m.group(2), text)

