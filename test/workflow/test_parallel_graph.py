"""The task graph behind ``analyze``'s worker processes: dependencies, order, errors, the
switch to one process, and the start method (never a plain fork of this process)."""

from __future__ import annotations

import operator
import threading

import pytest

from crash_pipeline.errors import CrashInputError
from crash_pipeline.workflow.parallel import WORKERS_ENV, Ref, TaskGraph, resolve_workers


def _diamond(graph: TaskGraph) -> tuple[Ref, Ref]:
    a = graph.add("a", operator.add, 2, 3)                  # 5
    b = graph.add("b", operator.mul, a, 4)                  # 20
    c = graph.add("c", pow, a, 2, priority=5.0)             # 25
    d = graph.add("d", sum, [b, c, 1])                      # 46
    return d, graph.add_local("e", operator.sub, d, a)      # 41


def test_serial_graph_runs_each_task_when_added_in_this_process():
    with TaskGraph(1) as g:
        assert not g.parallel
        d, e = _diamond(g)
        # already done: serial tasks run at once, in the order they are added
        assert list(g.timings) == ["a", "b", "c", "d", "e"]
        assert g.results([d, e]) == [46, 41]


def test_parallel_graph_gives_the_serial_results():
    with TaskGraph(2, preload=()) as g:
        assert g.parallel
        d, e = _diamond(g)
        assert g.result(e) == 41 and g.result(d) == 46
        t = g.timings
        # a task is handed out only once what it needs has finished
        assert t["b"].submitted_s >= t["a"].finished_s
        assert t["d"].submitted_s >= max(t["b"].finished_s, t["c"].finished_s)


def test_a_failed_task_fails_its_dependents_and_not_the_others():
    with TaskGraph(2, preload=()) as g:
        bad = g.add("bad", operator.truediv, 1.0, 0.0)
        after = g.add("after", operator.neg, bad)
        fine = g.add("fine", operator.neg, 7)
        assert g.result(fine) == -7
        with pytest.raises(ZeroDivisionError):
            g.result(after)
    with TaskGraph(1) as g, pytest.raises(ZeroDivisionError):
        g.add("bad", operator.truediv, 1.0, 0.0)    # serial: raised where it is added


def test_bad_input_in_a_worker_is_bad_input_here():
    # the CLI turns CrashInputError into one line and exit 2: it must not arrive as a broken pool
    from crash_pipeline.core.identification import identify_kelvin

    with pytest.raises(CrashInputError) as here:
        identify_kelvin("no_such_method", [0.0], [0.0], 1.0, 1.0)
    with TaskGraph(2, preload=()) as g:
        with pytest.raises(CrashInputError) as there:
            g.result(g.add("bad", identify_kelvin, "no_such_method", [0.0], [0.0], 1.0, 1.0))
        assert str(there.value) == str(here.value)
        assert g.result(g.add("after", abs, -3)) == 3     # the workers are still there


def test_unknown_or_repeated_tasks_are_refused():
    with TaskGraph(1) as g:
        g.add("x", abs, -1)
        with pytest.raises(ValueError, match="twice"):
            g.add("x", abs, -2)
        with pytest.raises(ValueError, match="unknown"):
            g.add("y", abs, Ref("nowhere"))


def test_workers_from_argument_environment_and_cpu_count(monkeypatch):
    import os

    monkeypatch.delenv(WORKERS_ENV, raising=False)
    assert resolve_workers(None) == (os.cpu_count() or 1)
    assert resolve_workers(3) == 3
    monkeypatch.setenv(WORKERS_ENV, "1")
    assert resolve_workers(None) == 1
    monkeypatch.setenv(WORKERS_ENV, "many")
    with pytest.raises(ValueError, match=WORKERS_ENV):
        resolve_workers(None)
    with pytest.raises(ValueError):
        resolve_workers(0)


def test_workers_never_fork_a_process_with_threads():
    # the replay runs the analysis next to rclpy's threads: a thread is running here too
    stop = threading.Event()
    thread = threading.Thread(target=stop.wait, daemon=True)
    thread.start()
    try:
        with TaskGraph(2, preload=()) as g:
            assert g.result(g.add("n", abs, -1)) == 1
            assert g._pool._mp_context.get_start_method() in ("forkserver", "spawn")
    finally:
        stop.set()


def test_map_runs_in_the_workers_in_order_and_serial_here():
    import math

    items = list(range(15))
    want = [math.factorial(x) for x in items]
    with TaskGraph(2, preload=()) as g:
        submitted = []
        submit = g._pool.submit
        g._pool.submit = lambda *a, **k: submitted.append(a) or submit(*a, **k)
        assert g.map(math.factorial, items) == want      # in the order of the items
        assert len(submitted) == len(items)              # each one handed to a worker
    with TaskGraph(1) as g:
        assert g.map(math.factorial, items) == want


def test_map_passes_bad_input_on_as_bad_input():
    from crash_pipeline.io.bag_reader import read_test

    with TaskGraph(2, preload=()) as g, pytest.raises(CrashInputError, match="no_such_bag"):
        g.map(read_test, ["/no_such_bag_a", "/no_such_bag_b"])
