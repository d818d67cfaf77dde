"""Per-iteration cost of this checkout against an older revision, paired in one process.

Run from the repository root::

    python benchmarks/bench_against.py --against e247410              # the imaging problem
    python benchmarks/bench_against.py --against e247410 --pairs 24 --instance small
    python benchmarks/bench_against.py --against HEAD~3 --method gelma_wm --iterations 2000
    python benchmarks/bench_against.py --against 40167f6 --instance dct1e5 \
        --iterations 200 --pairs 4
    python benchmarks/bench_against.py --against HEAD~1 --tol 1e-30   # the stop test on
    python benchmarks/bench_against.py --against HEAD~1 --one-tau --iterations 300

The older revision's ``benchharness/`` is extracted (``git archive <rev> benchharness``)
into a temporary directory as the package ``benchharness_against``, next to this
checkout's ``benchharness`` (its intra-package imports are relative). It is imported and
warmed up first: a run stops when that already imported ``benchharness`` by absolute
name, which would have timed this checkout's code as the old one's. Both
build the same instance (checked entry by entry) and run ``solve`` on it with the same
arguments: ``max_iter`` iterations, the practical stop off (``tol=0``) so every column
runs them all (``--tol``: the stop test as a user's run makes it, at a tol no column
reaches, so the iterations stay those of ``tol=0``), the history recorded as every run
records it, one BLAS thread (threadpoolctl). ``norm`` and ``tau_max`` are computed
before the timing, and each version solves once untimed first.

Instances (``--instance``): ``imaging``, the paper's 100 x 1681 complex array-imaging
matrix (the products dominate an iteration), ``small``, a 30 x 90 Gaussian (the
Python overhead of an iteration dominates), ``gaussian1e3``, a 1000 x 5000 Gaussian
(dense products of a mid-sized problem), and ``dct1e5``, the 2·10^4 x 10^5 partial
DCT operator (two fast transforms and the passes over the (10^5, 2) iterate; fewer
iterations and pairs suffice: ``--iterations 200 --pairs 4``). Methods (``--method``,
repeatable): ``ista`` and ``fista`` at alpha = 0.01 and 0.05, ``gelma_wm`` (GeLMA,
``step_rule="whole_matrix"``) and ``gelma`` (its default support rule) at alpha = 2
and 20: two taus in one batch.

Only ratios formed in one run mean anything on a shared machine: each pair is one solve
by each version, back to back, in alternating order (new first in even pairs, old first
in odd ones), and its figure is new / old of the wall times. Shown per method: the
median of the pairs and their quartiles (below 1: this checkout is faster), and, for
scale, the median microseconds per iteration of each version (setup included, spread
over the iterations).
"""

from __future__ import annotations

import argparse
import gc
import importlib
import subprocess
import sys
import tarfile
import tempfile
import time
import warnings
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
from threadpoolctl import threadpool_limits

ROOT = Path(__file__).resolve().parents[1]

#: The name the older revision's package is imported under.
OLD_NAME = "benchharness_against"

#: method label -> (solve's method, alphas, extra keywords)
METHODS: dict[str, tuple[str, list[float], dict[str, Any]]] = {
    "ista": ("ista", [0.01, 0.05], {}),
    "fista": ("fista", [0.01, 0.05], {}),
    "gelma_wm": ("gelma", [2.0, 20.0], {"step_rule": "whole_matrix"}),
    "gelma": ("gelma", [2.0, 20.0], {}),
}

#: instance label -> (family, parameters)
INSTANCES: dict[str, tuple[str, dict[str, Any]]] = {
    "imaging": ("array_imaging", {}),
    "small": ("gaussian", {"m": 30, "n": 90}),
    "gaussian1e3": ("gaussian", {"m": 1000, "n": 5000}),
    "dct1e5": ("partial_dct", {"m": 20000, "n": 100000, "k": 100}),
}

def extract(rev: str, into: Path) -> ModuleType:
    """The package ``benchharness/`` of revision ``rev``, imported as :data:`OLD_NAME`."""
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", rev, "benchharness"],
                             check=True, capture_output=True).stdout
    tar = into / "old.tar"
    tar.write_bytes(archive)
    with tarfile.open(tar) as t:
        t.extractall(into, filter="data")
    (into / "benchharness").rename(into / OLD_NAME)
    sys.path.insert(0, str(into))
    return importlib.import_module(OLD_NAME)


def _problem(pkg: ModuleType, instance: str) -> Any:
    family, params = INSTANCES[instance]
    p = pkg.instances.make(family, seed=0, beta=0.0, **params)
    _ = p.norm, p.tau_max  # shared facts, computed once, outside the timing
    return p


def run(pkg: ModuleType, p: Any, label: str, iterations: int, tol: float = 0.0,
        one_tau: bool = False) -> float:
    """Wall time of one ``solve`` of method ``label`` by the package ``pkg`` (at its first
    alpha only with ``one_tau``); every column must run all ``iterations`` (a figure per
    iteration, at any ``tol``)."""
    method, alphas, kw = METHODS[label]
    if one_tau:
        alphas = alphas[:1]
    gc.collect()
    t = time.perf_counter()
    traces = pkg.solve(p, method, alpha=alphas, max_iter=iterations, tol=tol, **kw)
    wall = time.perf_counter() - t
    short = [tr.iterations for tr in traces if tr.iterations != iterations]
    if short:
        sys.exit(f"{label}: a column stopped at iteration {short[0]} of {iterations} "
                 f"(tol={tol:g}): give a smaller --tol")
    return wall


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--against", required=True, help="the older git revision")
    parser.add_argument("--pairs", type=int, default=12, help="alternated pairs (default 12)")
    parser.add_argument("--instance", choices=sorted(INSTANCES), default="imaging")
    parser.add_argument("--method", choices=list(METHODS), action="append",
                        help="repeatable; default ista, fista, gelma_wm")
    parser.add_argument("--iterations", type=int, default=1000,
                        help="max_iter of every solve (default 1000)")
    parser.add_argument("--one-tau", action="store_true",
                        help="one tau per solve (each method's first alpha), as section 1d "
                        "of bench_algorithms: the per-iteration work not shared by columns")
    parser.add_argument("--tol", type=float, default=0.0,
                        help="tol of every solve (default 0: the stop test off); one no "
                        "column reaches times the test as a user's run makes it")
    args = parser.parse_args(argv)
    methods = args.method or ["ista", "fista", "gelma_wm"]
    rev = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", args.against],
                         check=True, capture_output=True, text=True).stdout.strip()

    warnings.simplefilter("ignore")  # the instances' and steps' warnings, once per solve
    with tempfile.TemporaryDirectory() as tmp:
        old = extract(args.against, Path(tmp))
        p_old = _problem(old, args.instance)
        with threadpool_limits(limits=1, user_api="blas"):
            for label in methods:  # warm-up: imports, caches, the allocator
                run(old, p_old, label, args.iterations, args.tol, args.one_tau)
        if "benchharness" in sys.modules:
            sys.exit(f"{rev}'s package imported benchharness by absolute name: its "
                     "figures would be this checkout's")
        sys.path.insert(0, str(ROOT))  # this checkout's package, whatever else is installed
        new = importlib.import_module("benchharness")
        p_new = _problem(new, args.instance)
        same_A = (np.array_equal(p_new.meta["rows"], p_old.meta["rows"]) if p_new.is_operator
                  else np.array_equal(p_new.A, p_old.A))  # an operator: its rows
        if not (same_A and np.array_equal(p_new.y, p_old.y)):
            sys.exit(f"the {args.instance} instance differs between the versions")
        m, n = p_new.shape
        print(f"this checkout / {rev}: {args.instance} {m} x {n}, {args.iterations} "
              f"iterations, {1 if args.one_tau else 2} tau(s), tol {args.tol:g}, "
              f"{args.pairs} pairs, one BLAS thread")

        sides = ((new, p_new), (old, p_old))
        times: dict[str, dict[bool, list[float]]] = {
            label: {True: [], False: []} for label in methods}
        with threadpool_limits(limits=1, user_api="blas"):
            for label in methods:
                run(new, p_new, label, args.iterations, args.tol, args.one_tau)
            for pair in range(args.pairs):
                for label in methods:
                    for pkg, p in (sides if pair % 2 == 0 else sides[::-1]):
                        times[label][pkg is new].append(
                            run(pkg, p, label, args.iterations, args.tol, args.one_tau))

    print(f"{'method':9s} {'new/old median':>14s} {'quartiles':>13s} "
          f"{'new us/it':>10s} {'old us/it':>10s}")
    for label in methods:
        t_new, t_old = np.asarray(times[label][True]), np.asarray(times[label][False])
        ratio = t_new / t_old
        q1, q3 = np.quantile(ratio, [0.25, 0.75])
        per = 1e6 / args.iterations
        print(f"{label:9s} {np.median(ratio):14.3f} {q1:6.3f}-{q3:.3f} "
              f"{np.median(t_new) * per:10.1f} {np.median(t_old) * per:10.1f}")


if __name__ == "__main__":
    main()
