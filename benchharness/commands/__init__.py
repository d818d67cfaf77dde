"""Subcommands, in the order ``--help`` lists them."""

from __future__ import annotations

from . import baseline as baseline_cmd
from . import compare as compare_cmd
from . import list_ as list_cmd
from . import report as report_cmd
from . import run as run_cmd

COMMANDS = (run_cmd, list_cmd, report_cmd, compare_cmd, baseline_cmd)

