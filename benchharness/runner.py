"""The runner: plan a case into jobs, execute them somewhere, record each finished cell.

Three steps, each its own function:

* :func:`plan` expands the case into cells and groups them: one :class:`ProblemJob`
  per problem (instance x beta x seed) computes its truths once (BP, and LASSO at every
  tau some LASSO method needs), and one :class:`Batch` per (problem, algorithm) runs all
  alphas of that algorithm in one call of its batched function.
* :func:`execute` runs the jobs on a :class:`Backend` -- in this process, in local
  worker processes, or on a Dask cluster -- and yields events as they finish: a
  problem's batches start once its truths are known, and carry them along.
* :func:`record` writes each finished cell to the run folder (atomically, as it comes)
  and reports progress.

:func:`run_case` strings the three together with the manifest, ``--resume`` (cells
with a record are not planned again) and the final merge.

Failures stay in their cells: an exception in a solver or plugin, a crashed worker, a
batch over its wall-clock limit become rows with a ``status`` and the ``error`` text.
The limit is hard: a limited batch runs in a child process that is killed at the
deadline. A batch of k cells gets k times ``cell_timeout``; when it is killed its cells
are retried one by one, each with ``cell_timeout``, so one stuck alpha does not take
the others with it.
"""

from __future__ import annotations

import math
import multiprocessing as mp
import os
import pickle
import platform
import subprocess
import sys
import threading
import time
import traceback
import warnings
from collections import Counter, deque
from collections.abc import Callable, Collection, Iterable, Iterator, Mapping, Sequence
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass, field, replace
from datetime import UTC, datetime
from multiprocessing.connection import Connection
from multiprocessing.connection import wait as wait_connections
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import pandas as pd

from .case import Case, Cell, InstanceSpec, ProblemKey, parse_case, problem_key
from .errors import BenchharnessError, InvalidCase, InvalidRun
from .metrics import CellTruths, ProblemFacts, RowContext, cell_history, cell_row, failed_row
from .problem import Problem
from .store import RunFolder, write_solution
from .truth.result import Truth

__all__ = [
    "ProblemJob",
    "Batch",
    "Plan",
    "JobSettings",
    "CellRecord",
    "Started",
    "Finished",
    "Backend",
    "InProcess",
    "LocalProcesses",
    "DaskBackend",
    "RunOptions",
    "RunSummary",
    "Progress",
    "plan",
    "check_instances",
    "Preflight",
    "solve_truths",
    "run_batch",
    "execute",
    "record",
    "run_case",
    "resume_case",
    "cache_dir",
    "open_backend",
    "FAILING_STATUSES",
    "CACHE_ENV",
    "cpu_count",
    "describe",
]

#: Cell statuses that count as failures (``--fail-on-error``).
FAILING_STATUSES = ("failed", "timeout", "diverged")

#: The environment variable naming the truth cache when the case does not.
CACHE_ENV = "BENCHHARNESS_CACHE"

#: The truth cache's folder name, next to the run folder, when neither case nor
#: environment names one: runs written to the same place share their truths.
DEFAULT_CACHE_NAME = ".benchharness-cache"


# -- plan ------------------------------------------------------------------------------------

@dataclass(frozen=True)
class ProblemJob:
    """The truths of one problem: BP, and LASSO at the taus of ``lasso_alphas``."""

    instance: InstanceSpec
    seed: int
    beta: float
    lasso_alphas: tuple[float, ...]

    @property
    def key(self) -> ProblemKey:
        return problem_key(self.instance, self.seed, self.beta)

    @property
    def label(self) -> str:
        return f"truths {self.instance.name} beta={self.beta:g} seed={self.seed}"


@dataclass(frozen=True)
class Batch:
    """All alphas of one algorithm on one problem: one call of the batched function."""

    cells: tuple[Cell, ...]  # ascending alpha, same problem and algorithm

    @property
    def first(self) -> Cell:
        return self.cells[0]

    @property
    def alphas(self) -> tuple[float, ...]:
        return tuple(c.alpha for c in self.cells)

    @property
    def label(self) -> str:
        c = self.first
        alphas = ",".join(f"{a:g}" for a in self.alphas)
        return (f"{c.algorithm.name} alpha={alphas} {c.instance.name} "
                f"beta={c.beta:g} seed={c.seed}")

    @property
    def seed_sequence(self) -> np.random.SeedSequence:
        """The batch's random stream, from its cells' ids (for algorithms taking ``rng``)."""
        return np.random.SeedSequence([int(c.cell_id, 16) for c in self.cells])

    def split(self) -> list[Batch]:
        return [Batch((c,)) for c in self.cells]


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
    groups: dict[ProblemKey, dict[str, list[Cell]]] = {}
    instances: dict[ProblemKey, Cell] = {}
    for cell in case.cells():
        if cell.cell_id in skip:
            continue
        instances.setdefault(cell.problem_key, cell)
        by_algorithm = groups.setdefault(cell.problem_key, {})
        by_algorithm.setdefault(cell.algorithm.name, []).append(cell)
    problems = []
    batches: dict[ProblemKey, tuple[Batch, ...]] = {}
    for key, by_algorithm in groups.items():
        first = instances[key]
        lasso = sorted({c.alpha for cells in by_algorithm.values() for c in cells
                        if c.algorithm.solves == "lasso"})
        problems.append(ProblemJob(first.instance, first.seed, first.beta, tuple(lasso)))
        batches[key] = tuple(Batch(tuple(sorted(cells, key=lambda c: c.alpha)))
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


def check_instances(case: Case) -> Preflight:
    """Build every instance configuration once: parameters its family refuses are a case
    error now (``InvalidCase``), not a column of failed rows later."""
    facts: dict[tuple[str, str], ProblemFacts] = {}
    problems: dict[ProblemKey, Problem] = {}
    for group in case.groups:
        seed, beta = group.seeds[0], group.betas[0]
        for spec in group.specs:
            try:
                problem = spec.make(seed=seed, beta=beta)
            except BenchharnessError as exc:
                raise InvalidCase(f"{case.source}: {spec.where} ({spec.name}): {exc}") from None
            facts[(spec.family, spec.params_json)] = ProblemFacts.of(problem)
            problems[problem_key(spec, seed, beta)] = problem
    return Preflight(facts, problems)


# -- the work a job does (in whichever process runs it) --------------------------------------
@dataclass(frozen=True)
class JobSettings:
    """Run-level settings every job needs."""

    context: RowContext
    cache: str | None
    time_limit: float = 600.0


@dataclass(frozen=True)
class TruthOutcome:
    """A problem job's result: the problem and its truths, or why it could not be built.

    The problem travels on to its batches, so each problem is built (and its norm found)
    once; ``facts`` stay behind for rows of cells that produce no trace.
    """

    facts: ProblemFacts | None
    bp: Truth | None
    lasso: Mapping[float, Truth] = field(default_factory=dict)
    error: str = ""
    problem: Problem | None = None


@dataclass(frozen=True)
class CellRecord:
    """One finished cell: its row and its history (None when it produced no trace)."""

    row: dict[str, Any]
    history: pd.DataFrame | None = None
    #: the final iterate and the planted signal, kept for the report's image panels
    #: (only for n <= SOLUTION_MAX_N: vectors are not what the tables are for)
    x: np.ndarray | None = None
    x_true: np.ndarray | None = None


#: Cells with at most this many unknowns keep their final iterate in the run folder.
SOLUTION_MAX_N = 20_000


def describe(exc: BaseException) -> str:
    """``Type: message (at file.py:line in function)`` -- the error column's text."""
    text = f"{type(exc).__name__}: {exc}"
    frames = traceback.extract_tb(exc.__traceback__)
    if frames:
        f = frames[-1]
        text += f" (at {Path(f.filename).name}:{f.lineno} in {f.name})"
    return text


def _failed_truth(kind: str, exc: BaseException, tau: float | None = None) -> Truth:
    return Truth(kind=kind, x=None, objective=math.inf, status="solver_failed",  # type: ignore[arg-type]
                 tau=tau, message=describe(exc))


def solve_truths(job: ProblemJob, settings: JobSettings,
                 problem: Problem | None = None) -> TruthOutcome:
    """Build the problem (unless given); solve BP and LASSO at each tau, through the cache."""
    from . import truth

    if problem is None:
        try:
            problem = job.instance.make(seed=job.seed, beta=job.beta)
        except Exception as exc:  # a family that fails on this seed: the cells say so
            return TruthOutcome(None, None, error=f"building the problem: {describe(exc)}")
    try:
        bp = truth.basis_pursuit(problem, cache=settings.cache, time_limit=settings.time_limit)
    except Exception as exc:
        bp = _failed_truth("bp", exc)
    lasso: dict[float, Truth] = {}
    if job.lasso_alphas:
        taus = np.asarray(problem.tau(np.asarray(job.lasso_alphas)), dtype=float)
        try:
            solved = truth.lasso(problem, taus, cache=settings.cache,
                                 time_limit=settings.time_limit)
            lasso = dict(zip(job.lasso_alphas, solved, strict=True))
        except Exception as exc:
            lasso = {a: _failed_truth("lasso", exc, float(t))
                     for a, t in zip(job.lasso_alphas, taus, strict=True)}
    _ = problem.norm  # the step sizes of every method need it: find it once, here
    return TruthOutcome(ProblemFacts.of(problem), bp, lasso, problem=problem)


def cell_truths(cell: Cell, outcome: TruthOutcome) -> CellTruths:
    lasso = outcome.lasso.get(cell.alpha) if cell.algorithm.solves == "lasso" else None
    return CellTruths(bp=outcome.bp, lasso=lasso)


def _references(problem: Any, truths: Sequence[CellTruths], solves: str) -> Any:
    from .algorithms.references import References

    bp = truths[0].bp
    x_bp = None if bp is None else bp.x
    x_lasso = None
    if solves == "lasso":
        cols = [t.lasso.x if t.lasso is not None else None for t in truths]
        if all(c is not None for c in cols):
            x_lasso = np.stack(cols, axis=1)  # type: ignore[arg-type]
    return References(x_true=problem.x_true, x_bp=x_bp, x_lasso=x_lasso)


def _check_traces(traces: Any, k: int, function: str) -> list[Any]:
    from .algorithms.trace import Trace

    if not isinstance(traces, (list, tuple)) or len(traces) != k:
        got = f"{type(traces).__name__} of length {len(traces)}" if isinstance(
            traces, (list, tuple)) else type(traces).__name__
        raise TypeError(f"{function} must return a list of {k} Trace (one per tau), got {got}")
    for t in traces:
        if not isinstance(t, Trace):
            raise TypeError(f"{function} must return Trace objects, got {type(t).__name__}")
    return list(traces)


def run_batch(batch: Batch, truths: TruthOutcome, settings: JobSettings) -> list[CellRecord]:
    """Run one batched call and measure each of its cells.

    An exception of the algorithm (or a malformed return value) becomes a ``failed``
    row for every cell of the batch, with the exception's text.
    """
    from . import algorithms

    first = batch.first
    grid = first.algorithm
    per_cell = [cell_truths(c, truths) for c in batch.cells]
    ctx = settings.context
    problem = truths.problem
    if problem is None:  # its truth job died: build it here
        problem = first.instance.make(seed=first.seed, beta=first.beta)
    facts = ProblemFacts.of(problem)

    def failed(error: str, seconds: float = math.nan) -> list[CellRecord]:
        return [CellRecord(failed_row(c, facts, t, context=ctx, status="failed", error=error,
                                      seconds_algorithm=seconds))
                for c, t in zip(batch.cells, per_cell, strict=True)]

    start = time.perf_counter()
    try:
        spec = algorithms.get(grid.function)
        taus = np.asarray(problem.tau(np.asarray(batch.alphas)), dtype=float)
        kwargs: dict[str, Any] = dict(grid.settings)
        if _takes(spec.function, "rng"):
            kwargs["rng"] = np.random.default_rng(batch.seed_sequence)
        references = _references(problem, per_cell, grid.solves)
        start = time.perf_counter()
        traces = spec.function(problem, taus, max_iter=grid.max_iter, tol=grid.tol,
                               references=references, **kwargs)
        seconds = (time.perf_counter() - start) / len(batch.cells)
        traces = _check_traces(traces, len(batch.cells), grid.function)
    except Exception as exc:
        return failed(describe(exc), (time.perf_counter() - start) / len(batch.cells))
    records = []
    for cell, t, trace in zip(batch.cells, per_cell, traces, strict=True):
        row = cell_row(cell, problem, t, trace, context=ctx, seconds_algorithm=seconds)
        keep = problem.n <= SOLUTION_MAX_N
        records.append(CellRecord(row, cell_history(cell, trace),
                                  x=trace.x if keep else None,
                                  x_true=problem.x_true if keep else None))
    return records


def _takes(function: Callable[..., Any], name: str) -> bool:
    import inspect

    try:
        return name in inspect.signature(function).parameters
    except (TypeError, ValueError):
        return False


# -- backends: where jobs run ----------------------------------------------------------------
@dataclass(frozen=True)
class Done:
    value: Any


@dataclass(frozen=True)
class Failed:
    status: str  # "failed" or "timeout"
    error: str


Outcome = Done | Failed


class Backend(Protocol):
    """Runs ``fn(*args)`` jobs: at most ``capacity`` at a time, ``wait`` for any to finish."""

    capacity: int

    def start(self, fn: Callable[..., Any], args: tuple[Any, ...],
              limit: float | None) -> int: ...

    def wait(self) -> list[tuple[int, Outcome]]: ...

    def close(self) -> None: ...


def cpu_count() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def _call(fn: Callable[..., Any], args: tuple[Any, ...], blas_threads: int | None) -> Outcome:
    try:
        if blas_threads is None:
            return Done(fn(*args))
        from threadpoolctl import threadpool_limits

        with threadpool_limits(limits=blas_threads):
            return Done(fn(*args))
    except Exception as exc:
        return Failed("failed", describe(exc))


class InProcess:
    """Jobs run one at a time in this process (the default): no isolation, no time limit."""

    capacity = 1

    def __init__(self) -> None:
        self._done: list[tuple[int, Outcome]] = []
        self._next = 0

    def start(self, fn: Callable[..., Any], args: tuple[Any, ...], limit: float | None) -> int:
        if limit is not None:
            raise ValueError("InProcess cannot enforce a time limit; use LocalProcesses")
        self._next += 1
        self._done.append((self._next, _call(fn, args, None)))
        return self._next

    def wait(self) -> list[tuple[int, Outcome]]:
        done, self._done = self._done, []
        return done

    def close(self) -> None:
        self._done = []


def _exit_with_parent(poll: float = 1.0) -> None:
    """In a child: exit when the parent dies (a killed run leaves no orphans working)."""
    parent = os.getppid()

    def watch() -> None:
        while True:
            time.sleep(poll)
            if os.getppid() != parent:
                os._exit(3)

    threading.Thread(target=watch, name="exit-with-parent", daemon=True).start()


def _child_main(conn: Connection, sys_path: list[str], filters: list[Any],
                fn: Callable[..., Any], args: tuple[Any, ...], blas_threads: int | None) -> None:
    _exit_with_parent()
    sys.path[:0] = [p for p in sys_path if p not in sys.path]
    warnings.filters[:] = filters  # type: ignore[index]  # the parent's choice of warnings
    try:
        outcome = _call(fn, args, blas_threads)
        try:
            conn.send(outcome)
        except Exception as exc:  # an unpicklable result
            conn.send(Failed("failed", f"cannot send the result back: {describe(exc)}"))
    finally:
        conn.close()


_PRELOAD = ["benchharness.runner", "benchharness.truth", "benchharness.algorithms", "cvxpy"]


def _context() -> Any:
    """Children forked from a clean server process with the heavy imports done once."""
    if "forkserver" not in mp.get_all_start_methods():
        return mp.get_context("spawn")
    ctx = mp.get_context("forkserver")
    ctx.set_forkserver_preload(_PRELOAD)
    return ctx


@dataclass
class _Child:
    process: Any
    conn: Connection
    deadline: float | None
    limit: float | None


class LocalProcesses:
    """Each job in a fresh child process, at most ``jobs`` at a time; a job past its limit
    is killed. BLAS threads per child: the cores divided among the jobs."""

    def __init__(self, jobs: int, *, blas_threads: int | None = None):
        if jobs < 1:
            raise ValueError(f"jobs must be >= 1, got {jobs}")
        self.capacity = jobs
        self.blas_threads = blas_threads or max(1, cpu_count() // jobs)
        self._ctx = _context()
        self._running: dict[int, _Child] = {}
        self._next = 0

    def start(self, fn: Callable[..., Any], args: tuple[Any, ...], limit: float | None) -> int:
        recv, send = self._ctx.Pipe(duplex=False)
        process = self._ctx.Process(target=_child_main, daemon=True,
                                    args=(send, list(sys.path), list(warnings.filters), fn,
                                          args, self.blas_threads))
        process.start()
        send.close()
        self._next += 1
        deadline = None if limit is None else time.monotonic() + limit
        self._running[self._next] = _Child(process, recv, deadline, limit)
        return self._next

    def _finish(self, ticket: int) -> Outcome:
        child = self._running.pop(ticket)
        outcome: Outcome
        try:
            outcome = child.conn.recv() if child.conn.poll() else None  # type: ignore[assignment]
        except (EOFError, OSError):
            outcome = None  # type: ignore[assignment]
        child.conn.close()
        child.process.join()
        if outcome is None:
            code = child.process.exitcode
            outcome = Failed("failed", f"the worker process died (exit code {code})")
        return outcome

    def _kill(self, ticket: int) -> Outcome:
        child = self._running.pop(ticket)
        child.process.kill()
        child.process.join()
        child.conn.close()
        return Failed("timeout", f"killed at the wall-clock limit of {child.limit:g} s")

    def wait(self) -> list[tuple[int, Outcome]]:
        while self._running:
            deadlines = [c.deadline for c in self._running.values() if c.deadline is not None]
            timeout = None if not deadlines else max(0.0, min(deadlines) - time.monotonic())
            handles: dict[Any, int] = {}
            for ticket, child in self._running.items():
                handles[child.conn] = ticket
                handles[child.process.sentinel] = ticket
            ready = wait_connections(list(handles), timeout)
            finished = sorted({handles[h] for h in ready})
            out = [(t, self._finish(t)) for t in finished]
            now = time.monotonic()
            out += [(t, self._kill(t)) for t, c in list(self._running.items())
                    if c.deadline is not None and c.deadline <= now]
            if out:
                return out
        return []

    def close(self) -> None:
        for ticket in list(self._running):
            self._kill(ticket)


def _run_limited(fn: Callable[..., Any], args: tuple[Any, ...], limit: float,
                 blas_threads: int | None) -> Outcome:
    """Run one job in a child process killed after ``limit`` seconds (blocking).

    A daemonic process (a default Dask worker) may not start multiprocessing children;
    there the child is a fresh interpreter instead.
    """
    if not mp.current_process().daemon:
        pool = LocalProcesses(1, blas_threads=blas_threads)
        ticket = pool.start(fn, args, limit)
        for t, outcome in pool.wait():
            if t == ticket:
                return outcome
        raise RuntimeError("the child process vanished")  # wait() returns when it ends
    return _run_in_interpreter(fn, args, limit, blas_threads)


def _run_in_interpreter(fn: Callable[..., Any], args: tuple[Any, ...], limit: float,
                        blas_threads: int | None) -> Outcome:
    payload = pickle.dumps(list(sys.path)) + pickle.dumps((fn, args, blas_threads))
    proc = subprocess.Popen([sys.executable, "-c", _INTERPRETER_MAIN],
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE)
    try:
        out, _ = proc.communicate(payload, timeout=limit)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        return Failed("timeout", f"killed at the wall-clock limit of {limit:g} s")
    try:
        return pickle.loads(out)
    except Exception:
        return Failed("failed", f"the worker process died (exit code {proc.returncode})")


_INTERPRETER_MAIN = "from benchharness.runner import _interpreter_main; _interpreter_main()"


def _interpreter_main() -> None:
    """The fresh interpreter's side: one job from stdin, its outcome to stdout."""
    result = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)  # whatever the job prints goes to stderr, not into the result
    sys.path[:0] = [p for p in pickle.load(sys.stdin.buffer) if p not in sys.path]
    fn, args, blas_threads = pickle.load(sys.stdin.buffer)
    outcome = _call(fn, args, blas_threads)
    try:
        data = pickle.dumps(outcome)
    except Exception as exc:
        data = pickle.dumps(Failed("failed", f"cannot send the result back: {describe(exc)}"))
    result.write(data)
    result.close()


def _dask_job(fn: Callable[..., Any], args: tuple[Any, ...], limit: float | None,
              blas: Mapping[str, int]) -> Outcome:
    """A job on a Dask worker, with the BLAS threads its host can give each worker thread."""
    from distributed import get_worker

    threads = blas.get(get_worker().address)
    if limit is None:
        return _call(fn, args, threads)
    return _run_limited(fn, args, limit, threads)


class DaskBackend:
    """Jobs on a Dask distributed cluster; a limited job runs in a killable child process.

    BLAS threads per worker thread: the host's cores over the worker threads on that host.
    """

    def __init__(self, client: Any):
        info = client.scheduler_info(n_workers=-1)["workers"]
        if not info:
            raise InvalidRun(f"the Dask cluster at {client.scheduler.address} has no workers")
        cores = client.run(cpu_count)
        per_host: Counter[str] = Counter()
        for w in info.values():
            per_host[w["host"]] += int(w["nthreads"])
        self.blas = {addr: max(1, int(cores.get(addr, 1)) // per_host[w["host"]])
                     for addr, w in info.items()}
        self.capacity = 2 * sum(int(w["nthreads"]) for w in info.values())
        self.client = client
        self._futures: dict[Any, int] = {}
        self._next = 0

    def start(self, fn: Callable[..., Any], args: tuple[Any, ...], limit: float | None) -> int:
        self._next += 1
        future = self.client.submit(_dask_job, fn, args, limit, self.blas, pure=False)
        self._futures[future] = self._next
        return self._next

    def wait(self) -> list[tuple[int, Outcome]]:
        from distributed import wait

        if not self._futures:
            return []
        done, _ = wait(list(self._futures), return_when="FIRST_COMPLETED")
        out: list[tuple[int, Outcome]] = []
        for future in done:
            ticket = self._futures.pop(future)
            try:
                out.append((ticket, future.result()))
            except Exception as exc:  # the worker died, the job was lost
                out.append((ticket, Failed("failed", f"dask: {describe(exc)}")))
        return out

    def close(self) -> None:
        if self._futures:
            self.client.cancel(list(self._futures))
        self._futures = {}


# -- execute ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class Started:
    """A job was handed to the backend."""

    label: str


@dataclass(frozen=True)
class Finished:
    """Cells finished: their records, in the order of their batch."""

    records: tuple[CellRecord, ...]
    label: str


Event = Started | Finished


def _fallback(outcome: Outcome, facts: ProblemFacts, job: ProblemJob) -> TruthOutcome:
    """The truths of a problem whose job died: failed truths, facts from the preflight."""
    if isinstance(outcome, Done):
        return outcome.value
    bp = Truth(kind="bp", x=None, objective=math.inf, status="solver_failed",
               message=outcome.error)
    lasso = {a: Truth(kind="lasso", x=None, objective=math.inf, status="solver_failed",
                      message=outcome.error) for a in job.lasso_alphas}
    return TruthOutcome(replace(facts, tau_max=math.nan), bp, lasso)


def _failed_records(cells: Iterable[Cell], truths: TruthOutcome, facts: ProblemFacts,
                    ctx: RowContext, status: str, error: str) -> tuple[CellRecord, ...]:
    return tuple(CellRecord(failed_row(c, truths.facts or facts, cell_truths(c, truths),
                                       context=ctx, status=status, error=error))
                 for c in cells)


def execute(the_plan: Plan, settings: JobSettings, backend: Backend, *,
            preflight: Preflight, cell_timeout: float | None = None) -> Iterator[Event]:
    """Run the plan's jobs on ``backend``; yield :class:`Started` and :class:`Finished`.

    Batches go before truth jobs whenever a slot frees up, so cells finish (and are
    recorded) early. ``preflight`` (from :func:`check_instances`) gives problems already
    built, and stands in for a problem whose truth job died.
    """
    ctx = settings.context
    truth_queue = deque(the_plan.problems)
    ready: deque[tuple[Batch, TruthOutcome]] = deque()
    running: dict[int, tuple[ProblemJob | Batch, TruthOutcome | None]] = {}

    def shape(cell: Cell) -> ProblemFacts:
        return preflight.facts[(cell.instance.family, cell.instance.params_json)]

    while truth_queue or ready or running:
        while len(running) < backend.capacity and (ready or truth_queue):
            if ready:
                batch, truths = ready.popleft()
                limit = None if cell_timeout is None else cell_timeout * len(batch.cells)
                yield Started(batch.label)
                ticket = backend.start(run_batch, (batch, truths, settings), limit)
                running[ticket] = (batch, truths)
            else:
                job = truth_queue.popleft()
                yield Started(job.label)
                args = (job, settings, preflight.take(job.key))
                running[backend.start(solve_truths, args, None)] = (job, None)
        for ticket, outcome in backend.wait():
            item, carried = running.pop(ticket)
            if isinstance(item, ProblemJob):
                batches = the_plan.batches[item.key]
                fallback = shape(batches[0].first)
                found = _fallback(outcome, fallback, item)
                if found.facts is None:  # the problem could not be built
                    cells = [c for b in batches for c in b.cells]
                    yield Finished(_failed_records(cells, found, fallback, ctx, "failed",
                                                   found.error), item.label)
                else:
                    ready.extend((b, found) for b in batches)
                continue
            assert isinstance(item, Batch) and carried is not None
            if isinstance(outcome, Done):
                yield Finished(tuple(outcome.value), item.label)
            elif outcome.status == "timeout" and len(item.cells) > 1:
                ready.extendleft((b, carried) for b in reversed(item.split()))
            else:
                yield Finished(_failed_records(item.cells, carried, shape(item.first), ctx,
                                               outcome.status, outcome.error), item.label)


# -- record ----------------------------------------------------------------------------------
class Progress(Protocol):
    """What the runner tells a progress display."""

    def begin(self, total: int, done: int) -> None: ...

    def started(self, label: str) -> None: ...

    def advance(self, cells: int, label: str) -> None: ...

    def end(self) -> None: ...


class _Silent:
    def begin(self, total: int, done: int) -> None:
        pass

    def started(self, label: str) -> None:
        pass

    def advance(self, cells: int, label: str) -> None:
        pass

    def end(self) -> None:
        pass


def record(folder: RunFolder, events: Iterable[Event], progress: Progress) -> Counter[str]:
    """Write each finished cell to ``folder`` as it comes; count the statuses."""
    counts: Counter[str] = Counter()
    for event in events:
        if isinstance(event, Started):
            progress.started(event.label)
            continue
        for rec in event.records:
            if rec.x is not None:
                write_solution(folder, str(rec.row["cell_id"]), rec.x, x_true=rec.x_true)
            folder.write_cell(rec.row, rec.history)
            counts[str(rec.row["status"])] += 1
        progress.advance(len(event.records), event.label)
    return counts


# -- the manifest ----------------------------------------------------------------------------
_PACKAGES = ("benchharness", "numpy", "scipy", "pandas", "pyarrow", "pydantic", "threadpoolctl",
             "dask", "distributed")
_SOLVERS = ("cvxpy", "clarabel", "scs", "osqp", "highspy")


def _versions(names: Iterable[str]) -> dict[str, str | None]:
    from importlib.metadata import PackageNotFoundError, version

    out: dict[str, str | None] = {}
    for name in names:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = None
    return out


def _git(*args: str) -> str | None:
    root = Path(__file__).resolve().parent.parent
    try:
        done = subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True,
                              timeout=10, check=False)
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip() if done.returncode == 0 else None


def _machine() -> dict[str, Any]:
    from threadpoolctl import threadpool_info

    blas = [{k: lib.get(k) for k in ("user_api", "internal_api", "version", "num_threads",
                                     "threading_layer", "architecture")}
            for lib in threadpool_info()]
    return {
        "hostname": platform.node(),
        "platform": platform.platform(),
        "processor": platform.machine(),
        "python": platform.python_version(),
        "cpu_count": os.cpu_count(),
        "usable_cpus": cpu_count(),
        "blas": blas,
    }


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


def _provenance() -> dict[str, Any]:
    commit = _git("rev-parse", "HEAD")
    dirty = _git("status", "--porcelain") if commit else None
    return {
        "packages": _versions(_PACKAGES),
        "solvers": _versions(_SOLVERS),
        "git": {"commit": commit, "dirty": bool(dirty)} if commit else None,
        "machine": _machine(),
    }


# -- run -------------------------------------------------------------------------------------
@dataclass(frozen=True)
class RunOptions:
    """Where and how to execute: ``jobs`` local processes, or a Dask ``scheduler``."""

    jobs: int = 1
    scheduler: str | None = None  # an address, or "local" for a LocalCluster of ``jobs``
    cell_timeout: float | None = None

    def describe(self) -> dict[str, Any]:
        where = "in-process"
        if self.scheduler is not None:
            where = "dask"
        elif self.jobs > 1 or self.cell_timeout is not None:
            where = "processes"
        return {"executor": where, "jobs": self.jobs, "scheduler": self.scheduler,
                "cell_timeout": self.cell_timeout}


@dataclass(frozen=True)
class RunSummary:
    """What a run produced."""

    folder: RunFolder
    results: pd.DataFrame
    counts: Mapping[str, int]  # status -> cells, over the whole run
    ran: int  # cells run by this invocation (a resumed run skips the others)

    @property
    def failures(self) -> int:
        return sum(n for s, n in self.counts.items() if s in FAILING_STATUSES)


def cache_dir(case: Case, folder: RunFolder) -> str:
    """The truth cache: the case's ``[truth] cache``, else ``$BENCHHARNESS_CACHE``, else
    ``.benchharness-cache`` next to the run folder."""
    if case.truth.cache:
        return case.truth.cache
    env = os.environ.get(CACHE_ENV)
    if env:
        return env
    return str(folder.path.resolve().parent / DEFAULT_CACHE_NAME)


@contextmanager
def open_backend(options: RunOptions) -> Iterator[Backend]:
    """The backend the options ask for; whatever it started is stopped on the way out."""
    if options.scheduler is None:
        local: Backend = (InProcess() if options.jobs == 1 and options.cell_timeout is None
                          else LocalProcesses(options.jobs))
        try:
            yield local
        finally:
            local.close()
        return
    import dask
    from distributed import Client, LocalCluster

    with ExitStack() as stack:
        if options.scheduler == "local":
            # Non-daemonic workers may start the child processes that time limits need.
            with dask.config.set({"distributed.worker.daemon": False}):
                cluster = stack.enter_context(LocalCluster(
                    n_workers=options.jobs, threads_per_worker=1, processes=True,
                    dashboard_address=None))
            client = stack.enter_context(Client(cluster))
        else:
            try:
                client = stack.enter_context(Client(options.scheduler, timeout=10))
            except OSError as exc:
                raise InvalidRun(
                    f"cannot reach the Dask scheduler {options.scheduler}: {exc}") from None
        backend = DaskBackend(client)
        try:
            yield backend
        finally:
            backend.close()


def _counts(folder: RunFolder) -> Counter[str]:
    return Counter(str(r.get("status")) for r in folder.finished_rows().values())


def _manifest(case: Case, folder: RunFolder, options: RunOptions, *, cells: int,
              resume: bool) -> dict[str, Any]:
    """The manifest of a starting (or resuming) run; ``status``, times and counts follow."""
    previous = folder.read_manifest() if resume and folder.exists() else {}
    manifest: dict[str, Any] = {
        **previous,
        "format": 1,
        "run": folder.name,
        "case": case.name,
        "case_file": case.source,
        "case_dir": case.base_dir,
        "case_text": case.text,
        "description": case.description,
        "compare": dict(case.compare),
        "cells": cells,
        "options": options.describe(),
        "truth_cache": cache_dir(case, folder),
        "status": "running",
        "started": previous.get("started", _now()),
        "ended": None,
        **_provenance(),
    }
    if resume:
        manifest["resumed"] = [*previous.get("resumed", []), _now()]
    return manifest


def run_case(case: Case, folder: RunFolder, options: RunOptions = RunOptions(), *,
             progress: Progress | None = None, resume: bool = False) -> RunSummary:
    """Run ``case`` into ``folder``: plan, execute, record, merge.

    With ``resume``, cells that already have a record in ``folder`` are not run again.
    The manifest says ``running`` while the run goes, ``complete`` at the end and
    ``interrupted`` after Ctrl-C (a killed run stays ``running``; resume it). Nothing is
    written before the case's instances build and the backend is up.
    """
    progress = progress or _Silent()
    preflight = check_instances(case)
    finished = set(folder.finished_rows()) if resume else set()
    planned = {c.cell_id for c in case.cells()}
    the_plan = plan(case, skip=finished)
    manifest = _manifest(case, folder, options, cells=len(planned), resume=resume)
    settings = JobSettings(
        context=RowContext(run=folder.name, case=case.name,
                           support_threshold=case.support_threshold,
                           solved_threshold=case.solved_threshold),
        cache=manifest["truth_cache"],
        time_limit=case.truth.time_limit,
    )
    with open_backend(options) as backend:
        folder.write_manifest({**manifest, "counts": dict(_counts(folder))})
        progress.begin(len(planned), len(planned & finished))
        try:
            events = execute(the_plan, settings, backend, preflight=preflight,
                             cell_timeout=options.cell_timeout)
            ran = sum(record(folder, events, progress).values())
        except BaseException:
            folder.write_manifest({**manifest, "status": "interrupted", "ended": _now(),
                                   "counts": dict(_counts(folder))})
            raise
        finally:
            progress.end()
    results = folder.finalize()
    counts = _counts(folder)
    folder.write_manifest({**manifest, "status": "complete", "ended": _now(),
                           "counts": dict(counts)})
    return RunSummary(folder, results, counts, ran)


def resume_case(folder: RunFolder) -> Case:
    """The case a run folder was started with, from the text its manifest stores."""
    manifest = folder.read_manifest()
    text = manifest.get("case_text")
    if not isinstance(text, str):
        raise InvalidRun(f"{folder.path}: its manifest has no case text to resume from")
    return parse_case(text, name=str(manifest.get("case", folder.name)),
                      source=f"{folder.path}/manifest.json (case {manifest.get('case')!r})",
                      base_dir=manifest.get("case_dir") or folder.path)

