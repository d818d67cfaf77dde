"""Subcommands, in the order ``--help`` lists them."""

from __future__ import annotations

from . import list_ as list_cmd

COMMANDS = (list_cmd,)
