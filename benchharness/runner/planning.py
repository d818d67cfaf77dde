"""Planning: a case's cells grouped into the jobs that run them.

One :class:`ProblemJob` per problem (instance x beta x seed) computes its truths once
(BP, LASSO at every tau some LASSO method needs, BPDN at every sigma of its cells), and
one :class:`Batch` per (problem, algorithm) runs all alphas of that algorithm in one
call of its batched function. Cells that differ only in sigma share their run (each
judged against its own x_bpdn(sigma), a history column per sigma), except for a method
that solves BPDN: sigma is its problem, so it has one batch per (problem, algorithm,
sigma).
:func:`check_instances` builds every instance configuration before anything runs, so
that parameters a family refuses are a case error, not a column of failed rows.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass

import numpy as np

from ..case import Case, Cell, InstanceSpec, ProblemKey, problem_key
from ..errors import BenchharnessError, InvalidCase
from ..metrics import ProblemFacts
from ..problem import Problem
from ..truth.cache import TruthCache
from ..vocabulary import Objective

__all__ = ["ProblemJob", "Batch", "Plan", "plan", "Preflight", "check_instances",
           "TruthCount", "count_truths", "plan_line", "noise_scale"]

#: Problems built ahead of the run to look their truths up in the cache are kept for
#: their truth jobs while all kept matrices hold at most this many entries (an operator
#: counts m + n); past it a problem is built, looked up and dropped, not held in memory.
KEEP_ENTRIES = 50_000_000


def noise_scale(problem: Problem, beta: float, noise_norm: float | None) -> float:
    """The noise's expected norm, sigma's unit: ``noise_norm`` when the case gives it
    (noise already in a file's y), else ``beta ||A x_true||`` (the families' model: e has
    standard deviation ``beta ||b|| / sqrt(m)`` per entry, so ``E||e||^2 = beta^2
    ||b||^2``)."""
    if noise_norm is not None:
        return float(noise_norm)
    b = problem.b if problem.b is not None else problem.y
    return beta * float(np.linalg.norm(b))


@dataclass(frozen=True)
class ProblemJob:
    """The truths of one problem: BP, LASSO at the taus of ``lasso_alphas``, and BPDN at
    ``sigmas`` (noise units: :meth:`noise_scale` makes them absolute)."""

    instance: InstanceSpec
    seed: int
    beta: float
    lasso_alphas: tuple[float, ...]
    sigmas: tuple[float, ...] = ()
    noise_norm: float | None = None

    def noise_scale(self, problem: Problem) -> float:
        """The noise's expected norm, sigma's unit (:func:`noise_scale`)."""
        return noise_scale(problem, self.beta, self.noise_norm)

    def absolute_sigmas(self, problem: Problem) -> np.ndarray:
        return np.asarray(self.sigmas, dtype=float) * self.noise_scale(problem)

    @property
    def key(self) -> ProblemKey:
        return problem_key(self.instance, self.seed, self.beta)

    @property
    def label(self) -> str:
        return f"truths {self.instance.name} beta={self.beta:g} seed={self.seed}"


@dataclass(frozen=True)
class Batch:
    """All alphas of one algorithm on one problem: one call of the batched function (and
    for a method that solves BPDN, at one sigma)."""

    cells: tuple[Cell, ...]  # ascending alpha, same problem and algorithm
    noise_norm: float | None = None  # the case's noise_norm of the instance (sigma's unit)

    @property
    def sigma(self) -> float | None:
        """The sigma (noise units) a BPDN method's batch runs at; None for the others
        (their run is shared by every sigma of their cells) and on noise-free cells."""
        first = self.first
        return first.sigma if first.algorithm.solves == Objective.BPDN else None

    def absolute_sigma(self, problem: Problem) -> float:
        """The bound a BPDN method is given: ``sigma`` times the noise's expected norm,
        the same product the truth job forms (so the method and its x_bpdn solve one
        problem); 0 on noise-free cells, where BPDN is basis pursuit."""
        sigma = self.sigma
        if sigma is None:
            return 0.0
        return float(sigma) * noise_scale(problem, self.first.beta, self.noise_norm)

    @property
    def first(self) -> Cell:
        return self.cells[0]

    @property
    def alphas(self) -> tuple[float, ...]:
        """The distinct alphas, ascending (cells at several sigmas share one)."""
        return tuple(sorted({c.alpha for c in self.cells}))

    @property
    def label(self) -> str:
        c = self.first
        alphas = ",".join(f"{a:g}" for a in self.alphas)
        settings = f"[{c.algorithm.settings_label or 'defaults'}]" if c.algorithm.swept else ""
        sigma = "" if self.sigma is None else f" sigma={self.sigma:g}"
        return (f"{c.algorithm.name}{settings} alpha={alphas} {c.instance.name} "
                f"beta={c.beta:g}{sigma} seed={c.seed}")

    @property
    def seed_sequence(self) -> np.random.SeedSequence:
        """The batch's random stream, from its cells' ids (for algorithms taking ``rng``)."""
        return np.random.SeedSequence([int(c.cell_id, 16) for c in self.cells])

    def split(self) -> list[Batch]:
        return [Batch((c,), self.noise_norm) for c in self.cells]


@dataclass(frozen=True)
class Plan:
    """The jobs of a case: each problem's truth job and its batches, in the case's order."""

    problems: tuple[ProblemJob, ...]
    batches: Mapping[ProblemKey, tuple[Batch, ...]]

    @property
    def cells(self) -> list[Cell]:
        return [c for bs in self.batches.values() for b in bs for c in b.cells]


def plan(case: Case, *, skip: Collection[str] = ()) -> Plan:
    """Group the case's cells, leaving out those whose id is in ``skip`` (already done)."""
    groups: dict[ProblemKey, dict[tuple[str, str, float | None], list[Cell]]] = {}
    instances: dict[ProblemKey, Cell] = {}
    noise_norms = {spec.name: g.noise_norm for g in case.groups for spec in g.specs}
    for cell in case.cells():
        if cell.cell_id in skip:
            continue
        instances.setdefault(cell.problem_key, cell)
        by_algorithm = groups.setdefault(cell.problem_key, {})
        # one call per sweep point (and per sigma for a method whose problem sigma is)
        sigma = cell.sigma if cell.algorithm.solves == Objective.BPDN else None
        variant = (cell.algorithm.name, cell.algorithm.settings_label, sigma)
        by_algorithm.setdefault(variant, []).append(cell)
    problems = []
    batches: dict[ProblemKey, tuple[Batch, ...]] = {}
    for key, by_algorithm in groups.items():
        first = instances[key]
        lasso = sorted({c.alpha for cells in by_algorithm.values() for c in cells
                        if c.algorithm.solves == Objective.LASSO})
        sigmas = sorted({c.sigma for cells in by_algorithm.values() for c in cells
                         if c.sigma is not None})
        noise_norm = noise_norms.get(first.instance.name)
        problems.append(ProblemJob(first.instance, first.seed, first.beta, tuple(lasso),
                                   tuple(sigmas), noise_norm))
        batches[key] = tuple(Batch(tuple(sorted(cells, key=lambda c: c.alpha)), noise_norm)
                             for cells in by_algorithm.values())
    return Plan(tuple(problems), batches)


@dataclass
class Preflight:
    """Every instance configuration, built once before the run (its first seed and beta).

    ``facts`` stand in for a problem whose truth job dies; ``problems`` go to the truth
    job of the same (seed, beta), which then need not build its problem again.
    """

    facts: dict[tuple[str, str], ProblemFacts]
    problems: dict[ProblemKey, Problem]

    def take(self, key: ProblemKey) -> Problem | None:
        return self.problems.pop(key, None)


def check_instances(case: Case, *,
                    report: Callable[[int, int], None] | None = None) -> Preflight:
    """Build every instance configuration once: parameters its family refuses are a case
    error now (``InvalidCase``), not a column of failed rows later. ``report(done,
    total)`` is told before each build and at the end."""
    facts: dict[tuple[str, str], ProblemFacts] = {}
    problems: dict[ProblemKey, Problem] = {}
    total = sum(len(group.specs) for group in case.groups)
    built = 0
    for group in case.groups:
        seed, beta = group.seeds[0], group.betas[0]
        for spec in group.specs:
            if report is not None:
                report(built, total)
            built += 1
            try:
                problem = spec.make(seed=seed, beta=beta)
            except BenchharnessError as exc:
                raise InvalidCase(f"{case.source}: {spec.where} ({spec.name}): {exc}") from None
            facts[(spec.family, spec.params_json)] = ProblemFacts.of(problem)
            problems[problem_key(spec, seed, beta)] = problem
    if report is not None and total:
        report(total, total)
    return Preflight(facts, problems)


@dataclass(frozen=True)
class TruthCount:
    """The plan's truths: already in the cache, still to compute, and those of problems
    that did not build here (their truth job reports why)."""

    cached: int
    to_compute: int
    unbuilt: int = 0


def _entries(problem: Problem) -> int:
    m, n = problem.shape
    return m + n if problem.is_operator else m * n


def count_truths(the_plan: Plan, preflight: Preflight, cache: str | None, *,
                 report: Callable[[int, int], None] | None = None) -> TruthCount:
    """Look every truth of the plan up in ``cache`` (None: no cache, all to compute).

    The keys are those the truth jobs will use (``bp_truth.bp_settings``,
    ``lasso_truth.lasso_settings`` and ``bpdn_truth.bpdn_settings`` at the jobs'
    arguments), so the count is what the run will find, short of an entry that fails
    its checks when read. Problems built here join ``preflight`` for their truth jobs
    (within :data:`KEEP_ENTRIES`). Each problem is built for its keys (milliseconds
    each, minutes for 10^5 seeds): ``report(done, total)`` is told after each.
    """
    from ..truth.bp_truth import bp_settings
    from ..truth.bpdn_truth import bpdn_settings
    from ..truth.lasso_truth import lasso_settings

    store = TruthCache(cache) if cache else None
    kept = sum(_entries(p) for p in preflight.problems.values())
    cached = to_compute = unbuilt = 0
    total = len(the_plan.problems)
    for finished, job in enumerate(the_plan.problems):
        if report is not None and store is not None:
            report(finished, total)  # before the build: a slow one is seen waiting
        wanted = 1 + len(job.lasso_alphas) + len(job.sigmas)
        if store is None:
            to_compute += wanted
            continue
        problem = preflight.problems.get(job.key)
        if problem is None:
            try:
                problem = job.instance.make(seed=job.seed, beta=job.beta)
            except Exception:  # noqa: BLE001 -- its truth job records the failure
                unbuilt += wanted
                continue
            if kept + _entries(problem) <= KEEP_ENTRIES:
                preflight.problems[job.key] = problem
                kept += _entries(problem)
        keys = [store.key(problem, Objective.BP, None, bp_settings(problem))]
        if job.lasso_alphas:
            settings = lasso_settings(problem)
            keys += [store.key(problem, Objective.LASSO, float(t), settings)
                     for t in problem.tau(job.lasso_alphas)]
        if job.sigmas:
            settings = bpdn_settings(problem)
            keys += [store.key(problem, "bpdn", float(s), settings)
                     for s in job.absolute_sigmas(problem)]
        hits = sum(store.path(k).exists() for k in keys)
        cached += hits
        to_compute += len(keys) - hits
    if report is not None and store is not None and total:
        report(total, total)
    return TruthCount(cached, to_compute, unbuilt)


def plan_line(the_plan: Plan, truths: TruthCount) -> str:
    """What is left to do, in words: the problems, their truths, the methods' batches."""
    problems = len(the_plan.problems)
    batches = sum(len(b) for b in the_plan.batches.values())
    if not problems:
        return "nothing left to run"
    counted = f"truths: {truths.cached} cached, {truths.to_compute} to compute"
    if truths.unbuilt:
        counted += f", {truths.unbuilt} of problems that did not build"
    return (f"{problems} problem{'s' if problems != 1 else ''}, {counted}; then {batches} "
            f"batch{'es' if batches != 1 else ''} of methods")
