"""``list``: the instance families and their parameters, the algorithms, the shipped cases."""

from __future__ import annotations

import argparse
import textwrap
import tomllib
from pathlib import Path

from .. import instances
from ..case import CASES_DIR, source_checkout
from .text import plain


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("list", help="show instance families and their parameters")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    print("instance families (python -m benchharness list):")
    for name in instances.available():
        fam = instances.get(name)
        print(f"\n  {name}: {plain(fam.summary)}")
        for key, default in fam.params.items():
            print(f"      {key} = {default!r}")
    try:
        from .. import algorithms
    except ImportError:
        return 0
    print("\nalgorithms:")
    for name in algorithms.available():
        spec = algorithms.get(name)
        print(f"  {name}: solves {spec.solves}  ({plain(spec.summary)})")
    _print_cases()
    return 0


def _print_cases() -> None:
    """The case files ``run NAME`` finds (./cases, then the source checkout's), each with
    the start of its description."""
    found: dict[str, Path] = {}
    for folder in (Path(CASES_DIR), source_checkout() / CASES_DIR):
        for path in sorted(folder.glob("*.toml")) if folder.is_dir() else []:
            found.setdefault(path.stem, path)
    if not found:
        return
    print("\ncases (python -m benchharness run NAME):")
    for name, path in found.items():
        try:
            text = str(tomllib.loads(path.read_text(encoding="utf-8")).get("description", ""))
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
            text = "(unreadable)"
        print(f"  {name}: {textwrap.shorten(text, 96, placeholder=' ...')}")
