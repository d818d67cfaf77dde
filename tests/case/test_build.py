"""case.build and case.schema: a bad case file is one message naming the key."""


import pytest

from benchharness.case import parse_case
from benchharness.errors import InvalidCase

from .conftest import parse_text

INST = '[[instances]]\nfamily = "gaussian"\n'
ALG = '[algorithms.ista]\nalpha = 0.1\n'


@pytest.mark.parametrize(("text", "message"), [
    (ALG, "instances: is required"),
    (INST, "algorithms: is required"),
    ("seeds = 0\n" + INST + ALG, "seeds: a seed count must be >= 1"),
    ("seeds = [1, 1]\n" + INST + ALG, "seeds are listed twice"),
    ("beta = []\n" + INST + ALG, "beta: empty grid"),
    ("tol = -1\n" + INST + ALG, "tol: must be >= 0"),
    ("support_threshold = 1.5\n" + INST + ALG, "support_threshold: must be < 1"),
    (INST + ALG + "[truth]\nlimit = 3\n",
     "truth.limit: unknown key (known keys: time_limit, cache)"),
    (INST + ALG + '[compare]\nerr_factor = "big"\n',
     "compare.err_factor: must be a number or true/false"),
    (INST + ALG + '[algorithms.gelma_v]\nfunction = "nope"\nalpha = 1\n',
     "algorithms.gelma_v.function: unknown algorithm 'nope'"),
    (INST + 'sweep = { "m, n" = [[10]] }\n' + ALG,
     'instances[0].sweep."m, n"[0]: must be a list of 2 values (m, n)'),
    (INST + 'sweep = { k = [2], "k, m" = [[3, 20]] }\n' + ALG, "parameter 'k' is set twice"),
    (INST + INST + ALG, "instances[1]: repeats a cell of instances[0]"),
    (INST + ALG + '[algorithms.ista2]\nfunction = "ista"\nalpha = [0.5, 0.1]\n',
     "algorithms.ista2: repeats algorithms.ista (the same function, settings and alpha 0.1)"),
])
def test_more_bad_cases_name_the_key(text, message):
    with pytest.raises(InvalidCase) as info:
        parse_text(text)
    assert str(info.value).startswith("t.toml: ")
    assert message in str(info.value)


# -- meaningless but valid settings are said, not silent (issue 15.11) -------------------------
def test_lasso_methods_at_alpha_at_least_one_warn_at_load(small_case, tmp_path):
    import warnings

    from benchharness.errors import CaseWarning

    text = small_case.replace("[algorithms.fista]\nalpha = [0.05, 0.2]",
                              "[algorithms.fista]\nalpha = [0.05, 1, 3]")
    with pytest.warns(CaseWarning, match=r"^t.toml: algorithms.fista.alpha = 1, 3: at alpha >= 1 "
                                         r"\(tau >= \|\|A\^\* y\|\|_inf\) the LASSO solution is "
                                         r"x = 0") as rec:
        parse_case(text, name="t", source="t.toml", base_dir=tmp_path)
    assert len(rec) == 1
    with warnings.catch_warnings():
        warnings.simplefilter("error", CaseWarning)  # GeLMA's limit is x_bp at any alpha > 0
        parse_case(small_case.replace("alpha = [2, 20]", "alpha = [0.5, 2]"), name="t",
                   source="t.toml", base_dir=tmp_path)


@pytest.mark.parametrize("setting, message", [
    ("dt = []", r"algorithms\.gelma\.dt: empty sweep"),
    ("dt = [0.5, 0.5]", r"algorithms\.gelma\.dt: repeats a value"),
])
def test_bad_sweeps_name_the_key(setting, message):
    text = f"""
    [[instances]]
    family = "gaussian"
    [algorithms.gelma]
    alpha = 2
    {setting}
    """
    with pytest.raises(InvalidCase, match=message):
        parse_text(text)


def test_unset_run_settings_take_the_defaults_of_the_code_that_uses_them():
    """A case that sets nothing runs each method as ``bh.solve`` would, times its truths
    out as ``bh.truth`` would, and measures rows as ``metrics`` would."""
    import inspect

    import benchharness as bh
    from benchharness.metrics import RowContext

    case = parse_case('[[instances]]\nfamily = "gaussian"\n[algorithms.gelma]\nalpha = 2\n',
                      name="bare", source="bare.toml", base_dir=".")
    (grid,) = case.algorithms
    solve = inspect.signature(bh.solve).parameters
    assert (grid.max_iter, grid.tol) == (solve["max_iter"].default, solve["tol"].default)
    truth = inspect.signature(bh.truth.basis_pursuit).parameters
    assert case.truth.time_limit == truth["time_limit"].default
    assert (case.support_threshold, case.solved_threshold) == (
        RowContext.support_threshold, RowContext.solved_threshold)
    assert case.groups[0].seeds == (0,) and case.groups[0].betas == (0.0,)
