"""runner.planning: a case's cells grouped into truth jobs and batches."""

from benchharness.runner.planning import plan


def test_plan_batches_all_alphas_and_solves_truths_once_per_problem(make_case, small_case):
    case = make_case(small_case)
    p = plan(case)
    assert len(p.problems) == 2 * 2  # seeds x betas
    for job in p.problems:
        assert job.lasso_alphas == (0.05, 0.2)  # ISTA and FISTA share their LASSO truths
        batches = p.batches[job.key]
        assert [b.first.algorithm.name for b in batches] == ["gelma", "ista", "fista"]
        assert all(len(b.cells) == 2 for b in batches)
        assert [b.alphas for b in batches] == [(2.0, 20.0), (0.05, 0.2), (0.05, 0.2)]
    assert len(p.cells) == len(case.cells()) == 24
    # Finished cells are left out; a problem with nothing left has no job.
    done = {c.cell_id for c in case.cells() if c.seed == 0}
    rest = plan(case, skip=done)
    assert len(rest.problems) == 2 and len(rest.cells) == 12
    assert all(c.seed == 1 for c in rest.cells)


def test_batch_seed_sequence_is_the_cells_identity(make_case, small_case):
    a = plan(make_case(small_case)).batches
    b = plan(make_case(small_case.replace("alpha = [2, 20]", "alpha = [20, 2]"))).batches
    for key in a:
        for x, y in zip(a[key], b[key], strict=True):
            assert x.seed_sequence.generate_state(3).tolist() == \
                y.seed_sequence.generate_state(3).tolist()


def test_each_point_of_a_settings_sweep_is_its_own_batched_call(make_case):
    case = make_case("""
    [[instances]]
    family = "gaussian"
    m = 20
    n = 50
    k = 2
    [algorithms.gelma]
    alpha = [2, 20]
    dt = [0.5, 0.9]
    """)
    (batches,) = plan(case).batches.values()
    assert sorted((b.first.algorithm.settings_label, b.alphas) for b in batches) == [
        ("dt=0.5", (2.0, 20.0)), ("dt=0.9", (2.0, 20.0))]


def test_the_plan_counts_the_truths_the_run_will_find_in_the_cache(make_case, small_case,
                                                                     tmp_path):
    from benchharness.runner.planning import check_instances, count_truths, plan_line

    case = make_case(small_case)
    p = plan(case)
    preflight = check_instances(case)
    cold = count_truths(p, preflight, str(tmp_path))
    assert (cold.cached, cold.to_compute) == (0, 4 * 3)  # 4 problems x (BP + 2 LASSO taus)
    # The problems built to count are handed to their truth jobs, not built again.
    assert set(preflight.problems) == {job.key for job in p.problems}
    assert "truths: 0 cached, 12 to compute" in plan_line(p, cold)
    assert count_truths(p, preflight, None).to_compute == 12  # no cache: all to compute

    # The truth jobs themselves fill the cache; the same lookup then finds every truth.
    from benchharness.runner.jobs import JobInputs, solve_truths

    inputs = JobInputs(context=None, cache=str(tmp_path), time_limit=60.0)
    for job in p.problems:
        solve_truths(job, inputs, preflight.problems[job.key])
    warm = count_truths(p, check_instances(case), str(tmp_path))
    assert (warm.cached, warm.to_compute) == (12, 0)


def test_the_bpdn_truths_of_a_sigma_sweep_are_counted_as_the_jobs_key_them(make_case,
                                                                           tmp_path):
    from benchharness.runner.jobs import JobInputs, solve_truths
    from benchharness.runner.planning import check_instances, count_truths

    case = make_case("""
    beta = [0.0, 0.05]
    sigma = [0.5, 1.0]
    [[instances]]
    family = "gaussian"
    m = 20
    n = 60
    k = 2
    [algorithms.gelma]
    alpha = 2
    """)
    p = plan(case)
    preflight = check_instances(case)
    # two problems: BP each, and BPDN at two sigmas on the noisy one
    assert count_truths(p, preflight, str(tmp_path)).to_compute == 2 + 2
    inputs = JobInputs(context=None, cache=str(tmp_path), time_limit=60.0)
    outcomes = [solve_truths(job, inputs, preflight.problems.get(job.key))
                for job in p.problems]
    noisy = next(o for o, job in zip(outcomes, p.problems, strict=True) if job.beta > 0)
    assert sorted(noisy.bpdn) == [0.5, 1.0]
    assert all(t.status == "certified" for t in noisy.bpdn.values())
    assert count_truths(p, check_instances(case), str(tmp_path)).cached == 4


def test_a_bpdn_method_has_a_batch_per_sigma_the_others_share_one(make_case):
    import numpy as np

    import benchharness as bh

    case = make_case("""
    beta = [0.0, 0.05]
    sigma = [0.5, 1.0]
    [[instances]]
    family = "gaussian"
    m = 20
    n = 60
    k = 2
    [algorithms.gelma]
    alpha = [2, 20]
    [algorithms.spgl1_bpdn]
    alpha = 1
    """)
    p = plan(case)
    clean, noisy = sorted(p.problems, key=lambda job: job.beta)
    problem = bh.instances.make("gaussian", m=20, n=60, k=2, seed=0, beta=0.05)
    gelma, *bpdn = p.batches[noisy.key]
    assert gelma.first.algorithm.name == "gelma" and gelma.sigma is None
    assert len(gelma.cells) == 4 and gelma.alphas == (2.0, 20.0)  # both sigmas, one call
    assert [(b.first.algorithm.name, b.sigma, len(b.cells)) for b in bpdn] == [
        ("spgl1_bpdn", 0.5, 1), ("spgl1_bpdn", 1.0, 1)]
    unit = 0.05 * float(np.linalg.norm(problem.b))
    assert [b.absolute_sigma(problem) for b in bpdn] == [0.5 * unit, 1.0 * unit]
    assert "sigma=0.5" in bpdn[0].label
    # noise-free: one batch, at sigma 0 (basis pursuit)
    [_, spg] = p.batches[clean.key]
    assert spg.sigma is None and spg.absolute_sigma(problem) == 0.0
