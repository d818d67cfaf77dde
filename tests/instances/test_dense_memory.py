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
