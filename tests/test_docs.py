"""The README and docs/ hold up in a clone: links resolve, numbers and quotes match the code."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from benchharness.schema import RESULT_COLUMNS

ROOT = Path(__file__).resolve().parent.parent
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
#: ``[text](target)`` and ``![alt](target)``; the target up to a space or ")".
LINK = re.compile(r"\[[^\]]*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
#: a relative path quoted as code, e.g. ``../x/y.txt`` (a link in all but name)
CODE_PATH = re.compile(r"`(\.\.?/[^`\s]+)`")


def _targets(doc: Path) -> list[str]:
    text = doc.read_text(encoding="utf-8")
    return LINK.findall(text) + CODE_PATH.findall(text)


def _relative(target: str) -> bool:
    return not (re.match(r"^[a-z][a-z0-9+.-]*:", target, re.I) or target.startswith("#"))


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_relative_link_resolves_inside_the_repository(doc):
    broken = []
    for target in filter(_relative, _targets(doc)):
        path = target.split("#", 1)[0]
        if not path:
            continue
        resolved = (doc.parent / path).resolve()
        if not resolved.is_relative_to(ROOT) or "*" in path or not resolved.exists():
            broken.append(target)
    assert not broken, f"{doc.relative_to(ROOT)}: links that do not resolve in a clone: {broken}"


def test_link_pattern_finds_links_and_quoted_paths(tmp_path):
    doc = tmp_path / "d.md"
    doc.write_text("see [a](docs/a.md#x), ![f](fig.png) and `../shared/DESIGN.md`; "
                   "[w](https://example.org)\n", encoding="utf-8")
    assert _targets(doc) == ["docs/a.md#x", "fig.png", "https://example.org",
                             "../shared/DESIGN.md"]
    assert [t for t in _targets(doc) if _relative(t)] == ["docs/a.md#x", "fig.png",
                                                          "../shared/DESIGN.md"]


def test_docs_count_the_results_columns_right_if_at_all():
    """A stated column count drifts with every new column (compare.md said 59 at 61)."""
    for doc in DOCS:
        text = doc.read_text(encoding="utf-8")
        for n in re.findall(r"results table'?s? (?:has )?(\d+)(?: columns)?", text):
            assert int(n) == len(RESULT_COLUMNS), (doc.name, n)
        assert not re.search(r"results table's \d+\)", text), doc.name


def test_compare_doc_quotes_only_compare_tables_that_exist():
    """A ``[compare]`` example said to be "in cases/X.toml" is in that file."""
    text = (ROOT / "docs" / "compare.md").read_text(encoding="utf-8")
    for case in re.findall(r"in `cases/([\w-]+\.toml)`:\s*\n\s*```toml\n\[compare\]", text):
        assert "[compare]" in (ROOT / "cases" / case).read_text(encoding="utf-8"), case


def test_readme_gives_the_time_of_the_paper_case():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    paragraphs = [p for p in text.split("\n\n") if "run moscoso2012" in p]
    assert any(re.search(r"\d+ min", p) and "--jobs 2" in p for p in paragraphs), paragraphs


# -- the README's Python example runs as pasted (issue 15.3) ----------------------------------
def _readme_python() -> str:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    (block,) = re.findall(r"```python\n(.*?)```", text, re.S)
    return block


@pytest.mark.slow
def test_readme_python_example_runs_as_pasted(tmp_path, monkeypatch, small_case, capsys):
    """In a folder where `python -m benchharness run` has written a default run."""
    from benchharness.case import parse_case
    from benchharness.runner import run_case
    from benchharness.store import RunFolder

    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("BENCHHARNESS_CACHE", str(tmp_path / "cache"))
    case = parse_case(small_case, name="default", source="default.toml", base_dir=tmp_path)
    run_case(case, RunFolder(tmp_path / "reports" / "default-20260101T000000Z"))
    namespace: dict = {}
    exec(compile(_readme_python(), "README.md", "exec"), namespace)  # noqa: S102
    assert namespace["t"].status == "certified" and namespace["t"].x is not None
    assert namespace["tr"].iterations == 300
    assert "infeasible" in capsys.readouterr().out.splitlines()  # the noisy data's BP
    assert namespace["lt"][1].x is not None
    assert len(namespace["df"]) == 24


def test_cases_doc_states_gelma_alpha_as_the_code_takes_it():
    """GeLMA's limit is x_bp for every tau > 0 (DESIGN); alpha = 0.5 works."""
    import numpy as np

    import benchharness as bh

    text = (ROOT / "docs" / "cases.md").read_text(encoding="utf-8")
    assert not re.search(r"GeLMA takes alpha >= 1", text)
    assert "GeLMA takes any alpha > 0" in text
    rng = np.random.default_rng(0)
    A = rng.standard_normal((20, 50))
    x = np.zeros(50)
    x[[3, 17, 40]] = [1.0, -2.0, 0.5]
    p = bh.Problem(A, A @ x, x_true=x)
    tr = bh.solve(p, "gelma", alpha=0.5, max_iter=20000, tol=1e-10)
    assert np.max(np.abs(tr.x - x)) < 1e-6


#: an import statement of the package in a doc's code block (parenthesized over lines too)
IMPORT = re.compile(r"^[ \t]*(from benchharness[\w.]* import (?:\([^)]*\)|[^\n]*)"
                    r"|import benchharness[\w.]*(?: as \w+)?)", re.M)
#: a dotted name of the package quoted as code, e.g. ``benchharness.store.write_solution``
DOTTED = re.compile(r"`(benchharness(?:\.\w+)+)`")


def _resolve(dotted: str) -> object:
    """The object a dotted name means: the longest importable module, then attributes."""
    import importlib

    parts = dotted.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj: object = importlib.import_module(".".join(parts[:i]))
        except ModuleNotFoundError:
            continue
        for attr in parts[i:]:
            obj = getattr(obj, attr)
        return obj
    raise ModuleNotFoundError(dotted)


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_package_name_a_doc_quotes_exists(doc):
    """Renamed modules keep the names the docs give working: each import statement of a
    code block runs, and each quoted dotted name resolves."""
    text = doc.read_text(encoding="utf-8")
    for statement in IMPORT.findall(text):
        exec(compile(statement.strip(), str(doc), "exec"), {})  # noqa: S102
    for dotted in DOTTED.findall(text):
        assert _resolve(dotted) is not None, dotted


def test_import_pattern_reads_a_parenthesized_import():
    text = "```python\nfrom benchharness.compare import (compare,\n    read_run)\n```\n"
    assert IMPORT.findall(text) == ["from benchharness.compare import (compare,\n    read_run)"]
    assert DOTTED.findall("see `benchharness.store.write_solution`") == [
        "benchharness.store.write_solution"]
