"""A dense instance that cannot fit in memory is refused in one line, before it is built."""

import pytest

from benchharness import instances
from benchharness.case import parse_case
from benchharness.errors import InvalidCase, InvalidParameter
from benchharness.instances import _common

HUGE = dict(m=200_000, n=800_000)  # 1.16 TiB of float64: the example


def test_make_refuses_a_matrix_larger_than_memory():
    with pytest.raises(InvalidParameter) as exc:
        instances.make("gaussian", **HUGE)
    msg = str(exc.value)
    assert "family 'gaussian' with m = 200000, n = 800000 needs 1.16 TiB" in msg
    assert "partial_dct" in msg and "sparco" in msg and "\n" not in msg


@pytest.mark.parametrize("family, params, nbytes", [
    ("gaussian", dict(m=10, n=20), 1600),
    ("gaussian", dict(m=10, n=20, complex=True), 3200),
    ("bernoulli", dict(m=3, n=5), 120),
    ("certified", dict(m=10, n=20), 1600),
    ("certified", dict(m=10, n=20, matrix="partial_dct"), None),
    ("certified_lasso", dict(m=10, n=20, matrix="partial_dct"), None),
    ("partial_dct", dict(m=10, n=20), None),
    ("sparco", dict(problem=12), None),
])
def test_dense_bytes_by_family(family, params, nbytes):
    assert _common.dense_matrix_bytes(family, params) == nbytes


def test_the_limit_is_twice_the_matrix_against_available_memory(monkeypatch):
    monkeypatch.setattr(_common, "available_memory", lambda: 2 * 100 * 400 * 8)
    instances.make("gaussian", m=100, n=400, k=5)  # exactly at the limit: built
    with pytest.raises(InvalidParameter, match=r"m = 100, n = 401 needs 313 KiB .* more "
                                               r"than the 625 KiB of memory available"):
        instances.make("gaussian", m=100, n=401, k=5)
    with pytest.raises(InvalidParameter, match="complex128"):
        instances.make("gaussian", m=100, n=400, k=5, complex=True)


def test_family_defaults_count(monkeypatch):
    monkeypatch.setattr(_common, "available_memory", lambda: 1000)
    with pytest.raises(InvalidParameter, match=r"m = 100, n = 400"):  # gaussian's defaults
        instances.make("gaussian")


def test_case_load_refuses_it_naming_the_table():
    text = f"""
[[instances]]
family = "gaussian"
k = 8
sweep = {{ "m, n" = [[60, 200], [{HUGE['m']}, {HUGE['n']}]] }}

[algorithms.gelma]
alpha = [2]
"""
    with pytest.raises(InvalidCase, match=r"mine.toml: instances\[0\]: family 'gaussian' "
                                          r"with m = 200000, n = 800000 needs 1.16 TiB"):
        parse_case(text, name="mine", source="mine.toml", base_dir=".")


@pytest.mark.parametrize("params", [
    dict(m=True, n=20), dict(m=10, n=False), dict(m=10.0, n=20), dict(m=10, n="20"),
    dict(m=0, n=20), dict(m=10, n=0), dict(n=20), dict(m=10)])
def test_a_bad_size_counts_no_dense_bytes_and_is_left_to_the_family(params):
    assert _common.dense_matrix_bytes("gaussian", params) is None


def test_available_memory_is_the_kernels_mem_available():
    """On Linux: MemAvailable of /proc/meminfo (in KiB), read here independently."""
    with open("/proc/meminfo", encoding="ascii") as fh:
        kib = next(int(line.split()[1]) for line in fh if line.startswith("MemAvailable:"))
    # memory moves between the two reads: within 5 % (a factor 1024 off is far outside)
    assert _common.available_memory() == pytest.approx(kib * 1024, rel=0.05)


def test_the_limit_message_in_full(monkeypatch):
    """Sizes in B, KiB, MiB, GiB and TiB with three significant digits."""
    monkeypatch.setattr(_common, "available_memory", lambda: 1000)
    with pytest.raises(InvalidParameter) as info:
        _common.check_dense_fits("bernoulli", dict(m=20, n=40, complex=True))
    assert str(info.value) == (
        "family 'bernoulli' with m = 20, n = 40 needs 12.5 KiB for its dense complex128 "
        "matrix (about twice that while building it), more than the 1000 B of memory "
        f"available; the matrix-free families serve that size: {_common.MATRIX_FREE}")
    assert [_common._size(b) for b in (1023, 1024, 3 * 2**20, 5 * 2**30, 7 * 2**40,
                                       2**60)] == [
        "1023 B", "1 KiB", "3 MiB", "5 GiB", "7 TiB", "1.05e+06 TiB"]
    monkeypatch.setattr(_common, "available_memory", lambda: None)  # the system says nothing
    _common.check_dense_fits("gaussian", HUGE)
    monkeypatch.setattr(_common, "available_memory", lambda: 2 * 6400 - 1)
    with pytest.raises(InvalidParameter):
        _common.check_dense_fits("gaussian", dict(m=20, n=40))
    monkeypatch.setattr(_common, "available_memory", lambda: 2 * 6400)
    _common.check_dense_fits("gaussian", dict(m=20, n=40))


def test_dense_bytes_of_a_single_row_or_column():
    assert _common.dense_matrix_bytes("gaussian", dict(m=1, n=20)) == 160
    assert _common.dense_matrix_bytes("gaussian", dict(m=20, n=1)) == 160


def test_available_memory_reads_mem_available_and_falls_back_to_free_pages(monkeypatch,
                                                                          tmp_path):
    """MemAvailable in KiB when the kernel gives it; else free pages times the page size."""
    meminfo = tmp_path / "meminfo"
    pages = {"SC_AVPHYS_PAGES": 10, "SC_PAGE_SIZE": 4096}
    monkeypatch.setattr(_common, "open", lambda path, **kw: open(meminfo, **kw), raising=False)
    monkeypatch.setattr(_common.os, "sysconf", lambda name: pages[name])
    meminfo.write_text("MemTotal:       2000 kB\nMemAvailable:    123 kB\n")
    assert _common.available_memory() == 123 * 1024
    meminfo.write_text("MemTotal:       2000 kB\n")  # an old kernel
    assert _common.available_memory() == 10 * 4096


def test_the_limit_message_names_a_real_matrix_float64(monkeypatch):
    monkeypatch.setattr(_common, "available_memory", lambda: 1000)
    with pytest.raises(InvalidParameter, match="needs 6.25 KiB for its dense float64 matrix"):
        _common.check_dense_fits("gaussian", dict(m=20, n=40))
