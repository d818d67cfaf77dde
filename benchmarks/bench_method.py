"""A user's solver through ``bh.method`` against the built-in, per iteration, paired in one run.

Run from the repository root::

    python benchmarks/bench_method.py             # 1000 x 5000 Gaussian, 300 iterations
    python benchmarks/bench_method.py --quick

The same ISTA twice: the built-in (``TauBatch``, one tau) and a plain ten-line ISTA of
``(A, y, tau)`` decorated with ``bh.method``, whose every product goes through the
counted ``A`` and whose every iterate goes through ``callback(x)``; and that box again
handing its residual (``callback(x, residual=r)``: it forms ``r = y - A x`` right after
the step, the product the next iteration needs, so the history costs no product). One
BLAS thread; practical stop off; x_true as the one reference, as in a run.

Per repeat (the calls in turn, interleaved): ``iter`` is ``Trace.seconds / iterations``
(the call less the recording), ``wall`` the whole call per iteration, each divided by the
built-in's of the same repeat; the medians over repeats are shown. Target (the
bring-your-own-solver issue): ``iter`` at most 1.1. ``wall`` shows what recording costs
on top: the history's residual needs ``A x`` of every iterate, one product the box does
not give unless it passes ``residual=``.

Measured (7 repeats, 300 iterations, load 5-6 on 2 cores): ``bh.method ista`` iter 1.02,
wall 1.53; with ``residual=`` iter 1.05, wall 1.09. Earlier runs of the same command gave
iter 0.90-1.06: the iteration itself is the built-in's to within the machine's noise.
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np
from threadpoolctl import threadpool_limits

import benchharness as bh


@bh.method(solves="lasso")
def plain_ista(A, y, tau, *, max_iter, callback, step):
    x = np.zeros(A.shape[1])
    for _ in range(max_iter):
        v = x - step * (A.H @ (A @ x - y))
        x = np.sign(v) * np.maximum(np.abs(v) - step * tau, 0.0)
        if callback(x):
            break
    return x


@bh.method(solves="lasso")
def plain_ista_residual(A, y, tau, *, max_iter, callback, step):
    x = np.zeros(A.shape[1])
    r = y.copy()
    for _ in range(max_iter):
        v = x + step * (A.H @ r)
        x = np.sign(v) * np.maximum(np.abs(v) - step * tau, 0.0)
        r = y - A @ x
        if callback(x, residual=r):
            break
    return x


def _time(fn, p, tau, n_iter, step):
    start = time.perf_counter()
    (t,) = bh.solve(p, fn, tau=[tau], max_iter=n_iter, tol=0, step=step)
    wall = time.perf_counter() - start
    assert t.iterations == n_iter
    return t.seconds / n_iter, wall / n_iter, t


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    repeats, n_iter = (3, 100) if args.quick else (7, 300)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        p = bh.instances.make("gaussian", seed=0, m=1000, n=5000, k=50)
    tau, step = float(p.tau(0.1)), 1.0 / p.norm**2
    routes = {"built-in ista": "ista", "bh.method ista": plain_ista,
              "bh.method ista, residual=": plain_ista_residual}
    rows: dict[str, list[tuple[float, float]]] = {name: [] for name in routes}
    with threadpool_limits(limits=1, user_api="blas"):
        _time("ista", p, tau, 5, step)  # warm-up: caches, the norm, the first allocations
        for _ in range(repeats):
            base_it, base_wall, base = _time("ista", p, tau, n_iter, step)
            for name, fn in routes.items():
                it, wall, t = (base_it, base_wall, base) if fn == "ista" else _time(
                    fn, p, tau, n_iter, step)
                rows[name].append((it / base_it, wall / base_wall))
                assert t.products == 2 * n_iter  # both boxes: A x and A^H r an iteration
    print(f"## bh.method against the built-in ISTA: 1000 x 5000 Gaussian, {n_iter} iterations,"
          f" one tau, 1 BLAS thread; medians over {repeats} repeats of the ratio within one")
    print(f"{'route':28s} {'iter':>6s} {'wall':>6s}")
    for name, values in rows.items():
        med = np.median(np.asarray(values), axis=0)
        print(f"{name:28s} {med[0]:6.2f} {med[1]:6.2f}")


if __name__ == "__main__":
    main()
