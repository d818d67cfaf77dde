"""What the runner says while it builds the problems to look their truths up."""

import io

from benchharness.commands.display import PlainProgress, _Preparing
from benchharness.runner.planning import check_instances, count_truths, plan
from benchharness.runner.progress import Silent, preparing_hook

CASE = """
seeds = 5
[[instances]]
family = "gaussian"
m = 10
n = 30
k = 2
[algorithms.gelma]
alpha = [2]
"""


def test_check_instances_reports_each_configuration(make_case):
    case = make_case(CASE.replace("m = 10", 'sweep = { m = [10, 12, 14] }'))
    calls = []
    check_instances(case, report=lambda done, total: calls.append((done, total)))
    assert calls == [(0, 3), (1, 3), (2, 3), (3, 3)]


def test_count_truths_reports_each_problem_it_builds(make_case, tmp_path):
    case = make_case(CASE)
    calls = []
    count = count_truths(plan(case), check_instances(case), str(tmp_path),
                         report=lambda done, total: calls.append((done, total)))
    assert count.to_compute == 5
    assert calls == [(i, 5) for i in range(6)]  # before each build, and at the end


def test_without_a_cache_nothing_is_built_nor_reported(make_case):
    case = make_case(CASE)
    calls = []
    count_truths(plan(case), check_instances(case), None, report=lambda *a: calls.append(a))
    assert calls == []


def test_lines_every_interval_and_a_last_one(monkeypatch):
    clock = iter([0.0, 0.5, 11.0, 12.0, 25.0, 26.0])
    monkeypatch.setattr("benchharness.commands.display.time.monotonic", lambda: next(clock))
    out = io.StringIO()
    tell = _Preparing(10.0, out)
    for done in range(5):
        tell(done, 5)
    tell(5, 5)
    lines = out.getvalue().splitlines()
    assert lines == ["preparing: 2/5 problems built, elapsed 0:11",
                     "preparing: 4/5 problems built, elapsed 0:25",
                     "preparing: 5/5 problems built, elapsed 0:26"]


def test_a_quick_preparation_says_nothing():
    out = io.StringIO()
    tell = _Preparing(10.0, out)
    for done in range(4):
        tell(done, 3)
    assert out.getvalue() == ""


def test_the_hook_is_optional():
    assert preparing_hook(Silent()) is None
    assert preparing_hook(PlainProgress()) is not None
