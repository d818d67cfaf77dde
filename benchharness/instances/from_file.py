"""A problem read from disk: an ``.npz`` archive, a MATLAB ``.mat`` file, or a MatrixMarket
matrix with vector files.

Formats
-------
``path`` ending in ``.npz``
    Arrays ``A`` (m x n), ``y`` (m,) and optionally ``x_true`` (n,); real or complex.
    Read with ``allow_pickle=False``: an archive holding Python objects is refused.
    ``a_key``, ``y_key``, ``x_key`` name other arrays.
``path`` ending in ``.mat``
    A MATLAB file of any version: v4 to v7.2 through ``scipy.io.loadmat``, v7.3 (HDF5)
    through h5py (:mod:`benchharness.instances.matfile`). The variables are found by the
    field's names -- ``A``; the data ``b`` (as the L1-Testset of Lorenz, Pfetsch and
    Tillmann and Sparco's exports write it) or ``y``; the signal ``x``, ``x0`` or
    ``x_true`` (optional) -- or named with ``a_key=``, ``y_key=``, ``x_key=``. A sparse
    A stays sparse: the problem's A is then a :class:`SparseMatrix` operator whose
    products go through scipy.sparse (never densified). Complex data stays complex, and
    makes the problem complex on a real A (held complex, as Sparco's 008).
``path`` ending in ``.mtx``
    A in MatrixMarket format (``scipy.io.mmread``; a sparse file is densified), with the
    data in ``y_path`` and optionally the signal in ``x_true_path``: each a ``.npy`` file
    or a text file of one number per line (``numpy.loadtxt``; complex as ``1+2j``).

The file's ``y`` is taken as the clean data ``b``: with ``beta = 0`` (the default) the
problem's ``y`` is the file's exactly and ``noise`` is zero; with ``beta > 0`` the paper's
noise ``e`` (standard deviation ``beta ||b|| / sqrt(m)``, from the noise stream of
``seed``) is added, ``y = b + e``. ``b`` is not recomputed as ``A x_true``: a file may hold
noisy data, and that is its business. ``seed`` matters only when ``beta > 0``.

A missing, unreadable (garbage, truncated) or incomplete file raises
:class:`InvalidParameter` in one line naming the file (and, for a missing variable,
listing what the file holds); data that read but cannot form a BP instance (shapes,
NaN, zero columns) raise :class:`InvalidProblem`, also naming the file. m >= n and y
outside the range of A are problems still (BP then has one solution or none): they warn,
as :class:`~benchharness.Problem` does.
"""

from __future__ import annotations

import hashlib
import os
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import scipy.io
import scipy.sparse

from ..errors import InvalidParameter, InvalidProblem
from ..problem import Problem
from ._common import assemble, streams
from .matfile import read_mat
from .sparse_operator import SparseMatrix

__all__ = ["NAME", "make"]

NAME = "from_file"

_SUFFIXES = (".npz", ".mat", ".mtx")


def _existing(path: Any, what: str) -> Path:
    if not isinstance(path, (str, os.PathLike)):
        raise InvalidParameter(f"{what} must be a file path, got {path!r}")
    p = Path(path)
    if p.is_dir():
        raise InvalidParameter(f"{what} {str(p)!r} is a folder; give the data file in it")
    if not p.is_file():
        raise InvalidParameter(f"{what} {str(p)!r}: no such file")
    return p


def _read_npz(path: Path, a_key: str | None, y_key: str | None,
              x_key: str | None) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    try:
        with path.open("rb") as fh:
            magic = fh.read(6)
    except OSError as exc:
        raise InvalidParameter(f"cannot read {str(path)!r} as .npz: {exc}") from exc
    # numpy takes anything that is neither zip nor .npy for a pickle, and says so
    if not magic.startswith((b"PK\x03\x04", b"PK\x05\x06", b"\x93NUMPY")):
        raise InvalidParameter(f"{str(path)!r} is not a valid .npz archive (not a zip file: "
                               "text, or damaged?); write one with numpy.savez(path, A=A, y=y)")
    try:
        archive = np.load(path, allow_pickle=False)
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise InvalidParameter(f"cannot read {str(path)!r} as .npz: {exc}") from exc
    if not isinstance(archive, np.lib.npyio.NpzFile):  # a bare .npy under an .npz name
        raise InvalidParameter(f"{str(path)!r} is not an .npz archive (a single array?)")
    ka, ky = a_key or "A", y_key or "y"
    kx = x_key or "x_true"
    with archive:
        names = set(archive.files)
        missing = [k for k in (ka, ky) if k not in names]
        if x_key is not None and x_key not in names:
            missing.append(x_key)
        if missing:
            raise InvalidParameter(
                f"{str(path)!r} has no array {' or '.join(map(repr, missing))} "
                f"(it holds: {', '.join(sorted(names)) or 'nothing'}); "
                f"an .npz needs {ka!r} and {ky!r}, optionally {kx!r}"
            )
        try:
            A = archive[ka]
            y = archive[ky]
            x = archive[kx] if kx in names else None
        except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
            raise InvalidParameter(f"cannot read the arrays of {str(path)!r}: {exc}") from exc
    return A, y, x


def _read_mtx(path: Path) -> np.ndarray:
    try:
        A = scipy.io.mmread(path)
    except (OSError, ValueError, IndexError, TypeError) as exc:
        raise InvalidParameter(f"cannot read {str(path)!r} as MatrixMarket: {exc}") from exc
    return A.toarray() if hasattr(A, "toarray") else np.asarray(A)


def _read_vector(path: Path, what: str) -> np.ndarray:
    try:
        if path.suffix == ".npy":
            v = np.load(path, allow_pickle=False)
        else:
            try:
                v = np.loadtxt(path, dtype=np.float64, ndmin=1)
            except ValueError:  # perhaps complex ("1+2j"); the error below if not
                v = np.loadtxt(path, dtype=np.complex128, ndmin=1)
    except (OSError, ValueError, EOFError) as exc:
        raise InvalidParameter(f"cannot read {what} {str(path)!r}: {exc}") from exc
    v = np.asarray(v)
    if v.ndim == 2 and 1 in v.shape:  # a column or row written as a matrix
        v = v.ravel()
    return v


def _sparse_operator(A: Any, source: str) -> SparseMatrix:
    """A file's sparse A as an operator, checked as a dense A would be (finite, no zero
    column) without densifying it."""
    op = SparseMatrix(A)
    data = op.matrix.data
    if not np.all(np.isfinite(data)):
        bad = int(np.count_nonzero(~np.isfinite(data)))
        raise InvalidProblem(f"{source}: A has {bad} non-finite entries (NaN or Inf)")
    zero = np.flatnonzero(op.column_norms() == 0)
    if zero.size:
        raise InvalidProblem(
            f"{source}: A has {zero.size} zero column(s) (first: {int(zero[0])}): "
            "their entries of x are not determined by the data"
        )
    return op


def _digest(S: scipy.sparse.csr_matrix) -> str:
    h = hashlib.sha256(repr((S.shape, str(S.dtype))).encode())
    for part in (S.indptr, S.indices, S.data):
        h.update(np.ascontiguousarray(part).tobytes())
    return h.hexdigest()[:32]


def _check_shapes(A: Any, y: np.ndarray, x: np.ndarray | None, source: str) -> None:
    if A.ndim != 2:
        raise InvalidProblem(f"{source}: A must be a 2-D matrix, got shape {A.shape}")
    if y.ndim != 1 or y.shape[0] != A.shape[0]:
        raise InvalidProblem(
            f"{source}: y has shape {y.shape}, expected ({A.shape[0]},) for A of shape {A.shape}"
        )
    if x is not None and (x.ndim != 1 or x.shape[0] != A.shape[1]):
        raise InvalidProblem(
            f"{source}: x_true has shape {x.shape}, expected ({A.shape[1]},) for A of "
            f"shape {A.shape}"
        )


def make(
    *,
    seed: int = 0,
    beta: float = 0.0,
    path: str | None = None,
    y_path: str | None = None,
    x_true_path: str | None = None,
    a_key: str | None = None,
    y_key: str | None = None,
    x_key: str | None = None,
) -> Problem:
    """A problem read from an .npz or MATLAB .mat (A, y, x), or a MatrixMarket .mtx plus vectors.

    Parameters
    ----------
    path : str
        The ``.npz`` archive, the ``.mat`` file, or the ``.mtx`` matrix.
    y_path, x_true_path : str, optional
        With an ``.mtx`` only: the data (required) and the planted signal (optional),
        as ``.npy`` or text.
    a_key, y_key, x_key : str, optional
        With an ``.npz`` or ``.mat``: the names of the matrix, the data and the signal
        in the file (default: the field's names, see the module's docstring).
    """
    if path is None:
        raise InvalidParameter("from_file needs path= (an .npz or .mat, or an .mtx with "
                               "y_path=)")
    p = _existing(path, "path")
    suffix = p.suffix.lower()
    if suffix not in _SUFFIXES:
        raise InvalidParameter(
            f"path {str(p)!r}: unknown format {p.suffix or '(no suffix)'!r}; "
            "expected an .npz archive, a MATLAB .mat file or a MatrixMarket .mtx"
        )
    keys = dict(a_key=a_key, y_key=y_key, x_key=x_key)
    if suffix in (".npz", ".mat"):
        if y_path is not None or x_true_path is not None:
            raise InvalidParameter(
                f"y_path and x_true_path apply to .mtx input only; {str(p)!r} is an "
                f"{suffix} and carries its own data and signal (name them with y_key=, "
                "x_key=)"
            )
        if suffix == ".npz":
            A, y, x = _read_npz(p, a_key, y_key, x_key)
        else:
            A, y, x, _ = read_mat(p, a_key=a_key, y_key=y_key, x_key=x_key)
        source = repr(str(p))
    else:
        given = [k for k, v in keys.items() if v is not None]
        if given:
            raise InvalidParameter(
                f"{', '.join(given)} apply to .npz and .mat input; {str(p)!r} is a "
                "MatrixMarket matrix: give its data with y_path= (and x_true_path=)"
            )
        if y_path is None:
            raise InvalidParameter(f"{str(p)!r} is a MatrixMarket matrix: give y_path= too")
        A = _read_mtx(p)
        y = _read_vector(_existing(y_path, "y_path"), "y_path")
        x = None
        if x_true_path is not None:
            x = _read_vector(_existing(x_true_path, "x_true_path"), "x_true_path")
        source = f"{str(p)!r} with y_path {str(y_path)!r}"
    _check_shapes(A, y, x, source)
    params: dict[str, Any] = dict(
        path=str(path), y_path=None if y_path is None else str(y_path),
        x_true_path=None if x_true_path is None else str(x_true_path),
        **{k: v for k, v in keys.items() if v is not None})
    if scipy.sparse.issparse(A):
        if np.iscomplexobj(y) and not np.iscomplexobj(A.data):
            A = A.astype(np.complex128)  # complex data on a real matrix: a complex problem
        A = _sparse_operator(A, source)
        # an operator's hash is its family's identity (Problem.hash): the matrix's own
        # bytes stand in it, so a file rewritten in place is not taken for the old one
        params["content"] = _digest(A.matrix)
    _, _, rng_e = streams(seed)
    meta = dict(family=NAME, params=params, seed=int(seed))
    try:
        return assemble(A, x, beta=beta, noise_rng=rng_e, meta=meta, b=y)
    except InvalidProblem as exc:
        raise InvalidProblem(f"{source}: {exc}") from exc
