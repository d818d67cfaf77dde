"""Files a reader sees whole or not at all, and values made plain for JSON.

Run folders and the truth cache both write this way: to a temporary name in the target's
folder (``.<name>.<random>.tmp``, so a killed writer's leftovers are recognisable), fsynced,
renamed into place, and the folder fsynced so that the rename itself survives a crash.
"""

from __future__ import annotations

import math
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

import numpy as np
import pandas as pd

__all__ = ["atomic_write", "atomic_write_bytes", "atomic_write_text", "json_plain"]


def _read_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_UMASK = _read_umask()


def _fsync_dir(directory: Path) -> None:
    """Make a rename durable (POSIX); a no-op where folders cannot be opened (Windows)."""
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def atomic_write(path: str | os.PathLike[str], write: Callable[[IO[bytes]], object]) -> None:
    """Call ``write(fh)`` on a temporary file and rename it to ``path``: readers see the old
    file, or all of the new one. Parents are created; on any failure nothing is left."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp makes 0600; these files are for sharing
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    _fsync_dir(path.parent)


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (see :func:`atomic_write`)."""
    atomic_write(path, lambda fh: fh.write(data))


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically (see :func:`atomic_write`)."""
    atomic_write_bytes(path, text.encode("utf-8"))


def json_plain(value: Any, *, nan_as_none: bool = False) -> Any:
    """``value`` with numpy scalars and arrays, tuples and ``pd.NA`` made JSON-native.

    Floats keep every bit (JSON round-trips a Python float exactly). ``nan_as_none``
    writes NaN as ``null``, as a result row wants it (its readers take null for missing);
    the truth cache keeps NaN. Strings (enum members too) stay strings; any other object
    becomes its text, which is what a manifest should keep of, e.g., a path.
    """
    if isinstance(value, dict):
        return {str(k): json_plain(v, nan_as_none=nan_as_none) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_plain(v, nan_as_none=nan_as_none) for v in value]
    if isinstance(value, np.ndarray):
        return json_plain(value.tolist(), nan_as_none=nan_as_none)
    if value is None or value is pd.NA:
        return None
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return None if nan_as_none and math.isnan(v) else v
    return str(value)
