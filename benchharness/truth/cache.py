"""The on-disk truth cache: one ``.npz`` file per (problem, kind, tau, settings, versions).

Layout: ``<directory>/<key[:2]>/<key>.npz`` holding ``x`` (when there is one) and
``meta``, a JSON string with every other field of the :class:`Truth`, the key, the
format version, the code that made it (``code``, :func:`code_identity`) and a SHA-256 of
x's bytes. No pickle: ``np.load(allow_pickle=False)``.

* **Key.** SHA-256 of the problem's content hash, the kind (``bp``/``lasso``), tau
  (exactly, as ``float.hex``), the solver settings (:meth:`TruthSettings.key`), the
  versions of numpy, scipy, cvxpy, clarabel, osqp and scikit-learn, and the code that
  computes a truth (:func:`code_identity`: benchharness's version and a SHA-256 of the
  truth layer's source), so an upgrade of a library or a change of the truth's code
  recomputes rather than serves a truth another certificate made.
* **Atomic writes.** Written to a temporary file in the same folder, fsynced, then
  ``os.replace``-d onto the final name: a killed process leaves either no entry or a
  whole one, never half of one.
* **Distrust on read.** An entry that cannot be read, has another key, format or code, or
  whose x does not match its checksum is counted in ``corrupt`` and recomputed (the
  new result overwrites it).
* **What is cached.** Results that a re-run would reproduce: ``certified``,
  ``solved_unverified``, ``disagreement``, ``infeasible``. Never ``timeout`` (it depends
  on the machine's load) nor ``solver_failed`` (it may be transient).

``cache`` arguments of :func:`~benchharness.truth.basis_pursuit` and
:func:`~benchharness.truth.lasso` go through :func:`resolve_cache`: a directory path,
a :class:`TruthCache`, ``False`` (no cache), or None (the ``BENCHHARNESS_CACHE``
environment variable when set, else no cache).
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InvalidParameter
from ..files import atomic_write, json_plain
from ..problem import Problem
from .result import Truth, TruthStatus
from .settings import TruthSettings
from .solvers import versions

__all__ = ["TruthCache", "resolve_cache", "code_identity", "CACHE_ENV", "CACHEABLE",
           "FORMAT_VERSION", "TRUTH_SOURCES"]

#: Environment variable naming the default cache directory.
CACHE_ENV = "BENCHHARNESS_CACHE"

#: Bumped whenever the stored fields change meaning (2: entries record their ``code``).
FORMAT_VERSION = 2

_PACKAGE = Path(__file__).resolve().parent.parent

#: The source a truth's value depends on, relative to the package: the truth layer, and the
#: numerical core (feasibility, the largest-margin dual) and the Problem it reads.
TRUTH_SOURCES = ("truth", "linalg.py", "problem.py")

CACHEABLE = frozenset({TruthStatus.CERTIFIED, TruthStatus.SOLVED_UNVERIFIED,
                       TruthStatus.DISAGREEMENT, TruthStatus.INFEASIBLE})

_FIELDS = tuple(f.name for f in dataclasses.fields(Truth) if f.name != "x")


def _digest(x: np.ndarray | None) -> str:
    if x is None:
        return ""
    h = hashlib.sha256(str(x.dtype).encode())
    h.update(repr(x.shape).encode())
    h.update(np.ascontiguousarray(x).tobytes())
    return h.hexdigest()


def _source_files() -> list[Path]:
    files: list[Path] = []
    for name in TRUTH_SOURCES:
        path = _PACKAGE / name
        files += sorted(path.rglob("*.py")) if path.is_dir() else [path]
    return files


@functools.cache
def code_identity() -> dict[str, Any]:
    """Which code computes a truth: ``{"benchharness": version, "truth_source": sha256}``.

    The hash covers the bytes of every file of :data:`TRUTH_SOURCES` with its path
    relative to the package (22 files, read once per process: 2 ms). Any edit there --
    a certificate's threshold, a refinement -- gives other keys, so entries made by
    other code are never served.
    """
    from .. import __version__

    h = hashlib.sha256()
    for path in _source_files():
        h.update(path.relative_to(_PACKAGE).as_posix().encode())
        h.update(b"\0")
        h.update(path.read_bytes())
        h.update(b"\0")
    return {"benchharness": __version__, "truth_source": h.hexdigest()}


class TruthCache:
    """A directory of cached truths, with counters (``hits``, ``misses``, ``stores``, ``corrupt``).

    Parameters
    ----------
    directory : str or PathLike
        Created (with parents) if missing.
    """

    def __init__(self, directory: str | os.PathLike[str]) -> None:
        self.directory = Path(directory)
        self.directory.mkdir(parents=True, exist_ok=True)
        self.hits = 0
        self.misses = 0
        self.stores = 0
        self.corrupt = 0

    def __repr__(self) -> str:
        return (f"TruthCache({str(self.directory)!r}, hits={self.hits}, misses={self.misses}, "
                f"stores={self.stores}, corrupt={self.corrupt})")

    # -- keys ----------------------------------------------------------------------------
    @staticmethod
    def key(problem: Problem, kind: str, tau: float | None, settings: TruthSettings) -> str:
        """The entry's name: SHA-256 of everything the result depends on."""
        ident = {
            "format": FORMAT_VERSION,
            "problem": problem.hash,
            "kind": kind,
            "tau": None if tau is None else float(tau).hex(),
            "settings": settings.key(),
            "versions": versions(),
            "code": code_identity(),
        }
        return hashlib.sha256(json.dumps(ident, sort_keys=True).encode()).hexdigest()

    def path(self, key: str) -> Path:
        return self.directory / key[:2] / f"{key}.npz"

    # -- read ----------------------------------------------------------------------------
    def get(self, key: str) -> Truth | None:
        """The cached truth, or None when absent or untrustworthy."""
        path = self.path(key)
        if not path.exists():
            self.misses += 1
            return None
        try:
            truth = self._read(path, key)
        except Exception:  # noqa: BLE001 - any failure to read means: do not trust it
            truth = None
        if truth is None:
            self.corrupt += 1
            self.misses += 1
            return None
        self.hits += 1
        return truth

    @staticmethod
    def _read(path: Path, key: str) -> Truth | None:
        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(str(z["meta"][()]))
            x = np.array(z["x"]) if "x" in z.files else None
        if meta.get("format") != FORMAT_VERSION or meta.get("key") != key:
            return None
        if meta.get("code") != code_identity():
            return None
        if meta.get("x_sha256") != _digest(x):
            return None
        fields = {name: meta["fields"][name] for name in _FIELDS}
        return Truth(x=x, **fields)

    # -- write ---------------------------------------------------------------------------
    def put(self, key: str, truth: Truth) -> bool:
        """Store ``truth`` atomically; returns False (and stores nothing) if not cacheable."""
        if truth.status not in CACHEABLE:
            return False
        meta = {
            "format": FORMAT_VERSION,
            "key": key,
            "code": code_identity(),
            "x_sha256": _digest(truth.x),
            "fields": {name: json_plain(getattr(truth, name)) for name in _FIELDS},
        }
        arrays: dict[str, np.ndarray] = {"meta": np.array(json.dumps(meta))}
        if truth.x is not None:
            arrays["x"] = np.ascontiguousarray(truth.x)
        atomic_write(self.path(key), lambda f: np.savez(f, **arrays))  # type: ignore[arg-type]
        self.stores += 1
        return True


def cached_each(store: TruthCache | None, problem: Problem, kind: str, values: np.ndarray,
                settings: TruthSettings,
                solve: Callable[[np.ndarray], list[Truth]]) -> list[Truth]:
    """One truth per value (a tau or a sigma): the cached ones read, the others solved in
    one ``solve(values_missing)`` call and stored. ``store`` None: all solved."""
    results: list[Truth | None] = [None] * values.size
    keys = [""] * values.size
    if store is not None:
        for i, value in enumerate(values):
            keys[i] = store.key(problem, kind, float(value), settings)
            results[i] = store.get(keys[i])
    todo = [i for i, r in enumerate(results) if r is None]
    if todo:
        for i, truth in zip(todo, solve(values[todo]), strict=True):
            results[i] = truth
            if store is not None:
                store.put(keys[i], truth)
    return [r for r in results if r is not None]


def resolve_cache(cache: TruthCache | str | os.PathLike[str] | bool | None) -> TruthCache | None:
    """The cache a truth call uses (see the module docstring)."""
    if cache is None:
        env = os.environ.get(CACHE_ENV)
        return TruthCache(env) if env else None
    if cache is False:
        return None
    if isinstance(cache, TruthCache):
        return cache
    if isinstance(cache, (str, os.PathLike)):
        return TruthCache(cache)
    raise InvalidParameter(
        f"cache must be a directory path, a TruthCache, False or None; got {type(cache).__name__}"
    )
