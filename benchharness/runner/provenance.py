"""Provenance: what a run's manifest says about where it ran -- package and solver
versions, the git commit, the machine and its BLAS -- and the manifest itself."""

from __future__ import annotations

import os
import platform
import subprocess
from collections.abc import Iterable, Mapping
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from ..case import Case
from ..store import RunFolder
from ..vocabulary import RunStatus
from .executors import cpu_count

__all__ = ["manifest_of", "now"]

_PACKAGES = ("benchharness", "numpy", "scipy", "pandas", "pyarrow", "pydantic", "threadpoolctl",
             "dask", "distributed")
#: The truths' solvers (HiGHS comes with scipy, whose version is among the packages).
_SOLVERS = ("cvxpy", "clarabel", "osqp")


def _versions(names: Iterable[str]) -> dict[str, str | None]:
    from importlib.metadata import PackageNotFoundError, version

    out: dict[str, str | None] = {}
    for name in names:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = None
    return out


def _git(*args: str) -> str | None:
    root = Path(__file__).resolve().parents[2]  # the checkout benchharness came from
    try:
        done = subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True,
                              timeout=10, check=False)
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip() if done.returncode == 0 else None


def _machine() -> dict[str, Any]:
    from threadpoolctl import threadpool_info

    blas = [{k: lib.get(k) for k in ("user_api", "internal_api", "version", "num_threads",
                                     "threading_layer", "architecture")}
            for lib in threadpool_info()]
    return {
        "hostname": platform.node(),
        "platform": platform.platform(),
        "processor": platform.machine(),
        "python": platform.python_version(),
        "cpu_count": os.cpu_count(),
        "usable_cpus": cpu_count(),
        "blas": blas,
    }


def now() -> str:
    """The time now, UTC, to the second, as the manifest records times."""
    return datetime.now(UTC).isoformat(timespec="seconds")


def _provenance() -> dict[str, Any]:
    commit = _git("rev-parse", "HEAD")
    dirty = _git("status", "--porcelain") if commit else None
    return {
        "packages": _versions(_PACKAGES),
        "solvers": _versions(_SOLVERS),
        "git": {"commit": commit, "dirty": bool(dirty)} if commit else None,
        "machine": _machine(),
    }


def manifest_of(case: Case, folder: RunFolder, options: Mapping[str, Any], *, truth_cache: str,
                cells: int, resume: bool) -> dict[str, Any]:
    """The manifest of a starting (or resuming) run; ``status``, times and counts follow.

    ``options`` are the run options as they describe themselves; ``truth_cache`` is the
    folder the truths are cached in.
    """
    previous = folder.read_manifest() if resume and folder.exists() else {}
    manifest: dict[str, Any] = {
        **previous,
        "format": 1,
        "run": folder.name,
        "case": case.name,
        "case_file": case.source,
        "case_dir": case.base_dir,
        "case_text": case.text,
        "description": case.description,
        "compare": dict(case.compare),
        "cells": cells,
        "options": dict(options),
        "truth_cache": truth_cache,
        "status": RunStatus.RUNNING,
        "started": previous.get("started", now()),
        "ended": None,
        **_provenance(),
    }
    if resume:
        manifest["resumed"] = [*previous.get("resumed", []), now()]
    return manifest
