"""MATLAB ``.mat`` files as they are: v4 to v7.2 through scipy.io, v7.3 (HDF5) through h5py.

:func:`read_mat` returns the variables a problem needs, keyed by the names found in the
file. MATLAB stores arrays column-major; scipy.io undoes that, h5py does not (it shows an
m x n matrix as n x m), so v7.3 arrays are transposed back here. A v7.3 complex array
is a compound of ``real`` and ``imag``; a v7.3 sparse matrix is a group holding
``data``, ``ir`` (row indices) and ``jc`` (column pointers) with the attribute
``MATLAB_sparse`` (the row count): exactly the CSC arrays of ``scipy.sparse``. Sparse
matrices stay sparse, complex data stays complex.
"""

from __future__ import annotations

import struct
import zlib
from pathlib import Path
from typing import Any

import numpy as np
import scipy.io
import scipy.sparse

from ..errors import InvalidParameter

__all__ = ["read_mat", "mat_variables", "DEFAULT_KEYS"]

#: The names the field gives each role, looked for in this order when no key is given:
#: the L1-Testset and Sparco's exports write A, b, x (Sparco's own signal is x0); ours
#: and many others write A, y, x_true.
DEFAULT_KEYS: dict[str, tuple[str, ...]] = {
    "A": ("A",),
    "y": ("b", "y"),
    "x": ("x", "x0", "x_true"),
}

#: What a garbage or truncated file makes scipy.io and h5py raise (scipy's v5 reader
#: raises all of these on damaged headers, tags and compressed blocks).
_READ_ERRORS = (OSError, ValueError, EOFError, TypeError, IndexError, KeyError,
                AttributeError, NotImplementedError, struct.error, zlib.error, MemoryError,
                scipy.io.matlab.MatReadError)


def _is_hdf5(path: Path) -> bool:
    import h5py

    try:
        return bool(h5py.is_hdf5(path))
    except OSError:
        return False


def mat_variables(path: Path) -> dict[str, Any]:
    """Every numeric variable of the file: name -> ndarray or scipy.sparse matrix.

    Raises :class:`InvalidParameter` naming the file when it is not a MATLAB file or is
    damaged (one line, the reader's own reason appended).
    """
    if _is_hdf5(path):
        return _read_v73(path)
    try:
        raw = scipy.io.loadmat(path, squeeze_me=False)
    except NotImplementedError as exc:  # a v7.3 header, but no HDF5 behind it
        raise InvalidParameter(
            f"cannot read {str(path)!r} as a MATLAB v7.3 (HDF5) file (truncated?): its "
            "header says v7.3 but the HDF5 data behind it is missing or damaged"
        ) from exc
    except _READ_ERRORS as exc:
        reason = " ".join(str(exc).split()) or type(exc).__name__
        raise InvalidParameter(
            f"cannot read {str(path)!r} as a MATLAB .mat file (garbage or truncated?): "
            f"{reason}"
        ) from exc
    # text, cells and structs (scipy's str and object arrays) are not a problem's data
    return {k: v for k, v in raw.items() if not k.startswith("__")
            and (scipy.sparse.issparse(v) or np.asarray(v).dtype.kind in "biufc")}


def _read_v73(path: Path) -> dict[str, Any]:
    import h5py

    try:
        with h5py.File(path, "r") as fh:
            out = {}
            for name, obj in fh.items():
                if name.startswith("#"):  # '#refs#', '#subsystem#': MATLAB's bookkeeping
                    continue
                value = _v73_value(obj)
                if value is not None:
                    out[name] = value
            return out
    except _READ_ERRORS as exc:
        reason = " ".join(str(exc).split()) or type(exc).__name__
        raise InvalidParameter(
            f"cannot read {str(path)!r} as a MATLAB v7.3 (HDF5) file (truncated?): {reason}"
        ) from exc


def _v73_array(dataset: Any) -> np.ndarray:
    raw = dataset[()]
    arr = np.asarray(raw)
    if arr.dtype.names is not None:  # MATLAB's complex: a compound {real, imag}
        if set(arr.dtype.names) != {"real", "imag"}:
            raise ValueError(f"compound dataset with fields {arr.dtype.names}")
        arr = arr["real"].astype(np.float64) + 1j * arr["imag"].astype(np.float64)
    return arr


def _v73_value(obj: Any) -> Any:
    """A dataset or sparse group as numpy/scipy (MATLAB's layout undone); None for the
    rest (structs, cells, strings: not a matrix a problem can hold)."""
    import h5py

    mclass = obj.attrs.get("MATLAB_class", b"")
    mclass = mclass.decode() if isinstance(mclass, bytes) else str(mclass)
    if isinstance(obj, h5py.Group):
        if "MATLAB_sparse" not in obj.attrs:
            return None
        nrows = int(np.asarray(obj.attrs["MATLAB_sparse"]).ravel()[0])
        jc = np.asarray(obj["jc"][()], dtype=np.int64).ravel()
        ncols = jc.size - 1
        if "data" in obj:
            data = _v73_array(obj["data"]).ravel()
            ir = np.asarray(obj["ir"][()], dtype=np.int64).ravel()
        else:  # an all-zero sparse matrix has no data and no ir
            data, ir = np.zeros(0), np.zeros(0, dtype=np.int64)
        if not np.iscomplexobj(data):
            data = data.astype(np.float64)
        return scipy.sparse.csc_matrix((data, ir, jc), shape=(nrows, ncols))
    if mclass in ("char", "cell", "struct", "function_handle") or obj.dtype.kind in "OSU":
        return None
    if int(np.asarray(obj.attrs.get("MATLAB_empty", 0)).ravel()[0]):
        # an empty array is stored as its dimensions
        return np.zeros(tuple(int(d) for d in np.asarray(obj[()]).ravel()))
    arr = _v73_array(obj)
    if arr.dtype.kind not in "biufc":
        return None
    if not np.iscomplexobj(arr):
        arr = arr.astype(np.float64)
    return arr.T  # column-major as MATLAB wrote it


def read_mat(
    path: Path,
    *,
    a_key: str | None,
    y_key: str | None,
    x_key: str | None,
) -> tuple[Any, np.ndarray, np.ndarray | None, dict[str, str | None]]:
    """``(A, y, x, keys)`` from a .mat file, A dense or scipy.sparse, y and x 1-D.

    Without ``a_key``/``y_key``/``x_key`` the field's names are looked for: ``A``; the
    data as ``b`` (the L1-Testset, Sparco) or ``y``; the signal as ``x`` (the
    L1-Testset), ``x0`` (Sparco) or ``x_true``; an empty signal (Sparco's ``x0 = []``)
    is no signal. Two candidates of one role in the same file is ambiguous and refused
    (name the one meant). ``keys`` says which were used.
    """
    variables = mat_variables(path)
    held = ", ".join(f"{k} {_describe(v)}" for k, v in sorted(variables.items())) or "nothing"
    chosen: dict[str, str | None] = {}
    for role, given, required in (("A", a_key, True), ("y", y_key, True),
                                  ("x", x_key, False)):
        key = _pick(path, role, given, variables, DEFAULT_KEYS[role], required, held)
        chosen[role] = key
    A = variables[chosen["A"]]  # type: ignore[index]
    if not scipy.sparse.issparse(A):
        A = np.asarray(A)
    y = _vector(variables[chosen["y"]])  # type: ignore[index]
    x = None if chosen["x"] is None else _vector(variables[chosen["x"]])
    if x is not None and x.size == 0:  # Sparco writes x0 = [] for "no x0"
        x = None
    return A, y, x, chosen


def _pick(path: Path, role: str, given: str | None, variables: dict[str, Any],
          defaults: tuple[str, ...], required: bool, held: str) -> str | None:
    option = {"A": "a_key", "y": "y_key", "x": "x_key"}[role]
    if given is not None:
        if not isinstance(given, str):
            raise InvalidParameter(f"{option} must be a variable name (a string), got {given!r}")
        if given not in variables:
            raise InvalidParameter(
                f"{str(path)!r} has no variable {given!r} ({option}); it holds: {held}"
            )
        return given
    found = [k for k in defaults if k in variables]
    if len(found) > 1:
        raise InvalidParameter(
            f"{str(path)!r} holds both {' and '.join(map(repr, found))}: give {option}= "
            "to say which is meant"
        )
    if found:
        return found[0]
    if required:
        raise InvalidParameter(
            f"{str(path)!r} has no variable {' or '.join(map(repr, defaults))} for "
            f"{'the matrix' if role == 'A' else 'the data'}; it holds: {held}; name it "
            f"with {option}="
        )
    return None


def _describe(v: Any) -> str:
    shape = "x".join(map(str, v.shape))
    kind = "sparse" if scipy.sparse.issparse(v) else ("complex" if np.iscomplexobj(v) else "")
    return f"({shape}{', ' + kind if kind else ''})"


def _vector(v: Any) -> np.ndarray:
    """A MATLAB column or row (m x 1, 1 x m; sparse too) as a 1-D array; anything else as
    it is, for the shape check to name."""
    if scipy.sparse.issparse(v):
        v = v.toarray()
    arr = np.asarray(v)
    if arr.ndim == 2 and 1 in arr.shape:
        arr = arr.ravel()
    return arr
