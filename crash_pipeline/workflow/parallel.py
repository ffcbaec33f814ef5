"""Independent parts of one analysis (fits, diagnosis, plots) run as a small task graph.

A :class:`TaskGraph` runs each task in a worker process as soon as the tasks it needs are done,
the most urgent first (the diagnosis chain is the longest path of ``analyze``). With
``workers=1`` there is no pool: every task runs in this process the moment it is added, in the
order the caller adds them, which is the serial order of the analysis. Tasks are pure functions
of their arguments, so both give the same numbers bit for bit.

Worker processes come from a *forkserver* (``spawn`` where there is none), never from a plain
``fork`` of this process: the replay runs the analysis in a process that also runs rclpy and its
threads, and forking a process with threads can deadlock the child. The forkserver is started
first thing and imports the numerical modules while this process reads the bag, so forked
workers start with them loaded.
"""

from __future__ import annotations

import multiprocessing
import os
import time
from collections.abc import Callable, Iterable, Mapping
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from typing import Any

from crash_pipeline.errors import CrashInputError

#: environment variable that sets the default number of worker processes of ``analyze``
WORKERS_ENV = "CRASH_PIPELINE_WORKERS"

#: modules the forkserver imports before it forks a worker (what the tasks run)
PRELOAD = ("crash_pipeline.workflow.analysis", "crash_pipeline.workflow.identify")
PRELOAD_DIAGNOSIS = ("crash_pipeline.workflow.diagnose", "crash_pipeline.workflow.diagnose_planar")
PRELOAD_PLOTS = ("matplotlib.pyplot", "crash_pipeline.report.plots",
                 "crash_pipeline.report.severity_plots")


def default_workers() -> int:
    """``$CRASH_PIPELINE_WORKERS`` if set, else the number of CPUs."""
    value = os.environ.get(WORKERS_ENV, "").strip()
    if value:
        try:
            return int(value)
        except ValueError:
            raise ValueError(f"{WORKERS_ENV}={value!r} is not a number of workers") from None
    return os.cpu_count() or 1


def resolve_workers(workers: int | None) -> int:
    """The number of worker processes to use: ``None`` = :func:`default_workers`; 1 inside a
    daemonic process (a campaign's worker, which may not have children)."""
    n = default_workers() if workers is None else int(workers)
    if n < 1:
        raise ValueError(f"workers = {n}: need at least 1")
    if multiprocessing.current_process().daemon:
        return 1
    return n


@dataclass(frozen=True)
class Ref:
    """The result of task ``name``, as an argument of another task."""

    name: str


@dataclass
class _Task:
    name: str
    fn: Callable[..., Any]
    args: tuple
    kwargs: dict[str, Any]
    deps: tuple[str, ...]
    priority: float
    local: bool
    order: int


@dataclass
class TaskTiming:
    """When a task was handed out and finished (s from the graph's start), and how long its
    function ran where it ran: wall time and CPU time of that process."""

    submitted_s: float
    finished_s: float
    run_s: float
    cpu_s: float


def _timed(fn: Callable[..., Any], args: tuple, kwargs: dict[str, Any]
           ) -> tuple[Any, float, float]:
    t0, c0 = time.perf_counter(), time.process_time()
    out = fn(*args, **kwargs)
    return out, time.perf_counter() - t0, time.process_time() - c0


class _WorkerInputError(Exception):
    """A worker's :class:`CrashInputError` on its way back (that class does not unpickle: its
    constructor takes the place and the message apart)."""

    def __init__(self, where: str, what: str) -> None:
        super().__init__(where, what)


def _in_worker(fn: Callable[..., Any], args: tuple, kwargs: dict[str, Any]
               ) -> tuple[Any, float, float]:
    """:func:`_timed` in a worker process: bad input stays bad input (one line, exit 2)."""
    try:
        return _timed(fn, args, kwargs)
    except CrashInputError as err:
        raise _WorkerInputError(err.where, err.what) from None
    except Exception as err:
        if type(err).__module__ == "builtins":
            raise  # travels back as it is
        # another package's error may not unpickle in the parent (its constructor may take
        # other arguments than it stores): say what it was instead of a broken pool
        raise RuntimeError(f"{type(err).__module__}.{type(err).__name__}: {err}") from None


def _context() -> multiprocessing.context.BaseContext:
    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")


def _refs(value: Any) -> Iterable[str]:
    if isinstance(value, Ref):
        yield value.name
    elif isinstance(value, list | tuple):
        for v in value:
            yield from _refs(v)
    elif isinstance(value, Mapping):
        for v in value.values():
            yield from _refs(v)


class TaskGraph:
    """Run tasks when their inputs are ready: ``add`` them (arguments may be :class:`Ref` to
    other tasks' results), then ask for ``result``. Use it as a context manager: leaving it
    (also on an error) cancels what has not started and waits for what has, so no worker is
    still writing a file afterwards."""

    def __init__(self, workers: int | None = 1, *, preload: Iterable[str] = PRELOAD) -> None:
        self.workers = resolve_workers(workers)
        self.t0 = time.perf_counter()
        self.timings: dict[str, TaskTiming] = {}
        self.marks: dict[str, float] = {}
        self._tasks: dict[str, _Task] = {}
        self._results: dict[str, Any] = {}
        self._errors: dict[str, BaseException] = {}
        self._waiting: dict[str, _Task] = {}
        self._running: dict[Future, tuple[str, float]] = {}
        self._pool: ProcessPoolExecutor | None = None
        if self.workers > 1:
            ctx = _context()
            if ctx.get_start_method() == "forkserver":
                from multiprocessing import forkserver

                # the server imports these while this process goes on (ignored if it runs)
                forkserver.set_forkserver_preload(list(dict.fromkeys(preload)))
                forkserver.ensure_running()
            self._pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=ctx)

    @property
    def parallel(self) -> bool:
        return self._pool is not None

    def mark(self, name: str) -> None:
        """Note the instant ``name`` (s from the graph's start; for benchmarks)."""
        self.marks[name] = self._now()

    # -- building ---------------------------------------------------------------------------
    def add(self, name: str, fn: Callable[..., Any], *args: Any, priority: float = 0.0,
            after: Iterable[str] = (), **kwargs: Any) -> Ref:
        """Task ``name`` = ``fn(*args, **kwargs)`` in a worker (a module-level function; its
        arguments and result travel by pickle). ``after``: tasks to wait for besides the
        :class:`Ref` arguments. Higher ``priority`` starts first among ready tasks."""
        return self._add(name, fn, args, kwargs, priority, after, local=False)

    def add_local(self, name: str, fn: Callable[..., Any], *args: Any,
                  after: Iterable[str] = (), **kwargs: Any) -> Ref:
        """Like :meth:`add`, but run in this process (cheap glue: assembling results)."""
        return self._add(name, fn, args, kwargs, 0.0, after, local=True)

    def _add(self, name, fn, args, kwargs, priority, after, local) -> Ref:
        if name in self._tasks:
            raise ValueError(f"task {name!r} added twice")
        deps = tuple(dict.fromkeys([*_refs(args), *_refs(kwargs), *after]))
        missing = [d for d in deps if d not in self._tasks]
        if missing:
            raise ValueError(f"task {name!r} needs unknown tasks {missing}")
        task = _Task(name, fn, args, dict(kwargs), deps, priority, local, len(self._tasks))
        self._tasks[name] = task
        if self._pool is None:
            self._run_here(task)        # serial: in the order the tasks are added
            if name in self._errors:
                raise self._errors[name]
        else:
            self._waiting[name] = task
            self._pump()
        return Ref(name)

    # -- results ------------------------------------------------------------------------------
    def result(self, ref: Ref | str) -> Any:
        """The result of a task (waits for it; re-raises its error)."""
        name = ref.name if isinstance(ref, Ref) else ref
        if name not in self._tasks:
            raise KeyError(name)
        while name not in self._results and name not in self._errors:
            self._step()
        if name in self._errors:
            raise self._errors[name]
        return self._results[name]

    def results(self, refs: Iterable[Ref | str]) -> list[Any]:
        return [self.result(r) for r in refs]

    def map(self, fn: Callable[[Any], Any], items: Iterable[Any]) -> list[Any]:
        """``[fn(x) for x in items]``, in the workers when the graph has them (``fn`` a
        module-level function; items and results travel by pickle), else here: for a task of
        this process whose parts are independent (the diagnosis' single-effect fits). While
        it waits, the graph's own tasks go on: those that finish are collected and the ones
        they free are handed out (behind these items)."""
        items = list(items)
        if self._pool is None or len(items) < 2:
            return [fn(x) for x in items]
        futures = [self._pool.submit(_in_worker, fn, (x,), {}) for x in items]
        pending = set(futures)
        while pending:
            done, _ = wait([*pending, *self._running], return_when=FIRST_COMPLETED)
            pending -= done
            if self._collect(done):
                self._pump()
        out = []
        for fut in futures:
            try:
                value, _, _ = fut.result()
            except _WorkerInputError as err:
                raise CrashInputError(*err.args) from None
            out.append(value)
        return out

    # -- running ------------------------------------------------------------------------------
    def _resolve(self, value: Any) -> Any:
        if isinstance(value, Ref):
            return self._results[value.name]
        if isinstance(value, list):
            return [self._resolve(v) for v in value]
        if isinstance(value, tuple):
            return tuple(self._resolve(v) for v in value)
        if isinstance(value, dict):
            return {k: self._resolve(v) for k, v in value.items()}
        return value

    def _call_args(self, task: _Task) -> tuple[tuple, dict[str, Any]]:
        return self._resolve(task.args), self._resolve(task.kwargs)

    def _now(self) -> float:
        return time.perf_counter() - self.t0

    def _run_here(self, task: _Task) -> None:
        failed = next((d for d in task.deps if d in self._errors), None)
        if failed is not None:
            self._errors[task.name] = self._errors[failed]
            return
        args, kwargs = self._call_args(task)
        start, c0 = self._now(), time.process_time()
        try:
            out, run_s, cpu_s = _timed(task.fn, args, kwargs)
        except Exception as err:  # noqa: BLE001 - kept for result(), like a worker's error
            self._errors[task.name] = err
            run_s, cpu_s = self._now() - start, time.process_time() - c0
        else:
            self._results[task.name] = out
        self.timings[task.name] = TaskTiming(start, self._now(), run_s, cpu_s)

    def _pump(self) -> None:
        """Run ready local tasks; hand ready worker tasks out while a worker is free."""
        progress = True
        while progress:
            progress = False
            done = self._results.keys() | self._errors.keys()
            ready = [t for t in self._waiting.values() if set(t.deps) <= done]
            for t in sorted((t for t in ready if t.local), key=lambda t: t.order):
                del self._waiting[t.name]
                self._run_here(t)
                progress = True
            if progress:
                continue
            for t in sorted(ready, key=lambda t: (-t.priority, t.order)):
                if len(self._running) >= self.workers:
                    break
                del self._waiting[t.name]
                if any(d in self._errors for d in t.deps):
                    self._run_here(t)    # propagates the error without running
                    progress = True
                    continue
                args, kwargs = self._call_args(t)
                fut = self._pool.submit(_in_worker, t.fn, args, kwargs)
                self._running[fut] = (t.name, self._now())

    def _step(self) -> None:
        if not self._running:
            stuck = sorted(self._waiting)
            raise RuntimeError(f"task graph cannot progress; waiting: {stuck}")
        done, _ = wait(list(self._running), return_when=FIRST_COMPLETED)
        self._collect(done)
        self._pump()

    def _collect(self, done: Iterable[Future]) -> bool:
        """Note the results of the graph's finished tasks among ``done``; True if any."""
        found = False
        for fut in done:
            if fut not in self._running:
                continue
            found = True
            name, submitted = self._running.pop(fut)
            try:
                out, run_s, cpu_s = fut.result()
            except BaseException as err:  # noqa: BLE001 - re-raised by result()
                if isinstance(err, _WorkerInputError):
                    err = CrashInputError(*err.args)
                self._errors[name] = err
                run_s = cpu_s = float("nan")
            else:
                self._results[name] = out
            self.timings[name] = TaskTiming(submitted, self._now(), run_s, cpu_s)
        return found

    def close(self) -> None:
        """Cancel the tasks not started, wait for the running ones, stop the workers."""
        self._waiting.clear()
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._running.clear()
            self._pool = None

    def __enter__(self) -> TaskGraph:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

