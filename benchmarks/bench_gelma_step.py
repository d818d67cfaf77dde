"""GeLMA's default step against hand-tuning: iterations to 1e-6 of the exact BP solution.

For every instance and alpha in {0.5, 2, 20, 200}: the default (the support rule), the
conservative whole-matrix rule, and every fixed point of the grid dt in {0.25, 0.5,
0.75, 0.9} x s in {0.5, 0.75, 1, 1.5, 2}, where s = c max_j ||a_j|| (c the scale of A
and y). A run is "reached" when ||x_k - x_bp|| / ||x_bp|| <= 1e-6 within the budget;
the table gives the default, the best fixed point and the ratio default / best.
Iterations are counted, not timed, so the figures do not depend on the machine's load.

    python benchmarks/bench_gelma_step.py [--budget N] [--jobs J] [--only NAME ...]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import warnings
from concurrent.futures import ProcessPoolExecutor

import numpy as np

import benchharness as bh

ALPHAS = (0.5, 2.0, 20.0, 200.0)
DTS = (0.25, 0.5, 0.75, 0.9)
SS = (0.5, 0.75, 1.0, 1.5, 2.0)
EPS = 1e-6


def _scaled(p: bh.Problem, f: float) -> bh.Problem:
    return bh.Problem(p.A * f, p.y * f, x_true=p.x_true)


def _make(name: str) -> bh.Problem:
    mk = bh.instances.make
    small = dict(seed=0, m=80, n=300, k=8)
    table = {
        "gaussian": lambda: mk("gaussian", **small),
        "gaussian raw columns": lambda: mk("gaussian", normalize=False, **small),
        "gaussian complex": lambda: mk("gaussian", complex=True, **small),
        "bernoulli": lambda: mk("bernoulli", **small),
        "certified": lambda: mk("certified", **small),
        "certified complex": lambda: mk("certified", complex=True, **small),
        "partial_dct 128 x 512": lambda: mk("partial_dct", seed=0, m=128, n=512, k=8),
        "imaging h=1 raw": lambda: mk("array_imaging"),
        "imaging h=1 unit columns": lambda: mk("array_imaging", normalize=True),
        "imaging h=0.5 raw": lambda: mk("array_imaging", h=0.5),
        "imaging h=0.5 unit columns": lambda: mk("array_imaging", h=0.5, normalize=True),
        "gaussian, A and y x 1e-5": lambda: _scaled(mk("gaussian", **small), 1e-5),
        "gaussian, A and y x 1e5": lambda: _scaled(mk("gaussian", **small), 1e5),
    }
    return table[name]()


NAMES = ("gaussian", "gaussian raw columns", "gaussian complex", "bernoulli", "certified",
         "certified complex", "partial_dct 128 x 512", "imaging h=1 raw",
         "imaging h=1 unit columns", "imaging h=0.5 raw", "imaging h=0.5 unit columns",
         "gaussian, A and y x 1e-5", "gaussian, A and y x 1e5")

#: The h = 0.5 grids are the slowest (most grid points oscillate for the whole budget) and
#: nothing reaches 1e-6 there at alpha >= 20 within 20000 iterations but one point: a
#: smaller budget keeps the benchmark to minutes.
SMALL_BUDGET = {"imaging h=0.5 raw": 8000, "imaging h=0.5 unit columns": 8000}


def _iterations(p: bh.Problem, x_bp: np.ndarray, budget: int,
                **settings) -> tuple[list[float], list[str], list]:
    """Iterations to EPS of x_bp per alpha (inf: not within the budget), the statuses and
    the traces."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # grid points outside the stable region warn
        traces = bh.solve(p, "gelma", alpha=list(ALPHAS), max_iter=budget, tol=1e-13,
                          references={"x_bp": x_bp}, **settings)
    out = []
    for t in traces:
        k = t.first_reached["x_bp"].get(EPS)
        out.append(float(k) if k is not None else math.inf)
    return out, [t.status for t in traces], traces


def measure(name: str, budget: int) -> dict:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        p = _make(name)
        truth = bh.truth.basis_pursuit(p)
    A = p.dense()
    colmax = float(np.max(np.linalg.norm(A, axis=0)))
    default, status, traces = _iterations(p, truth.x, budget)
    whole, _, _ = _iterations(p, truth.x, budget, step_rule="whole_matrix")
    grid = {}
    for dt in DTS:
        for s in SS:
            grid[f"{dt:g}, {s:g}"] = _iterations(p, truth.x, budget, step_rule="fixed",
                                                 dt=dt, scale=s / colmax)[0]
    rows = []
    for i, a in enumerate(ALPHAS):
        best_key = min(grid, key=lambda key: grid[key][i])
        rows.append({
            "instance": name, "alpha": a, "default": default[i], "status": status[i],
            "whole_matrix": whole[i], "best": grid[best_key][i], "best_at": best_key,
            "backoffs": traces[i].info["backoffs"], "dt": traces[i].info["dt"],
            "truth": truth.status,
        })
    return {"instance": name, "rows": rows}


def _fmt(v: float) -> str:
    return "—" if math.isinf(v) else f"{v:.0f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--budget", type=int, default=20000, help="iterations per run")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--only", nargs="*", default=None, help="instance names")
    ap.add_argument("--json", default=None, help="also write the rows to this file")
    args = ap.parse_args()
    names = list(args.only or NAMES)
    names.sort(key=lambda n: n not in SMALL_BUDGET)  # the slowest first, in parallel
    budgets = [min(args.budget, SMALL_BUDGET.get(n, args.budget)) for n in names]
    results = []
    with ProcessPoolExecutor(args.jobs) as pool:
        for res in pool.map(measure, names, budgets):
            results.append(res)
            print(f"# {res['instance']}: done", file=sys.stderr, flush=True)
    order = {n: i for i, n in enumerate(args.only or NAMES)}
    results.sort(key=lambda res: order[res["instance"]])
    rows = [r for res in results for r in res["rows"]]
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)
    small = ", ".join(f"{n}: {b}" for n, b in SMALL_BUDGET.items())
    print(f"iterations to {EPS:g} of x_bp (budget {args.budget}; {small}; "
          "— = not reached)\n")
    print("| instance | α | default (dt) | whole matrix | best fixed (dt, s) | default / best |")
    print("| --- | --- | --- | --- | --- | --- |")
    worst = 0.0
    for r in rows:
        if math.isinf(r["best"]):
            ratio = "— (no grid point)" if not math.isinf(r["default"]) else "—"
        else:
            q = r["default"] / r["best"]
            worst = max(worst, q)
            ratio = f"{q:.2f}"
        bo = f", {r['backoffs']} back-offs" if r["backoffs"] else ""
        print(f"| {r['instance']} | {r['alpha']:g} | {_fmt(r['default'])} ({r['dt']:.2g}{bo}) "
              f"| {_fmt(r['whole_matrix'])} | {_fmt(r['best'])} ({r['best_at']}) | {ratio} |")
    diverged = [r for r in rows if r["status"] == "diverged"]
    print(f"\nworst default / best: {worst:.2f}; default diverged in {len(diverged)} runs")


if __name__ == "__main__":
    main()
