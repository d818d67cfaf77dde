"""The on-disk truth cache: one ``.npz`` file per (problem, kind, tau, settings, versions).

Layout: ``<directory>/<key[:2]>/<key>.npz`` holding ``x`` (when there is one) and
``meta``, a JSON string with every other field of the :class:`Truth`, the key, the
format version and a SHA-256 of x's bytes. No pickle: ``np.load(allow_pickle=False)``.

* **Key.** SHA-256 of the problem's content hash, the kind (``bp``/``lasso``), tau
  (exactly, as ``float.hex``), the solver settings (:meth:`TruthSettings.key`) and the
  versions of numpy, scipy, cvxpy, clarabel and osqp, so an upgrade recomputes.
* **Atomic writes.** Written to a temporary file in the same folder, fsynced, then
  ``os.replace``-d onto the final name: a killed process leaves either no entry or a
  whole one, never half of one.
* **Distrust on read.** An entry that cannot be read, has another key or format, or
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
import hashlib
import json
import os
from pathlib import Path

import numpy as np

from ..errors import InvalidParameter
from ..files import atomic_write, json_plain
from ..problem import Problem
from .result import Truth, TruthStatus
from .settings import TruthSettings
from .solvers import versions

__all__ = ["TruthCache", "resolve_cache", "CACHE_ENV", "CACHEABLE", "FORMAT_VERSION"]

#: Environment variable naming the default cache directory.
CACHE_ENV = "BENCHHARNESS_CACHE"

#: Bumped whenever the stored fields or the truth computation change meaning.
FORMAT_VERSION = 1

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
            "x_sha256": _digest(truth.x),
            "fields": {name: json_plain(getattr(truth, name)) for name in _FIELDS},
        }
        arrays: dict[str, np.ndarray] = {"meta": np.array(json.dumps(meta))}
        if truth.x is not None:
            arrays["x"] = np.ascontiguousarray(truth.x)
        atomic_write(self.path(key), lambda f: np.savez(f, **arrays))  # type: ignore[arg-type]
        self.stores += 1
        return True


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
