"""``list``: the instance families and their parameters (and the algorithms, once registered)."""

from __future__ import annotations

import argparse

from .. import instances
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
    return 0
