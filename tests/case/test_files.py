"""case.files: finding and reading case files; the shipped cases and the documented example."""

import re
from pathlib import Path

import numpy as np
import pytest

from benchharness.case import find_case, load_case
from benchharness.errors import InvalidCase

from .conftest import ROOT, parse_text


def test_relative_paths_are_taken_from_the_case_folder(tmp_path):
    data = tmp_path / "data"
    data.mkdir()
    rng = np.random.default_rng(0)
    A = rng.standard_normal((5, 12))
    x = np.zeros(12)
    x[3] = 1.0
    np.savez(data / "p.npz", A=A, y=A @ x, x_true=x)
    case_file = tmp_path / "cases" / "mine.toml"
    case_file.parent.mkdir()
    case_file.write_text("""
    [truth]
    cache = "../cache"
    [[instances]]
    family = "from_file"
    path = "../data/p.npz"
    [algorithms.gelma]
    alpha = 2
    """)
    case = load_case(case_file)
    assert case.name == "mine"
    spec = case.cells()[0].instance
    assert spec.name == "from_file[path=../data/p.npz]"  # as written: ids do not move
    assert Path(spec.call_params()["path"]).resolve() == (data / "p.npz").resolve()
    assert spec.make(seed=0, beta=0.0).n == 12
    assert Path(case.truth.cache).resolve() == (tmp_path / "cache").resolve()


def test_find_case(tmp_path, monkeypatch):
    (tmp_path / "cases").mkdir()
    (tmp_path / "cases" / "here.toml").write_text("")
    (tmp_path / "x.toml").write_text("")
    assert find_case("here", cwd=tmp_path) == tmp_path / "cases" / "here.toml"
    assert find_case("x.toml", cwd=tmp_path) == tmp_path / "x.toml"
    # Names not in ./cases come from the source checkout's cases/ folder.
    assert find_case("smoke", cwd=tmp_path) == ROOT / "cases" / "smoke.toml"
    assert find_case(None, cwd=tmp_path) == ROOT / "cases" / "default.toml"
    with pytest.raises(InvalidCase, match="no case named 'nope'.*known cases: .*here"):
        find_case("nope", cwd=tmp_path)
    with pytest.raises(InvalidCase, match="missing.toml: no such case file"):
        find_case("missing.toml", cwd=tmp_path)


@pytest.mark.parametrize("name", ["default", "smoke", "scale"])
def test_shipped_cases_are_valid(name):
    case = load_case(ROOT / "cases" / f"{name}.toml")
    assert {g.name for g in case.algorithms} >= {"gelma", "ista", "fista"}
    assert len(case.cells()) > 0


def test_default_case_covers_array_imaging_and_another_family():
    case = load_case(ROOT / "cases" / "default.toml")
    families = {s.family for s in case.instance_specs}
    assert "array_imaging" in families and len(families) >= 2


def test_the_documented_example_is_a_valid_case():
    text = (ROOT / "docs" / "cases.md").read_text()
    example = re.search(r"## A commented example\n\n```toml\n(.*?)```", text, re.S).group(1)
    case = parse_text(example)
    assert {g.name for g in case.algorithms} == {"gelma", "fista", "ista", "gelma_small_step",
                                                 "gelma_steps"}
    # gaussian: 2 sizes x 2 betas x 2 seeds, all 9 cells (gelma_steps: a sweep of 2);
    # array imaging: 2 betas, GeLMA only.
    assert len(case.cells()) == 2 * 2 * 2 * (2 + 2 + 2 + 1 + 2) + 1 * 2 * 1 * 2
