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
