"""case.cells: the grid of a case, its cells and their stable ids."""

import re

import numpy as np
import pytest

from benchharness.errors import InvalidCase

from .conftest import CASE, parse_text


def test_grid_expands_in_file_order():
    case = parse_text(CASE)
    cells = case.cells()
    # gaussian: 2 k x 2 coupled (n, normalize) = 4 specs, x 2 beta x 2 seeds x 3 cells;
    # bernoulli: 1 spec x 1 beta x 1 seed x 3 cells.
    assert len(cells) == 4 * 2 * 2 * 3 + 3
    names = sorted({c.instance.name for c in cells})
    assert names == [
        "bernoulli[m=20,n=40]",
        "gaussian[k=2,m=20,n=50,normalize=true]",
        "gaussian[k=2,m=20,n=60,normalize=false]",
        "gaussian[k=3,m=20,n=50,normalize=true]",
        "gaussian[k=3,m=20,n=60,normalize=false]",
    ]
    first = cells[:6]
    assert [(c.algorithm.name, c.alpha) for c in first[:3]] == [
        ("gelma", 2.0), ("gelma", 20.0), ("fista", 0.01)]
    assert [(c.beta, c.seed) for c in first[::3]] == [(0.0, 0), (0.0, 1)]
    bern = [c for c in cells if c.instance.family == "bernoulli"]
    assert {(c.seed, c.beta) for c in bern} == {(7, 0.1)}
    assert {c.algorithm.max_iter for c in cells if c.algorithm.name == "fista"} == {800}
    assert {c.algorithm.max_iter for c in cells if c.algorithm.name == "gelma"} == {500}
    assert {c.algorithm.solves for c in cells} == {"bp", "lasso"}
    assert case.compare == {"err_factor": 5, "gate_time": 2.0}
    assert cells[0].instance.params_json == (
        '{"complex":false,"k":2,"m":20,"n":50,"normalize":true,"signal":"gaussian"}')


def test_cell_ids_depend_on_inputs_only():
    ids = {c.cell_id: c for c in parse_text(CASE).cells()}
    assert len(ids) == len(parse_text(CASE).cells())  # all distinct
    assert all(re.fullmatch("[0-9a-f]{16}", i) for i in ids)
    # Another name, other cells around, another order, defaults spelled out: same ids.
    other = """
    [[instances]]
    family = "bernoulli"
    n = 40
    m = 20
    k = 10
    signal = "gaussian"
    seeds = [3, 7]
    beta = [0.1]
    [algorithms.fista]
    alpha = [0.5, 0.01]
    max_iter = 800
    [algorithms.ista]
    alpha = 0.01
    """
    again = {c.cell_id: c for c in parse_text(other, name="renamed").cells()}
    shared = set(ids) & set(again)
    assert {(again[i].seed, again[i].alpha, again[i].algorithm.name) for i in shared} == {
        (7, 0.01, "fista")}
    assert again[next(iter(shared))].instance.name != ids[next(iter(shared))].instance.name


@pytest.mark.parametrize("change", [
    ("alpha = [2, 20]", "alpha = [2, 21]"),
    ("max_iter = 500", "max_iter = 501"),
    ("m = 20\nsweep", "m = 21\nsweep"),
    ("seeds = 2", "seeds = [0, 2]"),
    ("beta = [0.0, 0.05]", "beta = [0.0, 0.06]"),
    ("[algorithms.gelma]\n", "[algorithms.gelma]\ntol = 1e-6\n"),
])
def test_cell_id_changes_with_each_input(change):
    before = {c.cell_id for c in parse_text(CASE).cells()}
    after = {c.cell_id for c in parse_text(CASE.replace(*change)).cells()}
    assert before != after


def test_seed_sequence_derives_from_identity_not_order():
    cells = parse_text(CASE).cells()
    reordered = parse_text(CASE.replace("alpha = [2, 20]", "alpha = [20, 2]")).cells()
    by_id = {c.cell_id: c for c in reordered}
    for c in cells[:6]:
        a = c.seed_sequence.generate_state(4)
        b = by_id[c.cell_id].seed_sequence.generate_state(4)
        np.testing.assert_array_equal(a, b)
    states = {tuple(c.seed_sequence.generate_state(2)) for c in cells}
    assert len(states) == len(cells)


def test_settings_variants_and_labels():
    text = """
    [[instances]]
    family = "gaussian"
    [algorithms.gelma]
    alpha = 2
    [algorithms.gelma_long]
    function = "gelma"
    alpha = 2
    max_iter = 5000
    """
    cells = parse_text(text).cells()
    assert [c.algorithm.name for c in cells] == ["gelma", "gelma_long"]
    assert [c.algorithm.function for c in cells] == ["gelma", "gelma"]
    assert cells[0].cell_id != cells[1].cell_id


def test_an_instance_table_can_pick_its_algorithms():
    text = CASE.replace('beta = 0.1\n', 'beta = 0.1\nalgorithms = ["fista"]\n')
    cells = parse_text(text).cells()
    bern = [c for c in cells if c.instance.family == "bernoulli"]
    assert [c.algorithm.name for c in bern] == ["fista"]
    assert {c.algorithm.name for c in cells if c.instance.family == "gaussian"} == {
        "gelma", "fista"}
    with pytest.raises(InvalidCase, match=r"instances\[1\]\.algorithms: no algorithm table "
                                          r"'ista' in the case; its tables: gelma, fista"):
        parse_text(CASE.replace('beta = 0.1\n', 'beta = 0.1\nalgorithms = ["ista"]\n'))


def test_a_list_for_a_setting_is_a_sweep_expanded_into_cells():
    text = """
    [[instances]]
    family = "gaussian"
    [algorithms.gelma]
    alpha = [2, 20]
    dt = [0.5, 0.9]
    step_rule = "support"
    [algorithms.fista]
    alpha = 0.01
    """
    cells = parse_text(text).cells()
    got = [(c.algorithm.name, c.algorithm.settings_label, c.alpha) for c in cells]
    assert got == [
        ("gelma", "dt=0.5, step_rule=support", 2.0), ("gelma", "dt=0.5, step_rule=support", 20.0),
        ("gelma", "dt=0.9, step_rule=support", 2.0), ("gelma", "dt=0.9, step_rule=support", 20.0),
        ("fista", "", 0.01),
    ]
    assert len({c.cell_id for c in cells}) == 5
    assert cells[0].algorithm.swept == ("dt",) and cells[-1].algorithm.swept == ()
    assert "gelma[dt=0.5, step_rule=support] alpha=2" in cells[0].label


# -- sigma: BPDN bounds in units of the noise's expected norm (issue 25) -------------------
SIGMA_CASE = """
seeds = 2
beta = [0.0, 0.05]
sigma = [0.5, 1.0, 2.0]
[[instances]]
family = "gaussian"
m = 20
n = 50
k = 2
[algorithms.gelma]
alpha = [2, 20]
"""


def test_sigma_sweeps_the_noisy_cells_only_and_keeps_the_other_ids():
    case = parse_text(SIGMA_CASE)
    cells = case.cells()
    clean = [c for c in cells if c.beta == 0]
    noisy = [c for c in cells if c.beta > 0]
    assert len(clean) == 2 * 2 and {c.sigma for c in clean} == {None}
    assert len(noisy) == 2 * 2 * 3 and {c.sigma for c in noisy} == {0.5, 1.0, 2.0}
    assert len({c.cell_id for c in cells}) == len(cells)
    assert "sigma=0.5" in noisy[0].label and "sigma" not in clean[0].label
    # without sigma the grid and its ids are what they were: sigma enters ids only where set
    plain = parse_text(SIGMA_CASE.replace("sigma = [0.5, 1.0, 2.0]\n", ""))
    assert {c.cell_id for c in plain.cells() if c.beta == 0} == {c.cell_id for c in clean}
    assert {c.sigma for c in plain.cells()} == {None}
    assert len(plain.cells()) == 2 * 2 * 2


def test_sigma_plans_one_bpdn_truth_per_sigma_in_noise_units():
    from benchharness.runner.planning import plan

    the_plan = plan(parse_text(SIGMA_CASE))
    jobs = {j.beta: j for j in the_plan.problems if j.seed == 0}
    assert jobs[0.0].sigmas == () and jobs[0.05].sigmas == (0.5, 1.0, 2.0)
    p = jobs[0.05].instance.make(seed=0, beta=0.05)
    # the unit is the noise's expected norm beta ||b||, not the per-entry level / sqrt(m)
    unit = 0.05 * np.linalg.norm(p.b)
    assert jobs[0.05].noise_scale(p) == pytest.approx(unit, rel=1e-15)
    assert np.linalg.norm(p.noise) == pytest.approx(unit, rel=0.3)
    np.testing.assert_allclose(jobs[0.05].absolute_sigmas(p), [0.5 * unit, unit, 2 * unit])
    # cells that differ only in sigma are one batch, run at each alpha once
    [batch] = the_plan.batches[jobs[0.05].key]
    assert len(batch.cells) == 6 and batch.alphas == (2.0, 20.0)


def test_noise_norm_gives_sigma_an_absolute_unit_for_noise_already_in_y():
    from benchharness.runner.planning import plan

    text = SIGMA_CASE.replace('beta = [0.0, 0.05]\nsigma = [0.5, 1.0, 2.0]\n', "").replace(
        "k = 2\n", "k = 2\nbeta = 0.0\nsigma = [1.0]\nnoise_norm = 0.25\n")
    case = parse_text(text)
    assert {c.sigma for c in case.cells()} == {1.0}
    [job, *_] = plan(case).problems
    assert job.noise_scale(job.instance.make(seed=0, beta=0.0)) == 0.25


@pytest.mark.parametrize("text,message", [
    (SIGMA_CASE.replace("beta = [0.0, 0.05]", "beta = 0.0"),
     "sigma: sigma is in units of the noise's expected norm, and no instance table has noise"),
    (SIGMA_CASE.replace("k = 2\n", "k = 2\nbeta = 0.0\nsigma = 1.0\n"),
     "instances[0].sigma: sigma is in units of the noise's expected norm, and this table "
     "has no noise"),
    (SIGMA_CASE.replace("[0.5, 1.0, 2.0]", "[0.5, 0.0]"), "each sigma"),
    (SIGMA_CASE.replace("[0.5, 1.0, 2.0]", "[1.0, 1.0]"), "listed twice"),
    (SIGMA_CASE.replace("k = 2\n", "k = 2\nnoise_norm = -1.0\n"), "noise_norm"),
])
def test_bad_sigma_keys_name_the_key(text, message):
    with pytest.raises(InvalidCase, match=re.escape(message)):
        parse_text(text)
