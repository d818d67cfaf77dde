"""What one run shared by several sigmas costs, against one run per sigma.

Run from the repository root::

    python benchmarks/bench_bpdn_columns.py            # imaging (Fig. 4) and 1000 x 5000
    python benchmarks/bench_bpdn_columns.py --quick    # fewer repeats

Cells that differ only in sigma share one run of a method that solves BP or LASSO; its
history carries one error column per sigma (``err_x_bpdn@<sigma>``, with its
first-reached iterations). The figures are ratios of wall times in the same repeat
(median over repeats), GeLMA at alpha = 2 and 20 batched, ``tol = 0``:

* ``3 columns / none``: the shared run measured against x_bpdn at sigma = 0.5, 1, 2
  noise norms, over the same run with x_true alone (the recording's extra cost);
* ``3 runs / shared``: three runs, one x_bpdn column each (what splitting the cells per
  sigma would cost), over the shared run with three columns (the saving kept).

The x_bpdn are the truths ``bh.truth.bpdn`` gives (through the cache; the line prints
their statuses).

Measured (``--quick``, 2 repeats, the order before alternation, load 5-7 on 2 cores):
imaging 100 x 1681 at 300 iterations, 3 columns / none 0.59 and 3 runs / shared 4.02;
Gaussian 1000 x 5000 at 100 iterations, 1.08 and 2.70. A first ratio below 1 is the
load's noise, not a saving: the columns cost at most about 10 %, the split 2.7-4x.
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

import benchharness as bh

SIGMAS = (0.5, 1.0, 2.0)


def _problem(name: str) -> bh.Problem:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if name == "imaging":
            return bh.instances.make("array_imaging", preset="fig1_four", seed=0, beta=0.1)
        return bh.instances.make("gaussian", m=1000, n=5000, k=50, seed=0, beta=0.01)


def _wall(p: bh.Problem, n_iter: int, refs: dict) -> float:
    start = time.perf_counter()
    bh.solve(p, "gelma", alpha=[2.0, 20.0], max_iter=n_iter, tol=0.0, references=refs)
    return time.perf_counter() - start


def measure(name: str, n_iter: int, repeats: int) -> None:
    p = _problem(name)
    unit = float(p.meta.get("beta", 0.0) or 0.0) * float(np.linalg.norm(p.b))
    truths = bh.truth.bpdn(p, [s * unit for s in SIGMAS])
    bpdn = {s: t.x for s, t in zip(SIGMAS, truths, strict=True)}
    _wall(p, n_iter, {"x_bpdn": bpdn})  # warm-up: compiled kernels, the norm of A
    over, saving = [], []
    for i in range(repeats):  # the order alternates, so that load drifts cancel
        if i % 2:
            shared = _wall(p, n_iter, {"x_bpdn": bpdn})
            none = _wall(p, n_iter, {})
        else:
            none = _wall(p, n_iter, {})
            shared = _wall(p, n_iter, {"x_bpdn": bpdn})
        split = sum(_wall(p, n_iter, {"x_bpdn": {s: x}}) for s, x in bpdn.items())
        over.append(shared / none)
        saving.append(split / shared)
    print(f"{name:8s} {p.m} x {p.n}, {n_iter} iterations, truths "
          f"{', '.join(t.status for t in truths)}: 3 columns / none "
          f"{np.median(over):.2f}, 3 runs / shared {np.median(saving):.2f} "
          f"(median of {repeats})", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats")
    args = parser.parse_args()
    repeats = 2 if args.quick else 5
    measure("imaging", 300, repeats)
    measure("gaussian", 100, repeats)


if __name__ == "__main__":
    main()
