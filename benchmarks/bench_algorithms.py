"""Benchmarks of GeLMA, ISTA and FISTA: cost per iteration, batching, iterations to accuracy.

Run from the repository root::

    python benchmarks/bench_algorithms.py            # everything (about 10-20 minutes)
    python benchmarks/bench_algorithms.py --quick    # smaller repeat counts
    python benchmarks/bench_algorithms.py --only cost --instance imaging --k 3
                                                     # section 1 on one instance, 3 taus
    python benchmarks/bench_algorithms.py --only cost --instance dct1e5 --instance dct1e6
                                                     # section 1 on the operators
    python benchmarks/bench_algorithms.py --only startup   # section 1c (about 2 minutes)
    OPENBLAS_NUM_THREADS=1 python benchmarks/bench_algorithms.py --only small
                                                     # section 1d (about a minute)

Every figure is a ratio measured in the same run, so the machine's speed cancels:

1. **Cost per iteration** of each method (practical stop off, no references, one tau)
   divided by the time of the two bare products it must do (``A x`` and ``A^* r`` with
   the same shapes), on the paper's 100 x 1681 complex imaging matrix, a 2000 x 20000
   real Gaussian and two partial-DCT operators, 20000 x 10^5 and 10^5 x 10^6 (the
   products are two fast transforms), one BLAS thread. ``iter`` is ``Trace.seconds``
   (recording excluded), ``wall`` the whole call (history recorded every iteration,
   setup included). Target: ``iter`` <= 1.3; on the operators also ``wall refs`` <= 1.3
   (history on, errors to x_true and x_bp). ``gelma_wm`` is GeLMA with
   ``step_rule="whole_matrix"``: the iteration without the default rule's own work
   (the look-ahead and the ``||A_E||`` of the supports it visits).
   **1b**, on the operators: the same over runs of a user's length (500 iterations at
   10^5, 300 at 10^6). The default support rule spends its own work (the look-ahead's
   growth of E, the ``||A_E||`` of each E) in the iterations where the support is
   found, so the short runs of section 1 (15-100 iterations) show its start-up and 1b
   what an iteration of a run costs. Target for every method: ``wall refs`` <= 1.3.
   **1c**, on the operators (``--only startup``): the start-up of the sparse problems
   of issue 27, a partial DCT with k = 500 nonzeros at alpha = 2 (x enters after a few
   iterations and E grows almost every iteration for tens of them), per iteration from
   iteration 10 on: a run of 10 iterations and one of ``N`` (60 at 10^5, 40 at 10^6)
   are timed in the same repeat, and the difference of their wall times is divided by
   the difference of the time their own transforms took inside them (the first 10
   iterations and the setup cancel). Target for GeLMA's default: <= 1.3.
   **1d** (``--only small``): the paper's problem at the cost of its products, issue 27:
   the 100 x 1681 complex imaging matrix of Fig. 1 (``preset="fig1_four"``), one tau
   (alpha = 0.5 for ISTA and FISTA, 2 for GeLMA), 300 iterations with the history on
   (x_true given, as in a harness run), the whole call per iteration (setup and
   recording included) over the bare products ``A^* (A x)`` (a vector each) timed right
   before and right after it; 8 rounds, the median shown. The row ``floor`` is ISTA's
   iteration with none of the harness (the residual, the two products and the compiled
   step; no judging, history, product count or clock). The row ``essential`` adds,
   written flat in one loop, the work any harness of these methods does an iteration
   (the residual's norm and divergence test, the clock, the product count, the
   history's copy of the iterate and its block's compiled scan): a method's row minus
   it is what the harness's structure (its functions and their general cases) and the
   method's own work beyond ISTA's cost. Issue 27 asked for <= 1.25 for every method;
   ``essential`` alone is close to it, so the figure to watch is the difference.
2. **Batching**: 16 sequential runs at 16 taus divided by one batched run, on the
   2000 x 20000 matrix, with 1 and 2 BLAS threads. Target: >= 4 (1 thread), >= 3 (2).
3. **Iterations to accuracy** on the paper's four-scatterer configuration (Fig. 3):
   GeLMA at alpha = 2, 5, 10, 20 against the certified BP solution, FISTA at alpha =
   0.01 against its own certified LASSO solution and against the BP solution.

Each ratio is formed within one repeat (the bare products measured right before and
right after the method's runs, their mean the denominator) and the median over repeats
is shown, which tolerates other load on the machine; section 1 also shows the ratio of
the least times over all repeats. OPENBLAS_*
environment variables are left as they are.
"""

from __future__ import annotations

import argparse
import functools
import math
import os
import time
import warnings
from collections.abc import Callable

import numpy as np
from threadpoolctl import threadpool_limits

import benchharness as bh
from benchharness.algorithms import fista, gelma, ista
from benchharness.algorithms.allocator import retain_freed_memory
from benchharness.algorithms.fused import scan_block, threshold_step
from benchharness.algorithms.history import DEFER_ROWS

#: The sections ``--only`` can pick, in the order they run.
SECTIONS = ("cost", "startup", "small", "batching", "accuracy")

METHODS: dict[str, Callable[..., list[bh.algorithms.Trace]]] = {
    "gelma": gelma, "ista": ista, "fista": fista}

#: Section 1 also times GeLMA's iteration under its whole-matrix step rule, whose only
#: work outside the loop is ``||A||``: the default support rule sizes the step for the
#: supports the iteration visits (``||A_E||`` from a Gram block, exact or bounded).
COST_METHODS: dict[str, Callable[..., list[bh.algorithms.Trace]]] = {
    **METHODS, "gelma_wm": functools.partial(gelma, step_rule="whole_matrix")}

#: The partial-DCT operators of section 1: name -> (m, n, iterations of the short runs,
#: iterations of the runs of 1b). A user's run is far longer than the short ones: GeLMA
#: at alpha = 0.5 stops at 1e-6 after ~580 iterations at 10^5, and at 10^6 is still at
#: 2e-4 of x_true after 1000.
OPERATORS_SIZES = {"dct1e5": (20000, 100000, 100, 500), "dct1e6": (100000, 1000000, 30, 300)}

#: Section 1c: name -> (m, n, iterations of the long run); k = 500 nonzeros, alpha = 2.
STARTUP_SIZES = {"dct1e5": (20000, 100000, 60), "dct1e6": (100000, 1000000, 40)}

#: Iterations section 1c leaves out: its figure is per iteration from this one on.
STARTUP_FROM = 10


def _quiet_make(name: str, **params) -> bh.Problem:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return bh.instances.make(name, **params)


def _bare_products(p: bh.Problem, k: int, n_iter: int) -> float:
    """Seconds per pair of products ``A X`` (n x k) and ``A^* R`` (m x k)."""
    rng = np.random.default_rng(0)
    X = rng.standard_normal((p.n, k)).astype(p.dtype)
    R = rng.standard_normal((p.m, k)).astype(p.dtype)
    p.matvec(X), p.rmatvec(R)  # the methods keep (n, 1) matrices too
    start = time.perf_counter()
    for _ in range(n_iter):
        p.matvec(X)
        p.rmatvec(R)
    return (time.perf_counter() - start) / n_iter


class _TransformClock:
    """The seconds an operator spends in its own products (``_matmat``/``_rmatmat``),
    summed: the two transforms of every iteration timed inside the run, under the same
    load as the method's other work."""

    def __init__(self, A: object) -> None:
        self.seconds = 0.0
        for name in ("_matmat", "_rmatmat"):
            setattr(A, name, self._timed(getattr(A, name)))

    def _timed(self, product: Callable[[np.ndarray], np.ndarray]) -> Callable:
        def timed(X: np.ndarray) -> np.ndarray:
            start = time.perf_counter()
            try:
                return product(X)
            finally:
                self.seconds += time.perf_counter() - start
        return timed


def _run(fn: Callable[..., list], p: bh.Problem, taus: np.ndarray, n_iter: int,
         references: dict | None = None,
         clock: _TransformClock | None = None) -> tuple[float, float, float]:
    """(iteration seconds, wall seconds, wall / own transforms) of one call, the first two
    per iteration; the third NaN without a clock."""
    inside = clock.seconds if clock is not None else 0.0
    start = time.perf_counter()
    traces = fn(p, taus, max_iter=n_iter, tol=0, references=references)
    wall = time.perf_counter() - start
    own = wall / (clock.seconds - inside) if clock is not None else float("nan")
    return traces[0].info["seconds_batch"] / n_iter, wall / n_iter, own


def cost_per_iteration(p: bh.Problem, label: str, n_iter: int, repeats: int,
                       k: int = 1) -> None:
    """Ratios to the bare products measured right before, per repeat; the median is shown.

    ``p`` carries ``x_true``; a copy without it runs with no reference at all. ``k`` taus
    (alpha from 0.5 down) run as one batch against products of k columns.
    """
    bare_p = bh.Problem(p.A, p.y)
    bare_p.__dict__["norm"] = p.norm
    tau = p.tau(np.geomspace(0.5, 0.05, k) if k > 1 else np.asarray([0.5]))
    refs = {"x_bp": p.x_true}  # with x_true: two errors per iteration, as in a harness run
    ratios: dict[str, list[tuple[float, ...]]] = {name: [] for name in COST_METHODS}
    times: dict[str, list[tuple[float, float]]] = {name: [] for name in COST_METHODS}
    bares = []
    clock = _TransformClock(p.A) if p.is_operator else None
    with threadpool_limits(limits=1, user_api="blas"):
        for _ in range(repeats):
            for name, fn in COST_METHODS.items():
                before = _bare_products(p, k, n_iter)
                it, wall, _ = _run(fn, bare_p, tau, n_iter)
                it_r, wall_r, own_r = _run(fn, p, tau, n_iter, refs, clock)
                after = _bare_products(p, k, n_iter)
                bare = (before + after) / 2  # brackets the runs
                bares.extend([before, after])
                ratios[name].append((it / bare, wall / bare, it_r / bare, wall_r / bare,
                                     own_r))
                times[name].append((it_r, wall_r))
    print(f"\n## 1. Cost per iteration / two bare products: {label}, k = {k} "
          "(1 BLAS thread)")
    print(f"two bare products: {np.median(bares) * 1e3:.3f} ms (median of {len(bares)}, "
          f"least {np.min(bares) * 1e3:.3f}); 'iter' excludes the recording, 'wall' includes "
          "it (every iteration recorded); 'refs': x_true and x_bp given; medians over "
          "repeats of the ratio within a repeat; 'least': the least time of each over all "
          "repeats, the estimate least disturbed by other load on the machine; 'in-run': "
          "the whole call with x_true over the time its own transforms took inside it "
          "(operators), immune to load that changes between the bare products and the run")
    print(f"{'method':8s} {'iter':>6s} {'wall':>6s} {'iter refs':>10s} {'wall refs':>10s} "
          f"{'least iter refs':>16s} {'least wall refs':>16s} {'in-run':>7s}")
    least_bare = float(np.min(bares))
    for name, rows in ratios.items():
        med = np.median(np.asarray(rows), axis=0)
        least = np.min(np.asarray(times[name]), axis=0) / least_bare
        print(f"{name:8s} {med[0]:6.2f} {med[1]:6.2f} {med[2]:10.2f} {med[3]:10.2f} "
              f"{least[0]:16.2f} {least[1]:16.2f} {med[4]:7.2f}")


def startup(p: bh.Problem, label: str, n_iter: int, repeats: int) -> None:
    """Section 1c: per iteration from :data:`STARTUP_FROM` on, over the run's own
    transforms, from runs of STARTUP_FROM and of n_iter iterations paired in a repeat."""
    clock = _TransformClock(p.A)
    q = bh.Problem(p.A, p.y)
    q.__dict__["norm"] = p.norm
    tau = q.tau(np.asarray([2.0]))
    ratios: dict[str, list[float]] = {name: [] for name in COST_METHODS}
    facts: dict[str, str] = {}
    loads = []
    with threadpool_limits(limits=1, user_api="blas"):
        for fn in COST_METHODS.values():  # warm-up: the compiled loops, the caches
            fn(q, tau, max_iter=STARTUP_FROM + 2, tol=0)
        for _ in range(repeats):
            loads.append(os.getloadavg()[0])
            for name, fn in COST_METHODS.items():
                spent = []
                for iterations in (STARTUP_FROM, n_iter):
                    inside = clock.seconds
                    start = time.perf_counter()
                    (trace,) = fn(q, tau, max_iter=iterations, tol=0)
                    spent.append((time.perf_counter() - start, clock.seconds - inside))
                (w0, c0), (w1, c1) = spent
                ratios[name].append((w1 - w0) / (c1 - c0))
                info = trace.info
                if "estimates" in info:
                    facts[name] = (f"{info['estimates']} exact ||A_E||, {info['bounds']} "
                                   f"bounds, support {np.count_nonzero(trace.x)}")
    print(f"\n## 1c. Start-up, iterations {STARTUP_FROM}-{n_iter} / the run's own transforms: "
          f"{label}, k = 500 nonzeros, alpha = 2 (1 BLAS thread; load average "
          f"{min(loads):.1f}-{max(loads):.1f} on {os.cpu_count()} cores)")
    print(f"{'method':8s} {'median':>7s} {'least':>7s} {'repeats':>8s}  the rule's work")
    for name, rows in ratios.items():
        print(f"{name:8s} {np.median(rows):7.2f} {np.min(rows):7.2f} {len(rows):8d}  "
              f"{facts.get(name, '')}")


#: Section 1d: instance -> (label, iterations of a run = bare pairs timed around it,
#: rounds). The Gaussian checks that a mid-sized problem is no worse.
SMALL_INSTANCES = {
    "imaging": ("100 x 1681 complex (array imaging, fig1_four)", 300, 8),
    "gaussian": ("1000 x 5000 real Gaussian", 100, 5),
}

#: Section 1d's alpha per method (else 0.5): GeLMA's of the paper's Fig. 3 (tau above
#: ||A^* y||_inf, basis pursuit's regime), the LASSO methods' below it.
SMALL_ALPHA = {"gelma": 2.0, "gelma_wm": 2.0}


def _small_problem(name: str) -> bh.Problem:
    if name == "imaging":
        return _quiet_make("array_imaging", preset="fig1_four")
    return _quiet_make("gaussian", seed=0, m=1000, n=5000, k=50)


def _bare_ista(p: bh.Problem, tau: np.ndarray, iterations: int) -> None:
    """ISTA's iteration with none of the harness (no judging, history, counting or
    clock): ``R = y - A X``, ``G = A^* R`` and the compiled threshold step, on a dense
    A: the floor of what an iteration of a method here can cost (section 1d's
    ``floor``)."""
    A, AH = p.A, p.AH
    y = p.y[:, None]
    h = 1.0 / p.norm**2
    X = np.zeros((p.n, 1), dtype=p.dtype)
    AX = np.zeros((p.m, 1), dtype=p.dtype)
    for _ in range(iterations):
        G = AH @ (y - AX)
        X = threshold_step(X, h, G, h * tau)
        AX = A @ X


def _essential_ista(p: bh.Problem, tau: np.ndarray, iterations: int) -> None:
    """:func:`_bare_ista` with the work any harness of these methods does, written flat
    (section 1d's ``essential``): the residual's norm and the divergence test on a
    Python float, the clock read, the product count, a copy of the iterate into a block
    of the history's ``DEFER_ROWS`` rows, and the block's compiled scan (nonzeros, l1
    norm, error to x_true) when it is full. What a method's row costs above it is the
    harness's structure: its functions, their checks, the general cases."""
    A, AH = p.A, p.AH
    y = p.y[:, None]
    h = 1.0 / p.norm**2
    X = np.zeros((p.n, 1), dtype=p.dtype)
    AX = np.zeros((p.m, 1), dtype=p.dtype)
    block = np.empty((DEFER_ROWS, p.n, 1), dtype=p.dtype)
    rows = np.flatnonzero(p.x_true)
    values = np.ascontiguousarray(p.x_true[rows].reshape(-1, 1, 1), dtype=p.dtype)
    cols = np.zeros(1, dtype=np.int64)
    bound, products, used = 1e3 * float(np.linalg.norm(p.y)), 0, 0
    seconds, clock = 0.0, time.perf_counter()
    for _ in range(iterations):
        R = y - AX
        now = time.perf_counter()
        seconds += now - clock
        clock = now
        if not math.sqrt(np.vdot(R, R).real) <= bound:
            raise RuntimeError("diverged")
        block[used] = X
        used += 1
        if used == DEFER_ROWS:
            scan_block(block, rows, values, cols)
            used = 0
        G = AH @ R
        X = threshold_step(X, h, G, h * tau)
        AX = A @ X
        products += 2


def small(name: str) -> None:
    """Section 1d: each run's wall time per iteration over the bare ``A^* (A x)`` timed
    just before and just after it, per round; medians and least of the rounds. The row
    ``floor`` is ISTA's iteration without the harness (:func:`_bare_ista`), ``essential``
    the floor with the harness's essential work written flat (:func:`_essential_ista`)."""
    label, iterations, rounds = SMALL_INSTANCES[name]
    p = _small_problem(name)
    runs: dict[str, Callable[..., object]] = {**COST_METHODS,
                                              "floor": lambda p, tau, max_iter, tol:
                                              _bare_ista(p, tau, max_iter),
                                              "essential": lambda p, tau, max_iter, tol:
                                              _essential_ista(p, tau, max_iter)}
    taus = {method: p.tau(np.asarray([SMALL_ALPHA.get(method, 0.5)])) for method in runs}
    ratios: dict[str, list[float]] = {method: [] for method in runs}
    bares = []
    with threadpool_limits(limits=1, user_api="blas"):
        for method, fn in runs.items():  # warm-up
            fn(p, taus[method], max_iter=iterations, tol=0)
        for _ in range(rounds):
            for method, fn in runs.items():
                before = _bare_products(p, 1, iterations)
                start = time.perf_counter()
                fn(p, taus[method], max_iter=iterations, tol=0)
                wall = (time.perf_counter() - start) / iterations
                after = _bare_products(p, 1, iterations)
                bares.extend([before, after])
                ratios[method].append(wall / ((before + after) / 2))
    print(f"\n## 1d. Small problem, {label}: {iterations} iterations, history on, per "
          f"iteration / two bare products (1 BLAS thread; bare pair "
          f"{np.median(bares) * 1e6:.1f} us, median of {len(bares)}; load average "
          f"{os.getloadavg()[0]:.1f})")
    print(f"{'method':9s} {'median':>7s} {'least':>7s} {'rounds':>7s}")
    for method, rows in ratios.items():
        print(f"{method:9s} {np.median(rows):7.2f} {np.min(rows):7.2f} {len(rows):7d}")


def batching(p: bh.Problem, n_iter: int, repeats: int) -> None:
    """16 sequential runs against one batch of 16, per repeat; medians of the ratios."""
    taus = p.tau(np.geomspace(0.05, 0.9, 16))
    print("\n## 2. Batched k = 16 taus vs 16 sequential runs (2000 x 20000 real Gaussian)")
    print(f"(iteration time; medians over {repeats} repeats)")
    print(f"{'threads':>7s} {'method':8s} {'16 runs s':>10s} {'batch s':>9s} {'speed-up':>9s}")
    for threads in (1, 2):
        with threadpool_limits(limits=threads, user_api="blas"):
            for name, fn in METHODS.items():
                seqs, bats = [], []
                for _ in range(repeats):
                    seqs.append(sum(_run(fn, p, taus[j:j + 1], n_iter)[0] for j in range(16)))
                    bats.append(_run(fn, p, taus, n_iter)[0])
                speed = float(np.median(np.asarray(seqs) / np.asarray(bats)))
                print(f"{threads:7d} {name:8s} {np.median(seqs) * n_iter:10.2f} "
                      f"{np.median(bats) * n_iter:9.2f} {speed:9.2f}")


def iterations_to_accuracy(max_iter: int) -> None:
    p = _quiet_make("array_imaging")
    bp = bh.truth.basis_pursuit(p)
    alphas = [2.0, 5.0, 10.0, 20.0]
    with threadpool_limits(limits=1, user_api="blas"):
        g = gelma(p, p.tau(np.asarray(alphas)), max_iter=max_iter, tol=0,
                  references={"x_bp": bp.x})
        tau = p.tau(np.asarray([0.01]))
        lasso = bh.truth.lasso(p, tau)[0]
        (f,) = fista(p, tau, max_iter=max_iter, tol=0,
                     references={"x_bp": bp.x, "x_lasso": lasso.x})
    print("\n## 3. Iterations to reach eps of the truth, paper's four-scatterer configuration")
    print(f"(BP truth: {bp.status}; LASSO truth at alpha = 0.01: {lasso.status}; "
          f"budget {max_iter}; '-' = not reached)")
    print(f"{'method':14s} {'truth':8s} {'1e-2':>7s} {'1e-4':>7s} {'1e-6':>7s}")

    def line(label: str, ref: str, t: bh.algorithms.Trace) -> None:
        got = t.first_reached.get(ref, {})
        cells = [f"{got[e]:7d}" if e in got else f"{'-':>7s}" for e in (1e-2, 1e-4, 1e-6)]
        print(f"{label:14s} {ref:8s} {' '.join(cells)}")

    for a, t in zip(alphas, g, strict=True):
        line(f"gelma a={a:g}", "x_bp", t)
    line("fista a=0.01", "x_lasso", f)
    line("fista a=0.01", "x_bp", f)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer iterations and repeats")
    parser.add_argument("--only", action="append", choices=SECTIONS, metavar="SECTION",
                        help=f"run only this section (repeatable): {', '.join(SECTIONS)}")
    parser.add_argument("--instance", action="append",
                        choices=("imaging", "gaussian", *OPERATORS_SIZES),
                        help="cost-per-iteration and start-up sections on this instance "
                        "only (repeatable)")
    parser.add_argument("--k", type=int, default=1,
                        help="taus per batch in the cost-per-iteration section (default 1)")
    args = parser.parse_args()
    retain_freed_memory()  # as in the runner's workers
    only = set(args.only or SECTIONS)
    on = set(args.instance or OPERATORS_SIZES.keys() | {"imaging", "gaussian"})
    repeats = 3 if args.quick else 5
    if "cost" in only and "imaging" in on:
        imaging = _quiet_make("array_imaging")
        cost_per_iteration(imaging, "100 x 1681 complex (array imaging)",
                           n_iter=300 if args.quick else 1000, repeats=repeats, k=args.k)
    for name in SMALL_INSTANCES:
        if "small" in only and name in on:
            small(name)
    if "batching" in only or ("cost" in only and "gaussian" in on):
        big = _quiet_make("gaussian", seed=0, m=2000, n=20000, k=100)
        if "cost" in only and "gaussian" in on:
            cost_per_iteration(big, "2000 x 20000 real Gaussian",
                               n_iter=10 if args.quick else 20, repeats=repeats, k=args.k)
        if "batching" in only:
            batching(big, n_iter=5, repeats=2 if args.quick else 3)
    for name, (m, n, n_iter, long_run) in OPERATORS_SIZES.items():
        if "cost" in only and name in on:
            dct = _quiet_make("partial_dct", seed=0, m=m, n=n, k=m // 200)
            cost_per_iteration(dct, f"{m} x {n} partial DCT (operator)",
                               n_iter=max(n_iter // 2, 5) if args.quick else n_iter,
                               repeats=repeats, k=args.k)
            cost_per_iteration(dct, f"{m} x {n} partial DCT (operator), runs of {long_run} "
                               "iterations (1b)", n_iter=long_run,
                               repeats=1 if args.quick else 3, k=args.k)
    for name, (m, n, n_iter) in STARTUP_SIZES.items():
        if "startup" in only and name in on:
            dct = _quiet_make("partial_dct", seed=0, m=m, n=n, k=500)
            startup(dct, f"{m} x {n} partial DCT (operator)", n_iter=n_iter,
                    repeats=3 if args.quick else 5)
    if "accuracy" in only:
        iterations_to_accuracy(max_iter=5000 if args.quick else 20000)


if __name__ == "__main__":
    main()
