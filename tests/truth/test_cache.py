"""The on-disk cache: no solve on a hit, identical bytes, distrust of damaged entries,
atomic writes, and the ways a cache is chosen."""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
from pathlib import Path

import numpy as np
import pytest

import benchharness as bh
from benchharness.truth import TruthCache
from benchharness.truth import cache as cache_module

FIELDS = [f.name for f in dataclasses.fields(bh.truth.Truth) if f.name != "x"]


def _solves() -> int:
    return sum(bh.truth.solve_counts().values())


def _same(a: bh.truth.Truth, b: bh.truth.Truth, *, timings: bool = True) -> None:
    """Identical x bytes and fields; ``timings=False`` skips the wall-clock ones."""
    assert a.x.dtype == b.x.dtype and a.x.tobytes() == b.x.tobytes()
    for name in FIELDS:
        va, vb = getattr(a, name), getattr(b, name)
        if not timings and name in ("seconds", "second_seconds"):
            continue
        if name == "info" and not timings:
            va = {k: v for k, v in va.items() if "seconds" not in k}
            vb = {k: v for k, v in vb.items() if "seconds" not in k}
        if isinstance(va, float) and np.isnan(va):
            assert np.isnan(vb), name
        else:
            assert va == vb, name


@pytest.fixture
def problem():
    return bh.instances.make("certified", seed=0, m=20, n=60, k=3, complex=True)


def test_second_call_does_no_solve_and_returns_identical_bytes(tmp_path, problem):
    cache = TruthCache(tmp_path)
    first = bh.truth.basis_pursuit(problem, cache=cache)
    assert first.status == "certified" and cache.stores == 1
    before = _solves()
    second = bh.truth.basis_pursuit(problem, cache=cache)
    assert _solves() == before  # not one solver call
    assert cache.hits == 1
    _same(first, second)
    # a fresh cache object on the same folder (another process) sees it too
    third = bh.truth.basis_pursuit(problem, cache=str(tmp_path))
    assert _solves() == before
    _same(first, third)


def test_lasso_solves_only_the_missing_taus(tmp_path):
    p = bh.instances.make("gaussian", seed=1, m=20, n=60, k=3, beta=0.05)
    cache = TruthCache(tmp_path)
    taus = list(p.tau([0.05, 0.2, 0.5]))
    a = bh.truth.lasso(p, taus[:2], cache=cache)
    counts = bh.truth.solve_counts()
    b = bh.truth.lasso(p, taus, cache=cache)
    after = bh.truth.solve_counts()
    assert after["cvxpy-clarabel"] - counts["cvxpy-clarabel"] == 1  # only the new tau
    assert cache.hits == 2
    for x, y in zip(a, b[:2], strict=True):
        _same(x, y)


@pytest.mark.parametrize("damage", ["truncate", "garbage", "empty", "flip_x"])
def test_damaged_entry_is_recomputed_not_trusted(tmp_path, problem, damage):
    cache = TruthCache(tmp_path)
    first = bh.truth.basis_pursuit(problem, cache=cache)
    [path] = list(tmp_path.rglob("*.npz"))
    data = path.read_bytes()
    if damage == "truncate":
        path.write_bytes(data[: len(data) // 2])
    elif damage == "garbage":
        path.write_bytes(b"not a zip file at all")
    elif damage == "empty":
        path.write_bytes(b"")
    else:  # change a stored x without touching its checksum
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
        arrays["x"] = arrays["x"] * (1 + 1e-12)
        np.savez(path, **arrays)
    before = _solves()
    again = bh.truth.basis_pursuit(problem, cache=cache)
    assert _solves() > before  # recomputed
    assert cache.corrupt == 1
    _same(first, again, timings=False)  # a deterministic recomputation
    # ... and the rewritten entry is good again
    bh.truth.basis_pursuit(problem, cache=cache)
    assert cache.hits == 1


def test_entry_is_plain_npz_without_pickle(tmp_path, problem):
    cache = TruthCache(tmp_path)
    t = bh.truth.basis_pursuit(problem, cache=cache)
    [path] = list(tmp_path.rglob("*.npz"))
    with np.load(path, allow_pickle=False) as z:
        assert set(z.files) == {"x", "meta"}
        assert z["x"].dtype == np.complex128 and np.array_equal(z["x"], t.x)
        assert z["meta"].dtype.kind == "U"


def test_failed_write_leaves_no_entry_and_no_temporary(tmp_path, problem, monkeypatch):
    cache = TruthCache(tmp_path)

    def dies_mid_write(file, **arrays):
        file.write(b"PK\x03\x04 half a zip")
        raise KeyboardInterrupt  # a kill at the worst moment

    monkeypatch.setattr(np, "savez", dies_mid_write)
    with pytest.raises(KeyboardInterrupt):
        bh.truth.basis_pursuit(problem, cache=cache)
    assert not [p for p in tmp_path.rglob("*") if p.is_file()]
    monkeypatch.undo()
    t = bh.truth.basis_pursuit(problem, cache=cache)  # and the cache still works
    assert t.status == "certified" and cache.stores == 1


def test_timeouts_are_not_cached(tmp_path):
    p = bh.instances.make("gaussian", seed=0, m=60, n=200, k=5, beta=0.05)
    cache = TruthCache(tmp_path)
    t = bh.truth.basis_pursuit(p, time_limit=1e-4, cache=cache)
    assert t.status == "timeout"
    assert cache.stores == 0 and not list(tmp_path.rglob("*.npz"))


def test_key_depends_on_problem_kind_tau_and_settings(problem):
    s = bh.truth.TruthSettings()
    k = TruthCache.key(problem, "bp", None, s)
    other = bh.instances.make("certified", seed=1, m=20, n=60, k=3, complex=True)
    assert k != TruthCache.key(other, "bp", None, s)
    assert k != TruthCache.key(problem, "lasso", 0.1, s)
    assert TruthCache.key(problem, "lasso", 0.1, s) != TruthCache.key(problem, "lasso",
                                                                    np.nextafter(0.1, 1), s)
    assert k != TruthCache.key(problem, "bp", None, bh.truth.TruthSettings(tol=1e-8))
    # the time limit changes whether a solve finishes, not its answer
    assert k == TruthCache.key(problem, "bp", None, bh.truth.TruthSettings(time_limit=5.0))


def test_environment_variable_is_the_default_cache(tmp_path, problem, monkeypatch):
    monkeypatch.setenv(bh.truth.CACHE_ENV, str(tmp_path / "env-cache"))
    bh.truth.basis_pursuit(problem)
    assert list((tmp_path / "env-cache").rglob("*.npz"))
    before = _solves()
    bh.truth.basis_pursuit(problem)
    assert _solves() == before
    # cache=False ignores it
    bh.truth.basis_pursuit(problem, cache=False)
    assert _solves() > before


def test_no_cache_when_nothing_is_configured(problem):
    assert os.environ.get(bh.truth.CACHE_ENV) is None
    assert bh.truth.resolve_cache(None) is None
    before = _solves()
    bh.truth.basis_pursuit(problem)
    mid = _solves()
    bh.truth.basis_pursuit(problem)
    assert _solves() - mid == mid - before > 0


# -- keyed by the code ---------------------------------------------------------------------
_THIS_CODE = cache_module.code_identity()


def _other_code():
    return {**_THIS_CODE, "truth_source": "0" * 64}


def test_an_entry_written_by_other_code_is_not_served(tmp_path, problem, monkeypatch):
    """A truth made by an older (or newer) certificate is recomputed, not trusted."""
    with monkeypatch.context() as mp:
        mp.setattr(cache_module, "code_identity", _other_code)
        old = TruthCache(tmp_path)
        bh.truth.basis_pursuit(problem, cache=old)
        assert old.stores == 1
    [stale] = list(tmp_path.rglob("*.npz"))
    cache = TruthCache(tmp_path)
    before = _solves()
    t = bh.truth.basis_pursuit(problem, cache=cache)
    assert _solves() > before and cache.hits == 0 and cache.misses == 1
    assert t.status == "certified"
    # this code's entry sits beside the other code's, under another key
    assert len(list(tmp_path.rglob("*.npz"))) == 2 and stale.exists()


def test_an_entry_that_says_it_was_made_by_other_code_is_distrusted(tmp_path, problem):
    """Even under this code's key: the entry's own record of its code is checked."""
    cache = TruthCache(tmp_path)
    bh.truth.basis_pursuit(problem, cache=cache)
    [path] = list(tmp_path.rglob("*.npz"))
    with np.load(path, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    meta = json.loads(str(arrays["meta"][()]))
    assert meta["code"] == cache_module.code_identity()  # the entry says which code made it
    assert meta["code"]["benchharness"] == bh.__version__
    meta["code"] = _other_code()
    arrays["meta"] = np.array(json.dumps(meta))
    np.savez(path, **arrays)
    before = _solves()
    bh.truth.basis_pursuit(problem, cache=cache)
    assert _solves() > before and cache.corrupt == 1


def test_the_code_identity_follows_every_byte_of_the_truth_source(tmp_path, monkeypatch):
    package = Path(cache_module.__file__).resolve().parent.parent
    files = cache_module._source_files()
    names = {p.relative_to(package).as_posix() for p in files}
    assert {"truth/lasso_certificate.py", "truth/bp_certificate.py", "truth/verdict.py",
            "truth/cache.py", "truth/solvers/__init__.py", "linalg.py", "problem.py"} <= names
    copy = tmp_path / "benchharness"
    for p in files:
        (copy / p.relative_to(package)).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(p, copy / p.relative_to(package))
    monkeypatch.setattr(cache_module, "_PACKAGE", copy)
    here = cache_module.code_identity.__wrapped__()
    assert here == cache_module.code_identity()  # the copy is this code
    target = copy / "truth" / "lasso_certificate.py"
    target.write_text(target.read_text().replace("(1.0 - UNIQUE_MARGIN)", "(1.0 + UNIQUE_MARGIN)"))
    edited = cache_module.code_identity.__wrapped__()
    assert edited["truth_source"] != here["truth_source"]
    assert edited["benchharness"] == here["benchharness"]


def test_the_key_depends_on_the_code(problem, monkeypatch):
    s = bh.truth.TruthSettings()
    k = TruthCache.key(problem, "bp", None, s)
    monkeypatch.setattr(cache_module, "code_identity", _other_code)
    assert TruthCache.key(problem, "bp", None, s) != k
    monkeypatch.setattr(cache_module, "code_identity",
                        lambda: {"benchharness": "0.0.0", "truth_source": "x"})
    assert TruthCache.key(problem, "bp", None, s) != k
