"""Subcommands, in the order ``--help`` lists them."""

from __future__ import annotations

from . import baseline as baseline_cmd
from . import compare as compare_cmd
from . import list_ as list_cmd

COMMANDS = (list_cmd, compare_cmd, baseline_cmd)
