"""Benchmark of the truth module: BP truths, and LASSO over 16 tau with a Parameter vs rebuilding.

Run: ``python benchmarks/bench_truth.py`` (``--quick`` for smaller instances,
``--formulations`` to add the formulation measurements behind the choices in
``benchharness/truth/lasso_truth.py``). Prints one table; nothing is asserted.

Rows:

* ``bp``: the whole :func:`benchharness.truth.basis_pursuit` on the paper's 100 x 1681
  complex array-imaging instance (4 scatterers) and on a real 500 x 2000 Gaussian
  instance, split into conditioning, CVXPY canonicalization, Clarabel's solve, the
  second solver, and the certificate; with the distance of Clarabel's raw x and of
  the returned truth to the planted x (the accuracy each reaches).
* ``lasso16``: the primary (CVXPY + Clarabel) over 16 tau, once with one
  :class:`~benchharness.truth.LassoProgram` whose tau is a ``cp.Parameter`` (DPP:
  canonicalized once), once rebuilding the program for every tau; same run, same
  data, and the ratio. Only the primary is timed: the second solver and the
  certificate cost the same either way and would only dilute the ratio.
* ``lasso16``, third figure: the same 16 solves by the working-set loop
  (:mod:`benchharness.truth.working_set`, the default of :func:`bh.truth.lasso`).
* ``truth16``: the whole :func:`benchharness.truth.lasso` over the 16 tau (working
  sets, second solver, certificates), with its statuses.
* ``form`` (``--formulations``): one LASSO solve per formulation.
* ``bpdn`` (``--bpdn``; issue 25): :func:`benchharness.truth.bpdn` cold (cache off) on
  Gaussian 1000 x 5000 (k = 40, beta = 0.01) at sigma = the noise's norm, against the
  batched FISTA sweep (16 tau x 500 iterations, a fresh copy) in the same run: both
  wall times, their ratio, the status and where the time went.
* ``bp-cg`` (``--cg``; issue 13): :func:`benchharness.truth.basis_pursuit` by column
  generation (the default) on Gaussian 1000 x 5000 (k = 40) with beta in {0, 0.01} and
  on the imaging instance: wall time cold (cache off), the batched FISTA sweep
  (16 tau x 500 iterations, on a fresh copy of the problem) in the same run, their
  ratio, the status, and the distance to one CVXPY + Clarabel solve on all n columns
  (``full_bp`` here, the tests' reference; ``--no-full`` skips it: 6 minutes per
  Gaussian instance). scikit-learn (the LARS
  second solver) is imported before either clock starts, as benchharness is for
  FISTA: a process pays it once (about 1 s), whatever the size of the problem.
  Run it with ``OPENBLAS_NUM_THREADS=1`` on a shared machine: the header prints the
  BLAS threads, and the sweep (BLAS-3) and the homotopy (BLAS-2, one product per
  step) gain differently from threads.
* ``scale`` (``--scale``; issue 26): the three truths at realistic sparsity on partial
  DCT operators -- ``certified`` 10^5 x 10^6 with k = 1000 (BP), a drawn 2e4 x 1e5 with
  k = 1000 (BP), and BPDN of a noisy 2e4 x 1e5 with k = 500, beta = 0.02 at sigma = the
  noise's expected norm (``beta ||b||``) -- each in a fresh process (cache off): the
  draw's and the truth's wall time, the status, the working set, how its rows were
  compressed, and the process's peak memory (``ru_maxrss``, draw included). Every solver
  call is limited to the 60 s budget (``time_limit``), so a size beyond it ends
  ``timeout`` (or ``solver_failed`` at the Gram bound) with the working set it reached.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import time
import warnings

import cvxpy as cp
import numpy as np
import sklearn.linear_model  # noqa: F401  (imported before any clock: see bench_bp_cg)

import benchharness as bh
from benchharness.truth import LassoProgram, TruthSettings, working_set
from benchharness.truth.conditioning import condition
from benchharness.truth.solvers import versions

ROWS: list[tuple[str, str, str]] = []


def row(what: str, instance: str, figures: str) -> None:
    ROWS.append((what, instance, figures))
    print(f"  {what:<9} {instance:<32} {figures}", flush=True)


def rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def bench_bp(name: str, p: bh.Problem) -> None:
    t0, c0 = time.perf_counter(), time.process_time()
    t = bh.truth.basis_pursuit(p, cache=False)
    total, total_cpu = time.perf_counter() - t0, time.process_time() - c0
    i = t.info
    raw = i.get("primary_to_truth", float("nan"))
    row("bp", name,
        f"CPU {total_cpu:6.2f} s; wall {total:6.2f} s = "
        f"conditioning {i['conditioning_seconds']:.2f} + "
        f"canonicalize {i['canonicalize_seconds']:.2f} + solve {i['solve_seconds']:.2f} "
        f"({i['primary_iterations']} it) + second {t.second_solver} {t.second_seconds:.2f} + "
        f"certificate {i['certificate_seconds']:.2f} | status {t.status} | "
        f"rows {i['compressed_rows']}/{i['rows']} | Clarabel raw x to truth {raw:.1e}, "
        f"truth to planted {rel(t.x, p.x_true):.1e}")


def _lasso_problem(p: bh.Problem) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Conditioned data as the truth module builds it, and 16 tau' (alpha log-spaced)."""
    if p.is_operator:
        raise TypeError("dense problems only")
    s = p.singular_values
    U = p.range_basis(0.0)
    c = condition(p.A, p.y, compress=True, svd=(U, s[: U.shape[1]]))
    alphas = np.logspace(-3, -0.3, 16)
    return c.A, c.y, np.array([c.tau_in(t) for t in p.tau(alphas)])


def bench_lasso16(name: str, p: bh.Problem) -> None:
    A, y, taus = _lasso_problem(p)
    settings = TruthSettings.for_data(is_complex=p.is_complex)
    # Parameter (one program for all tau) and rebuild (a new program, hence a new
    # canonicalization, per tau), interleaved tau by tau so that a change in the
    # machine's load hits both alike; CPU time is the fairer clock on a shared machine.
    prog = LassoProgram(A, y)
    wall = {"param": 0.0, "rebuild": 0.0}
    cpu = {"param": 0.0, "rebuild": 0.0}
    outs, rebuilt = [], []
    for t in taus:
        for how in ("param", "rebuild"):
            w0, c0 = time.perf_counter(), time.process_time()
            o = prog.solve(t, settings) if how == "param" else LassoProgram(A, y).solve(t, settings)
            wall[how] += time.perf_counter() - w0
            cpu[how] += time.process_time() - c0
            (outs if how == "param" else rebuilt).append(o)
    compile_first = outs[0].setup_seconds
    compile_rest = float(np.mean([o.setup_seconds for o in outs[1:]]))
    rebuild_compile = float(np.mean([o.setup_seconds for o in rebuilt]))
    worst = max(_dist(a.x, b.x) for a, b in zip(outs, rebuilt, strict=True))
    # Working sets: the same 16 solves, on a few columns each
    w0, c0 = time.perf_counter(), time.process_time()
    runs = working_set.solve_lasso(A, y, taus, settings)
    ws_wall, ws_cpu = time.perf_counter() - w0, time.process_time() - c0
    ws_worst = max(_dist(r.outcome.x, o.x) for r, o in zip(runs, outs, strict=True))
    sizes = [r.columns.size for r in runs]
    row("lasso16", name,
        f"Parameter {wall['param']:6.1f} s wall / {cpu['param']:6.1f} s CPU (canonicalize "
        f"first {compile_first:.2f}, later {compile_rest:.3f} each) | rebuild "
        f"{wall['rebuild']:6.1f} s / {cpu['rebuild']:6.1f} s (canonicalize "
        f"{rebuild_compile:.2f} each) | rebuild / Parameter = {cpu['rebuild'] / cpu['param']:.2f}x "
        f"CPU, {wall['rebuild'] / wall['param']:.2f}x wall (answers equal to {worst:.0e}) | "
        f"working sets {ws_wall:6.1f} s / {ws_cpu:6.1f} s, {min(sizes)}-{max(sizes)} of "
        f"{A.shape[1]} columns: Parameter / working sets = {cpu['param'] / ws_cpu:.1f}x CPU "
        f"(raw x within {ws_worst:.0e}) | statuses {sorted({o.status for o in outs})}")


def bench_truth16(name: str, p: bh.Problem) -> None:
    alphas = np.logspace(-3, -0.3, 16)
    t0, c0 = time.perf_counter(), time.process_time()
    truths = bh.truth.lasso(p, p.tau(alphas), cache=False)
    total, total_cpu = time.perf_counter() - t0, time.process_time() - c0
    statuses = {s: sum(t.status == s for t in truths) for s in {t.status for t in truths}}
    row("truth16", name,
        f"bh.truth.lasso, 16 tau: CPU {total_cpu:6.2f} s, wall {total:6.2f} s "
        f"(primary {sum(t.seconds for t in truths):.2f}, "
        f"second {sum(t.second_seconds for t in truths):.2f}) | statuses {statuses} | "
        f"max KKT {max(t.certificate.get('kkt_residual', np.nan) for t in truths):.1e}")


def _dist(a: np.ndarray | None, b: np.ndarray | None) -> float:
    if a is None or b is None:
        return float("nan")
    return float(np.linalg.norm(a - b) / max(np.linalg.norm(b), 1.0))


def bench_formulations(p_real: bh.Problem, p_complex: bh.Problem) -> None:
    A, y, taus = _lasso_problem(p_real)
    settings = TruthSettings.for_data(is_complex=False)
    for form in ("residual", "gram"):
        t0 = time.perf_counter()
        o = LassoProgram(A, y, formulation=form).solve(taus[8], settings)
        row("form", f"real {p_real.m}x{p_real.n}",
            f"{form:<8} {time.perf_counter() - t0:6.2f} s (canonicalize "
            f"{o.setup_seconds:.2f}, {o.iterations} it, {o.status})")
    A, y, taus = _lasso_problem(p_complex)
    tau = cp.Parameter(nonneg=True, value=float(taus[8]))
    x = cp.Variable(A.shape[1], complex=True)
    native = cp.Problem(cp.Minimize(tau * cp.norm1(x) + 0.5 * cp.sum_squares(A @ x - y)))
    t0 = time.perf_counter()
    native.get_problem_data(cp.CLARABEL)
    t_native = time.perf_counter() - t0
    t0 = time.perf_counter()
    LassoProgram(A, y).problem.get_problem_data(cp.CLARABEL)
    t_embed = time.perf_counter() - t0
    row("form", f"complex {p_complex.m}x{p_complex.n}",
        f"canonicalization: CVXPY complex variable {t_native:.2f} s, real embedding "
        f"{t_embed:.2f} s")


def full_bp(p: bh.Problem) -> np.ndarray | None:
    """BP in one CVXPY + Clarabel solve on all n columns (scaled, rows compressed), raw x."""
    A = p.dense()
    c = condition(A, p.y, compress=True)
    x = cp.Variable(p.n, complex=p.is_complex)
    prob = cp.Problem(cp.Minimize(cp.norm1(x)), [c.A @ x == c.y])
    prob.solve(solver=cp.CLARABEL, **TruthSettings.for_data(
        is_complex=p.is_complex).clarabel_options())
    return None if x.value is None else c.x_out(np.asarray(x.value))


def bench_bp_cg(name: str, make, full: bool) -> None:
    """BP truth by column generation against the FISTA sweep it judges, same run."""
    p = make()
    t0 = time.perf_counter()
    t = bh.truth.basis_pursuit(p, cache=False)
    wall = time.perf_counter() - t0
    q = make()  # a fresh copy: nothing cached (||A||) is shared between the two
    t0 = time.perf_counter()
    bh.solve(q, "fista", alpha=np.logspace(-3, -0.3, 16), max_iter=500, tol=0)
    sweep = time.perf_counter() - t0
    i = t.info
    dist = "not run"
    if full:
        t0 = time.perf_counter()
        f = full_bp(p)
        full_wall = time.perf_counter() - t0
        d = (float(np.linalg.norm(t.x - f) / np.linalg.norm(f))
             if t.x is not None and f is not None else float("nan"))
        dist = f"{d:.1e} (raw Clarabel x; full solve {full_wall:.1f} s = {full_wall / wall:.0f}x)"
    row("bp-cg", name,
        f"wall {wall:6.2f} s | FISTA sweep 16 tau x 500 it {sweep:6.2f} s | ratio "
        f"{wall / sweep:.2f} | status {t.status} | to full solve {dist} | W {i['working_set']}"
        f"/{p.n} in {i['working_set_rounds']} round(s) {i['restricted_forms']}, initial "
        f"{i['initial']} | second {t.second_solver} {t.second_seconds:.2f} s | primary "
        f"{t.seconds:.2f} s ({i['primary_iterations']} it) | certificate "
        f"{i['certificate_seconds']:.2f} s | conditioning {i['conditioning_seconds']:.2f} s")


def bench_bpdn(name: str, make) -> None:
    """The BPDN truth at sigma = ||e|| against the FISTA sweep it judges, same run."""
    p = make()
    sigma = float(np.linalg.norm(p.noise))
    t0 = time.perf_counter()
    t = bh.truth.bpdn(p, sigma, cache=False)
    wall = time.perf_counter() - t0
    q = make()
    t0 = time.perf_counter()
    bh.solve(q, "fista", alpha=np.logspace(-3, -0.3, 16), max_iter=500, tol=0)
    sweep = time.perf_counter() - t0
    i = t.info
    row("bpdn", name,
        f"wall {wall:6.2f} s | FISTA sweep 16 tau x 500 it {sweep:6.2f} s | ratio "
        f"{wall / sweep:.2f} | status {t.status} | W {i['working_set']}/{p.n} in "
        f"{i['working_set_rounds']} round(s), |S| {np.count_nonzero(t.x)} | primary "
        f"{t.seconds:.2f} s ({i['primary_iterations']} it) | second {t.second_solver} "
        f"{t.second_seconds:.2f} s | certificate {i['certificate_seconds']:.2f} s | "
        f"conditioning {i['conditioning_seconds']:.2f} s | sigma residual "
        f"{t.certificate.get('sigma_residual', float('nan')):.1e}")


#: Seconds each ``--scale`` truth is to finish in (issue 26), given to every solver call.
SCALE_BUDGET = 60.0

#: The ``--scale`` figures: (name, family, parameters, truth).
SCALE = {
    "certified-1e5x1e6-k1000": ("certified", dict(seed=3, matrix="partial_dct", m=100_000,
                                                  n=1_000_000, k=1000), "bp"),
    "partial_dct-2e4x1e5-k1000": ("partial_dct", dict(seed=0, m=20_000, n=100_000, k=1000),
                                  "bp"),
    "bpdn-2e4x1e5-k500-beta0.02": ("partial_dct", dict(seed=0, m=20_000, n=100_000, k=500,
                                                       beta=0.02), "bpdn"),
}


def scale_one(name: str) -> None:
    """One ``--scale`` figure in this process; one JSON line on stdout."""
    family, params, kind = SCALE[name]
    t0 = time.perf_counter()
    p = bh.instances.make(family, **params)
    draw = time.perf_counter() - t0
    t0 = time.perf_counter()
    # each solver call gets the figure's whole budget: a size beyond it ends ``timeout``
    if kind == "bpdn":
        t = bh.truth.bpdn(p, float(params["beta"]) * float(np.linalg.norm(p.b)), cache=False,
                          time_limit=SCALE_BUDGET)
    else:
        t = bh.truth.basis_pursuit(p, cache=False, time_limit=SCALE_BUDGET)
    wall = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # KiB on Linux
    err = (float(np.linalg.norm(t.x - p.x_true) / np.linalg.norm(p.x_true))
           if t.x is not None and kind == "bp" else float("nan"))
    print(json.dumps(dict(draw=draw, wall=wall, status=str(t.status), peak_mb=peak,
                          working_set=t.info.get("working_set"),
                          compression=t.info.get("compression"),
                          end=t.info.get("working_set_end"), to_planted=err,
                          message=t.message)))


def bench_scale() -> None:
    """The three scale figures, each in a fresh process (its own peak memory)."""
    for name in SCALE:
        out = subprocess.run([sys.executable, __file__, "--scale-one", name],
                             capture_output=True, text=True, check=False)
        lines = out.stdout.strip().splitlines()
        if out.returncode != 0 or not lines:
            row("scale", name, f"failed: {out.stderr.strip().splitlines()[-1:]}")
            continue
        f = json.loads(lines[-1])
        row("scale", name,
            f"truth {f['wall']:6.1f} s | status {f['status']} | draw {f['draw']:5.1f} s | "
            f"peak {f['peak_mb']:.0f} MB | W {f['working_set']} ({f['compression']}, "
            f"{f['end']}) | to planted {f['to_planted']:.1e} | {f['message'][:120]}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true",
                    help="a 200 x 800 Gaussian instead of 500 x 2000")
    ap.add_argument("--formulations", action="store_true",
                    help="also time the LASSO formulations (slow: CVXPY's complex path)")
    ap.add_argument("--cg", action="store_true",
                    help="only the column-generation BP rows (issue 13)")
    ap.add_argument("--bpdn", action="store_true",
                    help="only the BPDN row (issue 25)")
    ap.add_argument("--no-full", action="store_true",
                    help="with --cg: skip the full-size solves (the 1e-9 comparison)")
    ap.add_argument("--scale", action="store_true",
                    help="only the scale rows (issue 26): partial DCT at k = 1000")
    ap.add_argument("--scale-one", choices=sorted(SCALE), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.scale_one:
        scale_one(args.scale_one)
        return
    m, n = (200, 800) if args.quick else (500, 2000)
    print(f"# bench_truth: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
          f"load {os.getloadavg()[0]:.1f}, OPENBLAS_NUM_THREADS "
          f"{os.environ.get('OPENBLAS_NUM_THREADS', 'unset')}; "
          + ", ".join(f"{k} {v}" for k, v in versions().items()))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the imaging matrix's RankDeficiencyWarning
        imaging = bh.instances.make("array_imaging", seed=0)
        imaging_noisy = bh.instances.make("array_imaging", seed=0, beta=0.05)
    gauss = bh.instances.make("gaussian", seed=0, m=m, n=n, k=m // 10)
    gauss_noisy = bh.instances.make("gaussian", seed=0, m=m, n=n, k=m // 10, beta=0.05)
    print(f"  {'what':<9} {'instance':<32} figures")
    if args.scale:
        bench_scale()
        return
    if args.bpdn:
        bench_bpdn("gaussian 1000x5000 k=40 beta=0.01",
                   lambda: bh.instances.make("gaussian", seed=0, m=1000, n=5000, k=40,
                                             beta=0.01))
        return
    if args.cg:
        for beta in (0.0, 0.01):
            bench_bp_cg(f"gaussian 1000x5000 k=40 beta={beta:g}",
                        lambda beta=beta: bh.instances.make("gaussian", seed=0, m=1000, n=5000,
                                                            k=40, beta=beta),
                        not args.no_full)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            bench_bp_cg("imaging 100x1681 complex",
                        lambda: bh.instances.make("array_imaging", seed=0), not args.no_full)
        return
    bench_bp("imaging 100x1681 complex", imaging)
    bench_bp(f"gaussian {m}x{n} real", gauss)
    bench_lasso16("imaging 100x1681 beta=0.05", imaging_noisy)
    bench_lasso16(f"gaussian {m}x{n} beta=0.05", gauss_noisy)
    bench_truth16("imaging 100x1681 beta=0.05", imaging_noisy)
    bench_truth16(f"gaussian {m}x{n} beta=0.05", gauss_noisy)
    if args.formulations:
        small = bh.instances.make("gaussian", seed=0, m=200, n=800, k=20, beta=0.05)
        bench_formulations(small, imaging_noisy)


if __name__ == "__main__":
    main()
