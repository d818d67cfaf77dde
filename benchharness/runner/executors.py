"""Executors: where jobs run -- in this process, in local child processes, on Dask.

An executor runs ``fn(*args)`` jobs, at most ``capacity`` at a time, and hands back an
:data:`Outcome` for each as it finishes. A crash stays in its job: an
exception is a ``Failed`` outcome, and so is a worker that dies. The time limit is
hard: a limited job runs in a child process that is killed at its deadline (where
multiprocessing may not start a child, a daemonic Dask worker, the child is a fresh
interpreter instead).

Jobs and their outcomes travel between processes by pickle, functions by their module
path: :data:`_INTERPRETER_MAIN` names ``benchharness.runner.executors``, and a job's
function must be importable in the child (its ``sys.path`` is the parent's).
"""

from __future__ import annotations

import multiprocessing as mp
import os
import pickle
import subprocess
import sys
import threading
import time
import traceback
import warnings
from collections import Counter
from collections.abc import Callable, Iterator, Mapping
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass
from multiprocessing.connection import Connection
from multiprocessing.connection import wait as wait_connections
from pathlib import Path
from typing import Any, Protocol

from ..errors import InvalidRun
from ..vocabulary import CellStatus

__all__ = [
    "RunOptions",
    "Executor",
    "InProcess",
    "LocalProcesses",
    "DaskExecutor",
    "Done",
    "Failed",
    "Outcome",
    "describe",
    "cpu_count",
    "open_executor",
]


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
class Done:
    """A job that returned: its value."""

    value: Any


@dataclass(frozen=True)
class Failed:
    """A job that raised, died or ran out of time: its cells' status and error text."""

    status: CellStatus  # FAILED or TIMEOUT
    error: str


#: What an executor hands back for each job.
Outcome = Done | Failed


def describe(exc: BaseException) -> str:
    """``Type: message (at file.py:line in function)`` -- the error column's text, whether
    the exception was caught in a solver, in a plugin or around a whole job."""
    text = f"{type(exc).__name__}: {exc}"
    frames = traceback.extract_tb(exc.__traceback__)
    if frames:
        f = frames[-1]
        text += f" (at {Path(f.filename).name}:{f.lineno} in {f.name})"
    return text


class Executor(Protocol):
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
        return Failed(CellStatus.FAILED, describe(exc))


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
    from ..algorithms.allocator import retain_freed_memory

    retain_freed_memory()  # a process of the job's own: its allocator may keep freed memory
    sys.path[:0] = [p for p in sys_path if p not in sys.path]
    warnings.filters[:] = filters  # type: ignore[index]  # the parent's choice of warnings
    try:
        outcome = _call(fn, args, blas_threads)
        try:
            conn.send(outcome)
        except Exception as exc:  # an unpicklable result
            conn.send(Failed(CellStatus.FAILED, f"cannot send the result back: {describe(exc)}"))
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
            outcome = Failed(CellStatus.FAILED, f"the worker process died (exit code {code})")
        return outcome

    def _kill(self, ticket: int) -> Outcome:
        child = self._running.pop(ticket)
        child.process.kill()
        child.process.join()
        child.conn.close()
        return Failed(CellStatus.TIMEOUT, f"killed at the wall-clock limit of {child.limit:g} s")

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
        return Failed(CellStatus.TIMEOUT, f"killed at the wall-clock limit of {limit:g} s")
    try:
        return pickle.loads(out)
    except Exception:
        return Failed(CellStatus.FAILED, f"the worker process died (exit code {proc.returncode})")


_INTERPRETER_MAIN = ("from benchharness.runner.executors import _interpreter_main; "
                    "_interpreter_main()")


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
        data = pickle.dumps(Failed(CellStatus.FAILED,
                                   f"cannot send the result back: {describe(exc)}"))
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


class DaskExecutor:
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
                out.append((ticket, Failed(CellStatus.FAILED, f"dask: {describe(exc)}")))
        return out

    def close(self) -> None:
        if self._futures:
            self.client.cancel(list(self._futures))
        self._futures = {}


@contextmanager
def open_executor(options: RunOptions) -> Iterator[Executor]:
    """The executor the options ask for; whatever it started is stopped on the way out."""
    if options.scheduler is None:
        local: Executor = (InProcess() if options.jobs == 1 and options.cell_timeout is None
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
        dask_executor = DaskExecutor(client)
        try:
            yield dask_executor
        finally:
            dask_executor.close()
