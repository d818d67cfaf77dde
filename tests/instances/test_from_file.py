import numpy as np
import pytest
import scipy.io
import scipy.sparse

from benchharness import instances
from benchharness.errors import InvalidParameter, InvalidProblem

from ..tolerances import TOL


def _data(complex_=False, m=6, n=15, seed=0):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((m, n))
    x = np.zeros(n)
    x[[1, 7]] = [2.0, -0.5]
    if complex_:
        A = A + 1j * rng.standard_normal((m, n))
        x = x * np.exp(0.3j)
    return A, A @ x, x


@pytest.mark.parametrize("complex_", [False, True])
@pytest.mark.parametrize("with_x", [True, False])
def test_npz_round_trip(tmp_path, complex_, with_x):
    A, y, x = _data(complex_)
    path = tmp_path / "problem.npz"
    np.savez(path, A=A, y=y, **({"x_true": x} if with_x else {}))
    p = instances.make("from_file", path=str(path))
    assert p.A.tobytes() == A.tobytes() and p.y.tobytes() == y.tobytes()
    assert p.A.dtype == A.dtype and p.shape == A.shape
    if with_x:
        assert p.x_true.tobytes() == x.tobytes()
        np.testing.assert_allclose(p.b, p.A @ p.x_true, rtol=0,
                                   atol=TOL["data"] * np.linalg.norm(p.b))
    else:
        assert p.x_true is None
    assert p.b.tobytes() == y.tobytes() and not np.any(p.noise)
    assert p.meta["params"]["path"] == str(path) and p.meta["family"] == "from_file"


@pytest.mark.parametrize("sparse", [False, True])
@pytest.mark.parametrize("vector_format", ["npy", "txt"])
def test_matrix_market_round_trip(tmp_path, sparse, vector_format):
    A, y, x = _data()
    if sparse:
        A[np.abs(A) < 0.5] = 0.0
        A[0, ~A.any(axis=0)] = 1.0  # no zero column
        y = A @ x
    mtx = tmp_path / "A.mtx"
    scipy.io.mmwrite(mtx, scipy.sparse.coo_matrix(A) if sparse else A, precision=17)
    if vector_format == "npy":
        y_path, x_path = tmp_path / "y.npy", tmp_path / "x.npy"
        np.save(y_path, y)
        np.save(x_path, x)
    else:
        y_path, x_path = tmp_path / "y.txt", tmp_path / "x.txt"
        np.savetxt(y_path, y, fmt="%.17g")
        np.savetxt(x_path, x, fmt="%.17g")
    p = instances.make("from_file", path=str(mtx), y_path=str(y_path), x_true_path=str(x_path))
    np.testing.assert_array_equal(p.A, A)
    np.testing.assert_array_equal(p.y, y)
    np.testing.assert_array_equal(p.x_true, x)
    np.testing.assert_allclose(p.b, p.A @ p.x_true, rtol=0, atol=TOL["data"] * np.linalg.norm(p.b))


def test_complex_text_vectors(tmp_path):
    A, y, x = _data(complex_=True)
    mtx = tmp_path / "A.mtx"
    scipy.io.mmwrite(mtx, A, precision=17)
    y_path = tmp_path / "y.txt"
    y_path.write_text("\n".join(f"{v.real:.17g}{v.imag:+.17g}j" for v in y) + "\n")
    p = instances.make("from_file", path=str(mtx), y_path=str(y_path))
    np.testing.assert_array_equal(p.A, A)
    np.testing.assert_array_equal(p.y, y)
    assert p.x_true is None


def test_noise_only_when_beta_is_positive(tmp_path):
    A, y, x = _data(m=20, n=50)
    path = tmp_path / "p.npz"
    np.savez(path, A=A, y=y, x_true=x)
    clean = instances.make("from_file", path=str(path), seed=1)
    noisy, again, other = (instances.make("from_file", path=str(path), seed=s, beta=0.1)
                           for s in (1, 1, 2))
    assert clean.y.tobytes() == y.tobytes()
    assert noisy.A.tobytes() == clean.A.tobytes() and noisy.x_true.tobytes() == x.tobytes()
    assert noisy.b.tobytes() == y.tobytes()
    np.testing.assert_array_equal(noisy.y, y + noisy.noise)
    assert np.linalg.norm(noisy.noise) > 0
    assert noisy.y.tobytes() == again.y.tobytes() and noisy.y.tobytes() != other.y.tobytes()


def _npz(tmp, name, **arrays):
    path = tmp / name
    np.savez(path, **arrays)
    return str(path)


def _raw(tmp, name, content):
    path = tmp / name
    path.write_bytes(content) if isinstance(content, bytes) else path.write_text(content)
    return str(path)


def _npy(tmp, name, array, *, bare=False):
    path = tmp / name
    with open(path, "wb") as fh:  # np.save would append .npy to a bare name
        np.save(fh, array)
    return str(path)


def _mtx(tmp, name="good.mtx"):
    path = tmp / name
    scipy.io.mmwrite(path, _data()[0])
    return str(path)


A0, Y0, X0 = _data()

#: id -> (files to write given tmp_path, error, message the error must match)
BAD = {
    "missing": (lambda t: dict(path=str(t / "missing.npz")), InvalidParameter,
                "missing.npz': no such file"),
    "not-a-zip": (lambda t: dict(path=_raw(t, "garbage.npz", b"not a zip archive")),
                  InvalidParameter, "garbage.npz. is not a valid .npz archive"),
    "bare-npy": (lambda t: dict(path=_npy(t, "bare.npz", A0)), InvalidParameter,
                 "bare.npz' is not an .npz archive"),
    "no-y": (lambda t: dict(path=_npz(t, "no_y.npz", A=A0)), InvalidParameter,
             r"no_y.npz' has no array 'y' \(it holds: A\)"),
    "no-A": (lambda t: dict(path=_npz(t, "no_A.npz", y=Y0, x_true=X0)), InvalidParameter,
             r"no_A.npz' has no array 'A'"),
    "pickled": (lambda t: dict(path=_npz(t, "obj.npz", A=np.array([{}], dtype=object), y=Y0)),
                InvalidParameter, "cannot read the arrays of .*obj.npz"),
    "short-y": (lambda t: dict(path=_npz(t, "short_y.npz", A=A0, y=Y0[:-1])), InvalidProblem,
                r"short_y.npz': y has shape \(5,\), expected \(6,\)"),
    "long-x": (lambda t: dict(path=_npz(t, "long_x.npz", A=A0, y=Y0, x_true=np.ones(16))),
               InvalidProblem, r"long_x.npz': x_true has shape \(16,\), expected \(15,\)"),
    "flat-A": (lambda t: dict(path=_npz(t, "flat_A.npz", A=A0.ravel(), y=Y0)), InvalidProblem,
               "flat_A.npz': A must be a 2-D matrix"),
    "nan": (lambda t: dict(path=_npz(t, "nan.npz", A=np.where(A0 > 1, np.nan, A0), y=Y0)),
            InvalidProblem, "nan.npz': A has .* non-finite"),
    "npz-with-y_path": (lambda t: dict(path=_npz(t, "ok.npz", A=A0, y=Y0),
                                       y_path=_npy(t, "y.npy", Y0)),
                        InvalidParameter, "ok.npz' is an .npz"),
    "bad-mtx": (lambda t: dict(path=_raw(t, "bad.mtx", "%%MatrixMarket matrix array real "
                                         "general\n2 2\n1.0\n"),
                               y_path=_npy(t, "y.npy", Y0)),
                InvalidParameter, "cannot read .*bad.mtx' as MatrixMarket"),
    "mtx-without-y": (lambda t: dict(path=_mtx(t)), InvalidParameter,
                      "good.mtx' is a MatrixMarket matrix: give y_path"),
    "missing-y": (lambda t: dict(path=_mtx(t), y_path=str(t / "nope.npy")), InvalidParameter,
                  "y_path .*nope.npy': no such file"),
    "short-y-file": (lambda t: dict(path=_mtx(t), y_path=_npy(t, "y5.npy", Y0[:-1])),
                     InvalidProblem, r"good.mtx' with y_path .*y5.npy': y has shape \(5,\)"),
    "bad-text-y": (lambda t: dict(path=_mtx(t), y_path=_raw(t, "y.txt", "1.0\nnot-a-number\n")),
                   InvalidParameter, "cannot read y_path .*y.txt'"),
    "unknown-format": (lambda t: dict(path=_raw(t, "data.csv", "1,2\n")), InvalidParameter,
                       r"data.csv': unknown format '.csv'"),
    "no-path": (lambda t: dict(), InvalidParameter, "from_file needs path="),
    "path-not-a-string": (lambda t: dict(path=3), InvalidParameter, "path must be a file path"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_files_raise_typed_errors_naming_the_file(tmp_path, case):
    files, error, message = BAD[case]
    with pytest.raises(error, match=message):
        instances.make("from_file", **files(tmp_path))


def test_the_bad_file_fixtures_are_otherwise_valid(tmp_path):
    """The control: the same writers produce files that load when nothing is wrong."""
    instances.make("from_file", path=_npz(tmp_path, "ok.npz", A=A0, y=Y0, x_true=X0))
    instances.make("from_file", path=_mtx(tmp_path), y_path=_npy(tmp_path, "y.npy", Y0))


def test_own_measured_and_tall_data_load_with_a_warning(tmp_path):
    """Issue 15.14: noisy measurements (no b) and m >= n are facts recorded, not refusals."""
    from benchharness.errors import BasisPursuitWarning

    rng = np.random.default_rng(1)
    noisy = Y0 + 0.05 * rng.standard_normal(Y0.shape)
    rank_one = np.outer(np.ones(6), A0[0])  # y is outside its range
    with pytest.warns(BasisPursuitWarning, match="outside the range"):
        p = instances.make("from_file", path=_npz(tmp_path, "measured.npz", A=rank_one, y=noisy))
    assert "basis pursuit is infeasible" in p.bp_infeasible
    with pytest.warns(BasisPursuitWarning, match=r"15 x 6 \(m >= n\)"):
        tall = instances.make("from_file", path=_npz(tmp_path, "tall.npz", A=A0.T,
                                                        y=A0.T @ np.ones(6)))
    assert tall.shape == (15, 6) and tall.bp_infeasible is None


@pytest.mark.parametrize("content", [b"A,y\n1,2\n", bytes(range(256)) * 2], ids=["text", "garbage"])
def test_a_file_that_is_no_npz_is_called_so(tmp_path, content):
    path = tmp_path / "data.npz"
    path.write_bytes(content)
    with pytest.raises(InvalidParameter, match=r"data.npz' is not a valid .npz archive") as exc:
        instances.make("from_file", path=str(path))
    assert "pickle" not in str(exc.value)


# -- MATLAB .mat files -----------------------------------------------------------------

h5py = pytest.importorskip("h5py")

_MATLAB_HEADER = (b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Tue Dec 22 12:00:00 "
                  b"2026 HDF5 schema 1.00 .")


def _write_v73(path, **variables):
    """A v7.3 file as MATLAB writes one: HDF5 behind a 512-byte header, each array stored
    column-major (h5py sees the transpose), complex as a compound {real, imag}, sparse as
    a group of data/ir/jc with the attribute MATLAB_sparse = the row count."""
    with h5py.File(path, "w", userblock_size=512) as fh:
        for name, value in variables.items():
            if scipy.sparse.issparse(value):
                S = scipy.sparse.csc_matrix(value)
                S.sort_indices()
                g = fh.create_group(name)
                g.attrs["MATLAB_class"] = np.bytes_("double")
                g.attrs["MATLAB_sparse"] = np.uint64(S.shape[0])
                g.create_dataset("data", data=_matlab_numbers(S.data))
                g.create_dataset("ir", data=S.indices.astype(np.uint64))
                g.create_dataset("jc", data=S.indptr.astype(np.uint64))
                continue
            arr = np.asarray(value)
            if arr.ndim == 1:
                arr = arr[:, None]  # MATLAB has no 1-D arrays: a column
            ds = fh.create_dataset(name, data=_matlab_numbers(arr.T))
            ds.attrs["MATLAB_class"] = np.bytes_("double")
    with open(path, "r+b") as fh:
        fh.write(_MATLAB_HEADER.ljust(116) + bytes(8) + b"\x00\x02IM")


def _matlab_numbers(arr):
    arr = np.asarray(arr)
    if not np.iscomplexobj(arr):
        return arr.astype(np.float64)
    out = np.empty(arr.shape, dtype=[("real", "<f8"), ("imag", "<f8")])
    out["real"], out["imag"] = arr.real, arr.imag
    return out


def _sparse_data(complex_=False, m=8, n=20, seed=3):
    rng = np.random.default_rng(seed)
    S = scipy.sparse.random(m, n, density=0.3, random_state=rng, format="csc")
    S = S + scipy.sparse.csc_matrix((np.ones(n), (rng.integers(0, m, n), np.arange(n))),
                                    shape=(m, n))  # no zero column
    if complex_:
        S = S + 1j * scipy.sparse.csc_matrix((rng.standard_normal(n),
                                              (rng.integers(0, m, n), np.arange(n))),
                                             shape=(m, n))
    x = np.zeros(n, dtype=S.dtype)
    x[[2, 11]] = [1.5, -0.25]
    return scipy.sparse.csc_matrix(S), S @ x, x


def _write(version, path, **variables):
    if version == "v7.3":
        _write_v73(path, **variables)
    else:
        scipy.io.savemat(path, variables, format="5" if version == "v5" else "4")


@pytest.mark.parametrize("version", ["v5", "v7.3"])
@pytest.mark.parametrize("complex_", [False, True])
@pytest.mark.parametrize("names", [("A", "b", "x"), ("A", "y", "x_true"), ("A", "b", "x0")])
def test_mat_dense_round_trip(tmp_path, version, complex_, names):
    A, y, x = _data(complex_, m=5, n=9)  # 5 x 9: a transposition would show in the shape
    path = tmp_path / "problem.mat"
    ka, ky, kx = names
    _write(version, path, **{ka: A, ky: y, kx: x})
    p = instances.make("from_file", path=str(path))
    assert p.shape == (5, 9) and not p.is_operator
    assert p.dtype == (np.complex128 if complex_ else np.float64)
    np.testing.assert_array_equal(p.A, A)
    np.testing.assert_array_equal(p.y, y)
    np.testing.assert_array_equal(p.x_true, x)


@pytest.mark.parametrize("version", ["v5", "v7.3"])
def test_mat_empty_signal_and_text_are_no_data(tmp_path, version):
    """Sparco writes x0 = [] when it has none (v7.3 stores an empty array as its
    dimensions, attribute MATLAB_empty); text is char: neither is taken for data."""
    A, y, _ = _data(m=5, n=9)
    path = tmp_path / "extras.mat"
    if version == "v5":
        scipy.io.savemat(path, dict(A=A, b=y, x0=np.zeros((0, 0)), name="spear"))
    else:
        _write_v73(path, A=A, b=y)
        with h5py.File(path, "a") as fh:
            empty = fh.create_dataset("x0", data=np.array([0, 0], dtype=np.uint64))
            empty.attrs["MATLAB_class"] = np.bytes_("double")
            empty.attrs["MATLAB_empty"] = np.uint8(1)
            name = fh.create_dataset("name", data=np.frombuffer("spear".encode("utf-16-le"),
                                                                 dtype=np.uint16)[:, None])
            name.attrs["MATLAB_class"] = np.bytes_("char")
    p = instances.make("from_file", path=str(path))
    assert p.x_true is None
    np.testing.assert_array_equal(p.A, A)
    b_shape = "5x1" if version == "v7.3" else "1x5"  # scipy writes a 1-D array as a row
    with pytest.raises(InvalidParameter, match=rf"has no variable 'name' \(a_key\); it holds: "
                                               rf"A \(5x9\), b \({b_shape}\), x0 \(0x0\)$"):
        instances.make("from_file", path=str(path), a_key="name")


def test_mat_v4_round_trip(tmp_path):
    A, y, x = _data(m=5, n=9)
    path = tmp_path / "old.mat"
    _write("v4", path, A=A, b=y)
    p = instances.make("from_file", path=str(path))
    np.testing.assert_array_equal(p.A, A)
    np.testing.assert_array_equal(p.y, y)
    assert p.x_true is None


@pytest.mark.parametrize("version", ["v5", "v7.3"])
@pytest.mark.parametrize("complex_", [False, True])
def test_mat_sparse_stays_sparse(tmp_path, version, complex_, monkeypatch):
    from benchharness.instances.sparse_operator import SparseMatrix

    S, y, x = _sparse_data(complex_)
    path = tmp_path / "sparse.mat"
    _write(version, path, A=S, b=y, x=x)

    def no_densifying(self, *args, **kwargs):
        raise AssertionError("the sparse matrix was densified")

    for cls in (scipy.sparse.csr_matrix, scipy.sparse.csc_matrix):
        monkeypatch.setattr(cls, "toarray", no_densifying)
        monkeypatch.setattr(cls, "todense", no_densifying)
    p = instances.make("from_file", path=str(path))
    monkeypatch.undo()
    assert p.is_operator and isinstance(p.A, SparseMatrix) and p.A.nnz == S.nnz
    assert p.dtype == (np.complex128 if complex_ else np.float64)
    dense = S.toarray()
    np.testing.assert_array_equal(p.A.matrix.toarray(), dense)
    rng = np.random.default_rng(0)
    u = rng.standard_normal(S.shape[1]) + (1j * rng.standard_normal(S.shape[1]) if complex_
                                           else 0)
    w = rng.standard_normal((S.shape[0], 3))
    np.testing.assert_allclose(p.matvec(u), dense @ u, rtol=TOL["ulp"] * 10, atol=1e-14)
    np.testing.assert_allclose(p.rmatvec(w), dense.conj().T @ w, rtol=TOL["ulp"] * 10,
                               atol=1e-14)
    np.testing.assert_array_equal(p.A.columns(np.array([4, 0])), dense[:, [4, 0]])
    np.testing.assert_array_equal(p.y, y)
    np.testing.assert_array_equal(p.x_true, x)
    assert len(p.meta["params"]["content"]) == 32


def test_mat_keys_named_by_the_user(tmp_path):
    A, y, x = _data(m=5, n=9)
    path = tmp_path / "named.mat"
    scipy.io.savemat(path, dict(Phi=A, meas=y, truth=x, b=np.ones(5)))
    p = instances.make("from_file", path=str(path), a_key="Phi", y_key="meas", x_key="truth")
    np.testing.assert_array_equal(p.A, A)
    np.testing.assert_array_equal(p.y, y)
    np.testing.assert_array_equal(p.x_true, x)
    assert p.meta["params"]["a_key"] == "Phi"


def _truncated_v5(t):
    full = t / "full.mat"
    scipy.io.savemat(full, dict(A=np.random.default_rng(0).standard_normal((30, 40)),
                                b=np.ones(30)), do_compression=True)
    return _raw(t, "cut.mat", full.read_bytes()[:300])


def _truncated_v73(t):
    full = t / "full73.mat"
    _write_v73(full, A=A0, b=Y0)
    return _raw(t, "cut73.mat", full.read_bytes()[:1500])


MAT_BAD = {
    "garbage": (lambda t: dict(path=_raw(t, "garbage.mat", bytes(range(256)) * 4)),
                r"cannot read .*garbage.mat' as a MATLAB .mat file \(garbage or truncated\?\)"),
    "text": (lambda t: dict(path=_raw(t, "text.mat", "A = [1 2; 3 4]\n")),
             r"cannot read .*text.mat' as a MATLAB .mat file"),
    "empty": (lambda t: dict(path=_raw(t, "empty.mat", b"")),
              r"cannot read .*empty.mat' as a MATLAB .mat file"),
    "truncated-v5": (lambda t: dict(path=_truncated_v5(t)),
                     r"cannot read .*cut.mat' as a MATLAB .mat file"),
    "truncated-v7.3": (lambda t: dict(path=_truncated_v73(t)),
                       r"cannot read .*cut73.mat' as a MATLAB v7.3 \(HDF5\) file"),
    "no-keys": (lambda t: _savemat(t, "other.mat", M=A0, d=Y0),
                r"other.mat' has no variable 'A' for the matrix; it holds: M \(6x15\), "
                r"d \(1x6\); name it with a_key="),
    "no-data": (lambda t: _savemat(t, "no_b.mat", A=A0),
                r"no_b.mat' has no variable 'b' or 'y' for the data; it holds: A \(6x15\)"),
    "no-named-key": (lambda t: dict(**_savemat(t, "k.mat", A=A0, b=Y0), x_key="xs"),
                     r"k.mat' has no variable 'xs' \(x_key\); it holds: A \(6x15\), b \(1x6\)"),
    "ambiguous": (lambda t: _savemat(t, "both.mat", A=A0, b=Y0, y=Y0),
                  r"both.mat' holds both 'b' and 'y': give y_key="),
    "v7.3-no-keys": (lambda t: dict(path=_v73(t, "o73.mat", M=A0)),
                     r"o73.mat' has no variable 'A' for the matrix; it holds: M \(6x15\)"),
    "keys-with-mtx": (lambda t: dict(path=_mtx(t), y_path=_npy(t, "y.npy", Y0), a_key="A"),
                      r"a_key apply to .npz and .mat input"),
}


def _savemat(t, name, **variables):
    path = t / name
    scipy.io.savemat(path, variables)
    return dict(path=str(path))


def _v73(t, name, **variables):
    path = t / name
    _write_v73(path, **variables)
    return str(path)


@pytest.mark.parametrize("case", list(MAT_BAD))
def test_bad_mat_files_are_one_line_naming_the_file(tmp_path, case):
    files, message = MAT_BAD[case]
    with pytest.raises(InvalidParameter, match=message) as exc:
        instances.make("from_file", **files(tmp_path))
    assert "\n" not in str(exc.value)


def test_the_bad_mat_fixtures_are_otherwise_valid(tmp_path):
    """The control: the untruncated files load."""
    _truncated_v5(tmp_path)
    _truncated_v73(tmp_path)
    instances.make("from_file", path=str(tmp_path / "full.mat"))
    instances.make("from_file", path=str(tmp_path / "full73.mat"))


def test_sparse_nan_and_zero_column_are_refused(tmp_path):
    S, y, _ = _sparse_data()
    bad = S.tolil()
    bad[0, 0] = np.nan
    path = tmp_path / "nan.mat"
    scipy.io.savemat(path, dict(A=bad.tocsc(), b=y))
    with pytest.raises(InvalidProblem, match=r"nan.mat': A has 1 non-finite"):
        instances.make("from_file", path=str(path))
    zero = S.tolil()
    zero[:, 3] = 0
    path = tmp_path / "zero.mat"
    scipy.io.savemat(path, dict(A=zero.tocsc(), b=y))
    with pytest.raises(InvalidProblem, match=r"zero.mat': A has 1 zero column\(s\) \(first: 3\)"):
        instances.make("from_file", path=str(path))


def test_npz_keys_named_by_the_user(tmp_path):
    A, y, x = _data(m=5, n=9)
    path = _npz(tmp_path, "named.npz", Phi=A, meas=y, truth=x)
    p = instances.make("from_file", path=path, a_key="Phi", y_key="meas", x_key="truth")
    np.testing.assert_array_equal(p.A, A)
    np.testing.assert_array_equal(p.x_true, x)
    with pytest.raises(InvalidParameter, match=r"named.npz' has no array 'xs' \(it holds: "
                                               r"Phi, meas, truth\)"):
        instances.make("from_file", path=path, a_key="Phi", y_key="meas", x_key="xs")


@pytest.mark.parametrize("sparse", [False, True])
def test_complex_data_on_a_real_matrix_is_a_complex_problem(tmp_path, sparse):
    """A real A and a complex b in one .mat file (as Sparco's 008 has them): the problem
    is complex, A held complex with the same entries, and its BP truth is certified at
    the planted x (every truth solve raised on the real A: 'Mismatching dimensions')."""
    import benchharness as bh

    A, _, _ = _data()
    x = np.zeros(A.shape[1], dtype=complex)
    x[[3, 9]] = [1 + 2j, -1j]
    path = tmp_path / "mixed.mat"
    scipy.io.savemat(path, {"A": scipy.sparse.csc_matrix(A) if sparse else A, "b": A @ x,
                            "x0": x})
    p = instances.make("from_file", path=str(path))
    assert p.is_complex and np.iscomplexobj(p.y)
    dense = p.A.matrix.toarray() if sparse else p.A
    assert dense.dtype == np.complex128 and np.array_equal(dense, A)
    truth = bh.truth.basis_pursuit(p, cache=False)
    assert truth.status == "certified" and np.linalg.norm(truth.x - x) < 1e-12


def test_a_real_operator_with_complex_data_is_one_clear_error():
    from scipy.sparse.linalg import aslinearoperator

    import benchharness as bh

    A, _, _ = _data()
    with pytest.raises(InvalidProblem, match="y is complex but the operator A is real"):
        bh.Problem(aslinearoperator(A), A @ np.full(A.shape[1], 1j))


def test_a_folder_for_the_file_is_named_a_folder(tmp_path):
    (tmp_path / "data.mat").mkdir()
    with pytest.raises(InvalidParameter, match="is a folder; give the data file in it"):
        instances.make("from_file", path=str(tmp_path / "data.mat"))
