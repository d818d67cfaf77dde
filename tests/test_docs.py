"""The README and docs/ hold up in a clone: links resolve, numbers and quotes match the code."""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest

from benchharness.schema import RESULT_COLUMNS

from .tolerances import TOL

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


def test_readme_gives_the_measured_time_of_the_paper_case():
    """A wall time is a measurement with its conditions, the same in the README and in
    docs/moscoso2012.md (not "about 3 min" where 335 s was measured)."""
    text = _flat(ROOT / "README.md")
    [quoted] = re.findall(r"--jobs 2` runs them on both cores: (\d+) s measured on a quiet "
                          r"2-core machine", text)
    assert f"took {quoted} s on a quiet 2-core machine" in _flat(ROOT / "docs" / "moscoso2012.md")


# -- the README's Python example runs as pasted (issue 15.3) ----------------------------------
def _readme_python() -> str:
    """The README's first Python example (From Python), the one run against a run folder."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    return re.findall(r"```python\n(.*?)```", text, re.S)[0]


def test_readme_own_method_example_runs_as_pasted():
    """The bh.method example of "Your own method": ten lines of ISTA, judged."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    (block,) = [b for b in blocks if "@bh.method" in b]
    namespace: dict = {}
    exec(compile(block, "README.md", "exec"), namespace)  # noqa: S102
    t = namespace["t"]
    assert t.status == "converged" and t.products == 2 * t.iterations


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
#: a dotted name of the package quoted as code, e.g. ``benchharness.store.write_solution``,
#: ``bh.truth.bpdn`` or a call ``bh.instances.make("gaussian")``
DOTTED = re.compile(r"`((?:benchharness|bh)(?:\.\w+)+)(?:`|\()")


def _resolve(dotted: str) -> object:
    """The object a dotted name means (``bh`` is the package): the longest importable
    module, then attributes."""
    import importlib

    parts = dotted.split(".")
    if parts[0] == "bh":
        parts[0] = "benchharness"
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
    assert DOTTED.findall('`bh.truth.bpdn` and `bh.instances.make("x")`, not `bhx.y`') == [
        "bh.truth.bpdn", "bh.instances.make"]


def test_a_dotted_name_of_bh_resolves_in_the_package():
    import benchharness as bh

    assert _resolve("bh.truth.bpdn") is bh.truth.bpdn
    with pytest.raises(AttributeError):
        _resolve("bh.truth.no_such_name")


#: a class, exception or constant quoted as code, alone or with an attribute:
#: ``TruthSettings``, ``Truth.info``, ``DENSE_LIMIT``
NAME = re.compile(r"`([A-Z][A-Za-z0-9_]*)((?:\.\w+)*)(?:`|\()")
#: names quoted as code that are not the package's: other libraries' and placeholders
OUTSIDE = {
    "A_S", "A_W", "Re", "BASELINE", "CASE", "KEY", "RUN",  # maths, placeholders of commands
    "BENCHHARNESS_CACHE", "OPENBLAS_NUM_THREADS", "PYTHONPATH",  # environment variables
    "ConvergenceWarning", "Lasso", "LassoLars",  # scikit-learn
    "LinearOperator", "LocalCluster", "NumericalError", "Parameter",  # scipy, dask, Clarabel, CVXPY
    "Int64", "MATLAB_sparse",  # a pandas dtype, an HDF5 attribute of MATLAB's v7.3 files
    "False", "None", "True",
}


def _package_names() -> dict[str, list[object]]:
    """Every name the package's modules define, with the objects it names."""
    import importlib
    import pkgutil

    import benchharness

    names: dict[str, list[object]] = {}
    for info in pkgutil.walk_packages(benchharness.__path__, "benchharness."):
        if info.name.endswith("__main__"):
            continue
        for key, value in vars(importlib.import_module(info.name)).items():
            names.setdefault(key, []).append(value)
    return names


def _has_attrs(obj: object, attrs: list[str]) -> bool:
    """``obj.a.b`` exists; a dataclass field without a default counts (``Truth.x``)."""
    for a in attrs:
        if a in getattr(obj, "__dataclass_fields__", {}) and not hasattr(obj, a):
            return True
        try:
            obj = getattr(obj, a)
        except AttributeError:
            return False
    return True


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_class_and_constant_a_doc_quotes_exists(doc):
    """A renamed class (``TruthOptions`` -> ``TruthTable``) or constant leaves its old
    name in the docs; quoted as code, every such name is the package's (or OUTSIDE)."""
    names = _package_names()
    missing = []
    for head, rest in NAME.findall(doc.read_text(encoding="utf-8")):
        if head in OUTSIDE or len(head) == 1:  # a single letter is maths: `A`, `W`
            continue
        attrs = [a for a in rest.split(".") if a]
        if not any(_has_attrs(obj, attrs) for obj in names.get(head, [])):
            missing.append(head + rest)
    assert not missing, f"{doc.relative_to(ROOT)} quotes names the package lacks: {missing}"


def test_every_info_key_a_doc_quotes_is_written_by_the_code():
    """``info["working_set_end"]`` in a doc is a key some truth sets (``"working_set_end"``
    or ``working_set_end=`` in the package's source)."""
    source = "\n".join(p.read_text(encoding="utf-8")
                       for p in (ROOT / "benchharness").rglob("*.py"))
    missing = sorted({(doc.name, key) for doc in DOCS
                      for key in re.findall(r'info\["(\w+)"\]', doc.read_text(encoding="utf-8"))
                      if f'"{key}"' not in source and f"{key}=" not in source})
    assert not missing, missing


def test_name_pattern_reads_classes_attributes_and_constants():
    text = "`Truth.info`, `DENSE_LIMIT`, `TruthSettings(tol=1)`, `x`, `A x = y`"
    assert NAME.findall(text) == [("Truth", ".info"), ("DENSE_LIMIT", ""),
                                  ("TruthSettings", "")]
    assert _has_attrs(object, ["__doc__"]) and not _has_attrs(object, ["no_such_name"])
    names = _package_names()
    assert "TruthTable" in names and "TruthOptions" not in names  # the rename it would catch
    assert any(_has_attrs(t, ["x"]) for t in names["Truth"])  # a field without a default


# -- checkable facts of the docs, held to the code ---------------------------------------------
def _flat(path: Path) -> str:
    """A doc's text with every run of whitespace one space (facts wrap across lines)."""
    return " ".join(path.read_text(encoding="utf-8").split())


def _section(path: Path, title: str) -> str:
    text = path.read_text(encoding="utf-8")
    start = text.index(title)
    end = text.find("\n## ", start + len(title))
    return text[start:] if end < 0 else text[start:end]


def test_compare_doc_lists_every_baseline_column_and_counts_them():
    from benchharness.compare.baseline import BASELINE_COLUMNS, ITER_COLUMNS

    section = _section(ROOT / "docs" / "compare.md", "## The baseline file")
    listed = []
    for cell in re.findall(r"^\| (`[^|]+`) \|", section, re.M):
        if "…" in cell:  # `iters_own_1e-02` … `iters_own_1e-08`: every epsilon between
            first, last = re.findall(r"`([^`]+)`", cell)
            assert (first, last) == (ITER_COLUMNS[0], ITER_COLUMNS[-1])
            listed += ITER_COLUMNS
        else:
            listed += [c.strip() for c in cell.strip("`").split(",")]
    assert sorted(listed) == sorted(BASELINE_COLUMNS)
    [count] = re.findall(r"\((\d+) columns, not every column", " ".join(section.split()))
    assert int(count) == len(BASELINE_COLUMNS) == 20


def _package_modules() -> dict[str, list[str]]:
    import pkgutil

    import benchharness

    names: dict[str, list[str]] = {}
    for info in pkgutil.walk_packages(benchharness.__path__, "benchharness."):
        names.setdefault(info.name.rsplit(".", 1)[1], []).append(info.name)
    return names


def _has(module_name: str, attrs: list[str]) -> bool:
    """``module.a.b`` exists, or ``a`` is an attribute of one of the module's classes (a
    doc's ``batch.live`` means a ``TauBatch``'s method)."""
    import importlib
    import inspect

    module = importlib.import_module(module_name)
    owners = [module] + [c for _, c in inspect.getmembers(module, inspect.isclass)
                         if c.__module__ == module_name]
    for owner in owners:
        obj: object = owner
        try:
            for a in attrs:
                obj = getattr(obj, a)
        except AttributeError:
            continue
        return True
    return False


#: ``module.attr`` quoted as code (``compare.gate.Finding``, ``bp_truth.SVD_WORK``, ``f(x)``)
MODULE_ATTR = re.compile(r"`((?:[a-z_]\w*\.)+[A-Za-z_]\w*)(?:\(|`)")
FILE_SUFFIX = re.compile(r"\.(md|py|csv|parquet|json|npy|npz|png|tex|toml|html|txt|xml|yml)$")


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_module_attribute_a_doc_quotes_exists(doc):
    """``compare.Finding`` named a class that ``benchharness.compare`` does not export."""
    modules = _package_modules()
    missing = []
    for name in MODULE_ATTR.findall(doc.read_text(encoding="utf-8")):
        head, *attrs = name.split(".")
        if head in ("benchharness", "bh") or head not in modules or FILE_SUFFIX.search(name):
            continue
        if not any(_has(full, attrs) for full in modules[head]):
            missing.append(name)
    assert not missing, f"{doc.relative_to(ROOT)} quotes names the package lacks: {missing}"


#: a repository file quoted as code: ``tests/reproduce/test_moscoso2012.py``, ``cases/x.toml``
REPO_PATH = re.compile(r"`((?:tests|benchharness|benchmarks|cases|examples|docs|\.ci)/[\w./-]+)`")


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_repository_file_a_doc_quotes_exists(doc):
    """docs/moscoso2012.md named ``tests/test_moscoso2012.py`` after it had moved."""
    text = doc.read_text(encoding="utf-8")
    paths = [p for p in REPO_PATH.findall(text) if "NAME" not in p]
    # paths inside the package quoted from its root (``truth/verdict.py``), except the
    # paragraph that lists the names modules had before they were renamed
    current = "\n\n".join(p for p in text.split("\n\n") if not p.startswith("Older notes"))
    inner = re.findall(r"`((?:truth|algorithms|instances|compare|runner|commands|reproduce)/"
                       r"[\w/]+\.py)`", current)
    missing = [p for p in paths if not (ROOT / p).exists()]
    missing += [p for p in inner if not (ROOT / "benchharness" / p).exists()]
    assert not missing, f"{doc.relative_to(ROOT)} quotes files that do not exist: {missing}"


def _facts():
    from benchharness.compare import Thresholds
    from benchharness.linalg import FEASIBILITY_RTOL, RANK_RTOL
    from benchharness.truth import (
        bp_one_point,
        bp_truth,
        bp_whole,
        bpdn_program,
        column_generation,
        settings,
    )

    truth, cases, compare_doc = "docs/truth.md", "docs/cases.md", "docs/compare.md"
    t = Thresholds()
    facts = [
        (truth, r"`DENSE_LIMIT` = (\S+) entries", settings.DENSE_LIMIT),
        (truth, r"`MAX_BLOCK_ENTRIES` = (\S+) entries", settings.MAX_BLOCK_ENTRIES),
        (truth, r"computed when `m² n ≤ (\S+)` \(`bp_truth.SVD_WORK`\)", bp_truth.SVD_WORK),
        (truth, r"restricted solves at (\S+) \(`column_generation.LOOSE_TOL`\)",
         column_generation.LOOSE_TOL),
        (truth, r"`\|a_j\^\* w\| ≤ 1 \+ (\S+)`", column_generation.PRICE_TOL),
        (truth, r"`AGREE_RTOL` \((\S+) real,", settings.AGREE_RTOL),
        (truth, r"`AGREE_RTOL` \(\S+ real, (\S+) complex\)", settings.AGREE_RTOL_COMPLEX),
        (truth, r"default (\d+) s per solver call", settings.DEFAULT_TIME_LIMIT),
        (truth, r"CVXPY \+ Clarabel at tolerance (\S+);", settings.DEFAULT_TOL),
        (truth, r"`\|\|A\^\* w\|\|_∞ ≤ 1 \+ (\S+)`", settings.CERT_TOL),
        (truth, r"at most `1 − (\S+)` \(`settings.UNIQUE_MARGIN`\)", settings.UNIQUE_MARGIN),
        (truth, r"singular vectors above `(\S+) · σ₁`", RANK_RTOL),
        (truth, r"a W of at least (\d+) columns \(`bp_one_point.ONE_POINT_FROM`\)",
         bp_one_point.ONE_POINT_FROM),
        (truth, r"`2\^(\d+) ≤ m n ≤ \S+` \(`WHOLE_MIN_ENTRIES`",
         math.log2(bp_whole.WHOLE_MIN_ENTRIES)),
        (truth, r"`\|a_j\^\* w\| ≥ 1 − (\S+)` \(`bp_truth.SECOND_BAND`", bp_truth.SECOND_BAND),
        (truth, r"Once B has (\d+)² entries or more \(`bpdn_program.FIRST_ORDER_FROM`\)",
         math.sqrt(bpdn_program.FIRST_ORDER_FROM)),
        (cases, r"`time_limit` \(seconds > 0, default (\d+)\)", settings.DEFAULT_TIME_LIMIT),
    ]
    for key, option in (("err_factor", "--err-factor"), ("err_floor", "--err-floor"),
                        ("iter_share", "--iter-share"), ("iter_slack", "--iter-slack"),
                        ("time_floor", "--time-floor")):
        facts.append((compare_doc, rf"\| `{key}` \| `{option}` \| ([\d.e-]+)", getattr(t, key)))
    assert FEASIBILITY_RTOL == 1e-6  # the rule's tolerance, tested on both sides in test_linalg
    return facts


FACTS = _facts()


@pytest.mark.parametrize(("doc", "pattern", "value"), FACTS,
                         ids=[f"{d}:{v:g}" for d, _, v in FACTS])
def test_docs_quote_each_constant_at_its_value(doc, pattern, value):
    found = re.findall(pattern, _flat(ROOT / doc))
    assert len(found) == 1, (doc, pattern, found)
    assert float(found[0]) == pytest.approx(value, rel=TOL["ulp"]), (doc, pattern)


def test_cases_doc_gives_the_top_level_defaults_of_the_case_schema():
    from benchharness.case.schema import CaseModel as _CaseModel

    rows = dict(re.findall(r"^\| `(\w+)` \| [^|]+ \| `([^`]*)` \|",
                           _section(ROOT / "docs" / "cases.md", "## Keys"), re.M))
    fields = _CaseModel.model_fields
    assert set(rows) == {"description", "seeds", "beta", "max_iter", "tol", "support_threshold",
                         "solved_threshold"}
    assert rows.pop("description") == '""' and fields["description"].default == ""
    assert rows.pop("seeds") == "1" and fields["seeds"].default == (0,)  # a count: seed 0
    for key, shown in rows.items():
        default = fields[key].default
        assert float(shown) == pytest.approx(float(default[0] if isinstance(default, tuple)
                                                   else default), rel=TOL["ulp"]), key


def test_cell_id_docs_list_what_the_id_hashes():
    """docs/results.md left ``tol`` out of the cell id's inputs, and both docs left out
    sigma, which the id hashes on the cells that have one."""
    import inspect

    from benchharness.case import Cell

    source = inspect.getsource(Cell.cell_id.func)
    hashed = re.findall(r'^\s*"(\w+)":', source, re.M)
    assert hashed == ["family", "params", "seed", "beta", "algorithm", "alpha", "settings",
                      "max_iter", "tol"]
    assert 'identity["sigma"] = self.sigma' in source  # only where the cell has one
    row = next(line for line in (ROOT / "docs" / "results.md").read_text().splitlines()
               if line.startswith("| `cell_id` |"))
    words = {"beta": "β", "alpha": "α", "max_iter": "`max_iter`", "tol": "`tol`", "sigma": "σ"}
    for key in [*hashed, "sigma"]:
        assert words.get(key, key) in row, key
    listed = re.search(r"canonical JSON \(sorted keys\) of\s+(.*?)\n\n",
                       (ROOT / "docs" / "cases.md").read_text(), re.S).group(1)
    assert "max_iter, tol, and sigma on a cell that has one" in re.sub(r"\s+", " ", listed)
    for key in ("family", "seed", "beta", "algorithm", "alpha", "settings", "max_iter", "tol"):
        assert key in listed, key


def test_the_default_case_counts_its_cells_and_truths_as_the_docs_say():
    from benchharness.case import load_case
    from benchharness.runner.planning import plan

    the_plan = plan(load_case(ROOT / "cases" / "default.toml"))
    cells = len(the_plan.cells)
    truths = len(the_plan.problems) + sum(len(p.lasso_alphas) + len(p.sigmas)
                                          for p in the_plan.problems)
    assert (cells, truths) == (50, 19)
    assert f"`run default` ({cells} cells, {truths} truths)" in _flat(ROOT / "docs" / "truth.md")
    comments = " ".join(line.lstrip("# ") for line in
                        (ROOT / "cases" / "default.toml").read_text().splitlines())
    assert f"{cells} cells, {truths} exact truths" in " ".join(comments.split())
    assert f"a few α and β: {cells} cells" in _flat(ROOT / "README.md")


def test_no_doc_names_the_old_cache_folder_or_the_warning_noisy_data_never_give():
    for doc in DOCS:
        text = _flat(doc)
        assert ".benchharness-cache" not in text, doc.name
        assert "warn that BP is infeasible" not in text, doc.name
    cache = _section(ROOT / "docs" / "truth.md", "## The cache")
    assert "benchharness's version" in cache and "`runner.user_cache_dir`" in cache


def test_noisy_family_data_warn_of_rank_deficiency_not_of_infeasibility():
    """What the README says of its noisy example: the imaging matrix warns that it is
    rank-deficient; nothing warns that BP is infeasible (that is the truth's status)."""
    import warnings

    import benchharness as bh
    from benchharness.errors import BasisPursuitWarning
    from benchharness.problem import RankDeficiencyWarning

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        p = bh.instances.make("array_imaging", seed=0, beta=0.05)
    kinds = {w.category for w in caught}
    assert RankDeficiencyWarning in kinds and BasisPursuitWarning not in kinds
    assert p.bp_infeasible is None  # judged on the noise-free b, which is in the range


def test_moscoso_doc_quotes_the_step_grid_of_the_algorithms_doc():
    """docs/moscoso2012.md quoted 428 and 171 where the table has 216 and 177."""
    table = (ROOT / "docs" / "algorithms.md").read_text(encoding="utf-8")

    def row(alpha):
        m = re.search(rf"^\| imaging h=1 raw \| {alpha} \| (\d+) \([^)]*\) \| \d+ \| "
                      rf"(\d+) \(([\d.]+), ([\d.]+)\)", table, re.M)
        return m.groups()

    default2, best2, dt2, s2 = row(2)
    default20, best20, _, _ = row(20)
    text = _flat(ROOT / "docs" / "moscoso2012.md")
    assert (f"α = 2: {best2} iterations (Δt = {dt2}, s = {s2}), α = 20: {best20}, against the "
            f"default's {default2} and {default20} there") in text
    assert f"α = 2 reaches 10⁻⁶ in {default2} iterations and α = 20 in {default20}" in text


# -- commands the docs give must run -------------------------------------------------------
def _helps() -> dict[str, str]:
    """Every ``--help`` text of the command line, and the reproduction's."""
    from benchharness.cli import build_parser

    parser = build_parser()
    texts = {"": parser.format_help()}
    sub = next(a for a in parser._actions if a.dest == "command")
    for name, p in sub.choices.items():  # type: ignore[union-attr]
        texts[name] = p.format_help()
    return texts


def test_every_help_is_plain_text():
    """``--help`` showed ``python -m benchharness COMMAND ...`` with its RST backquotes."""
    for name, text in _helps().items():
        assert "`" not in text and ":func:" not in text, (name, text)


def test_the_reproduction_answers_help_and_refuses_a_missing_folder_in_one_line(capsys):
    from benchharness.reproduce import moscoso2012

    with pytest.raises(SystemExit) as exc:
        moscoso2012.main(["--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: python -m benchharness.reproduce.moscoso2012")
    assert "RUN_DIR" in out
    assert moscoso2012.main(["/nonexistent/run"]) == 2
    assert capsys.readouterr().err.strip().splitlines() == [
        "error: /nonexistent/run: no such run folder"]


def test_list_prints_plain_text(capsys):
    from benchharness.cli import main

    assert main(["list"]) == 0
    assert "`" not in capsys.readouterr().out


#: a command line a doc gives, inline or in a block, up to a quote or a comment
COMMAND = re.compile(r"python (?:-m benchharness(?![\w.])|benchmarks/\w+\.py)[^`#\n]*")
#: an option of a command line (not a word-internal dash: `run-dir`)
OPTION = re.compile(r"(?<![\w-])(--[a-z][\w-]*)")


def _offers(text: str, option: str) -> bool:
    """``option`` is in a help text or a script's source as a whole word (``--job`` is
    not ``--jobs``)."""
    return re.search(rf"(?<![\w-]){re.escape(option)}(?![\w-])", text) is not None


def test_readme_usage_gives_only_options_the_commands_have():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    block = re.search(r"## Using it\n\n```\n(.*?)```", text, re.S).group(1)
    helps = _helps()
    command = None
    for line in block.splitlines():
        m = re.match(r"python -m benchharness (\w+)", line)
        if m:
            command = m.group(1)
            assert command in helps, command
        for option in re.findall(r"(--[\w-]+)", line.split("#")[0]):
            assert command is not None and _offers(helps[command], option), (command, option)


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_command_a_doc_gives_has_the_options_it_shows(doc):
    """``python -m benchharness COMMAND --opt`` names a command with that option;
    ``python benchmarks/X.py --opt`` a script that exists and defines it."""
    helps = _helps()
    wrong = []
    for line in COMMAND.findall(doc.read_text(encoding="utf-8")):
        words, options = line.split(), OPTION.findall(line)
        if words[1] == "-m":
            command = words[3] if len(words) > 3 else ""
            if command not in helps:
                wrong.append(line)
            else:
                wrong += [f"{line}: {o}" for o in options if not _offers(helps[command], o)]
            continue
        script = ROOT / words[1]
        if not script.exists():
            wrong.append(line)
        else:
            source = script.read_text(encoding="utf-8")
            wrong += [f"{line}: {o}" for o in options if f'"{o}"' not in source]  # argparse's
    assert not wrong, f"{doc.relative_to(ROOT)} gives commands the code lacks: {wrong}"


def test_command_pattern_reads_commands_and_their_options():
    text = ("`python -m benchharness run peers --jobs 2` and\n"
            "    python benchmarks/bench_truth.py --scale   # the scale rows\n")
    assert COMMAND.findall(text) == ["python -m benchharness run peers --jobs 2",
                                     "python benchmarks/bench_truth.py --scale   "]
    assert OPTION.findall("run --jobs 2 --dask local reports/run-dir") == ["--jobs", "--dask"]
    assert COMMAND.findall("`python -m benchharness.reproduce.moscoso2012 RUN`") == []
    assert _offers("[--jobs N]", "--jobs") and not _offers("[--jobs N]", "--job")


def test_readme_names_every_shipped_case():
    """The README's list of the names ``CASE`` may take left out ``sparco``."""
    [listed] = re.findall(r"`CASE` is a name in `cases/` \(([^)]*)\)", _flat(ROOT / "README.md"))
    assert sorted(re.findall(r"`([\w-]+)`", listed)) == sorted(
        p.stem for p in (ROOT / "cases").glob("*.toml"))


def test_cases_doc_error_examples_are_the_messages_the_code_gives():
    from benchharness.case import parse_case
    from benchharness.errors import BenchharnessError

    bad = {
        "algorithms.fsta": '[[instances]]\nfamily = "gaussian"\n[algorithms.fsta]\nalpha = 0.1\n',
        "instances[1].m": ('[[instances]]\nfamily = "gaussian"\n[[instances]]\nfamily = '
                           '"gaussian"\nm = "100"\n[algorithms.gelma]\nalpha = 2\n'),
        "beta": 'beta = -0.1\n[[instances]]\nfamily = "gaussian"\n[algorithms.gelma]\nalpha = 2\n',
        "malformed": '[[instances]]\nfamily = "gaussian"\nm 100\n',
    }
    section = _section(ROOT / "docs" / "cases.md", "## Errors")
    examples = re.findall(r"^error: (.*)$", section, re.M)
    assert len(examples) == len(bad)
    for example, text in zip(examples, bad.values(), strict=True):
        with pytest.raises(BenchharnessError) as exc:
            parse_case(text, name="mine", source="cases/mine.toml", base_dir=ROOT)
        message = str(exc.value)
        if example.endswith(", ..."):
            assert message.startswith(example[:-len(", ...")]), (example, message)
        elif "(at line" in example:  # the position depends on the text the example had
            assert message.split(" (at line")[0] == example.split(" (at line")[0]
        else:
            assert message == example


def test_the_mutation_command_is_configured_on_files_that_exist():
    import tomllib

    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["mutmut"]
    for path in config["only_mutate"] + config["pytest_add_cli_args_test_selection"]:
        assert (ROOT / path).exists(), path
    assert any(dep.startswith("mutmut>=")
               for dep in tomllib.loads((ROOT / "pyproject.toml").read_text())["project"][
                   "optional-dependencies"]["test"])
    readme = _section(ROOT / "README.md", "## Development")
    assert "mutmut run" in readme and "mutmut results" in readme
