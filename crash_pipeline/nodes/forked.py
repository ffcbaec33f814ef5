"""Node processes forked from the replay's process: the same nodes, without five cold starts.

A node process started with ``python -m`` spends ~1-2 s of CPU importing rclpy, numpy and its
part of scipy; the replay starts five on a 2-core machine, so start-up was mostly imports
(docs/decisions.md, "Node processes are forked"). :func:`preload` imports every node module
once in the replay's process; :func:`fork_node` then forks a child that runs one node's
``main()`` exactly as its executable does: its own process group, its own log, its own
environment (domain, discovery), its own rcl context initialised after the fork. The child
shares the parent's imported modules copy-on-write. It is still a separate process: killing it
stops only it, and the replay sees its exit status as with a started executable.

Linux and macOS (``os.fork``), from a process with no other thread (the ``crash-pipeline``
command is one); else, or with ``CRASH_PIPELINE_NODE_START=exec``, each node starts as its
executable.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import importlib
import inspect
import os
import signal
import subprocess
import sys
import time
import traceback
from collections.abc import Iterable
from typing import IO

from crash_pipeline.nodes import watchdog

#: "exec": start each node as ``python -m MODULE`` (the default where fork is missing)
START_ENV = "CRASH_PIPELINE_NODE_START"


def enabled() -> bool:
    """True when nodes are forked rather than started as executables: where fork exists and
    this process has no other thread. A thread may hold a lock the child would then wait for
    forever, and a process that has used DDS before (a caller's own rclpy, an earlier
    composed run) keeps Fast DDS threads whose state a child would inherit without them."""
    return (hasattr(os, "fork") and os.environ.get(START_ENV, "fork") != "exec"
            and _threads() == 1)


def _threads() -> int:
    """This process's threads, native ones included (Linux), else the Python ones."""
    try:
        return len(os.listdir("/proc/self/task"))
    except OSError:
        import threading

        return threading.active_count()


def preload(modules: Iterable[str]) -> None:
    """Import ``modules`` here, before forking, so that no child imports them again."""
    for module in modules:
        importlib.import_module(module)
    # rclpy's logger finds its caller's source file through inspect, whose first call maps
    # every loaded module to its file (~0.15 s of CPU here): once, for all children
    inspect.getframeinfo(inspect.currentframe())  # type: ignore[arg-type]


class ForkedProcess:
    """A forked child with the part of ``subprocess.Popen`` the replay uses."""

    def __init__(self, pid: int, args: list[str]) -> None:
        self.pid = pid
        self.args = args
        self.returncode: int | None = None

    def poll(self) -> int | None:
        if self.returncode is None:
            pid, status = os.waitpid(self.pid, os.WNOHANG)
            if pid == self.pid:
                self.returncode = os.waitstatus_to_exitcode(status)
        return self.returncode

    def wait(self, timeout: float | None = None) -> int:
        deadline = None if timeout is None else time.monotonic() + timeout
        while self.poll() is None:
            if deadline is not None and time.monotonic() > deadline:
                raise subprocess.TimeoutExpired(self.args, timeout)
            time.sleep(0.005)
        return self.returncode  # type: ignore[return-value]


def fork_node(name: str, module: str, args: list[str], env: dict[str, str],
              log: IO[str]) -> ForkedProcess:
    """Fork a child that runs ``module.main()`` with ROS arguments ``args`` (what follows the
    executable's name), environment ``env``, stdout and stderr to ``log``."""
    sys.stdout.flush()
    sys.stderr.flush()
    pid = os.fork()
    if pid:
        return ForkedProcess(pid, [module, *args])
    status = 1
    try:
        os.setsid()  # its own group: the replay stops a node with its children
        os.dup2(log.fileno(), 1)
        os.dup2(log.fileno(), 2)
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, signal.SIG_DFL)  # the node sets its own
        watchdog.forget_groups()  # the parent's children are not this process's to kill
        os.environ.clear()
        os.environ.update(env)
        _name_process(name)
        target = importlib.import_module(module)
        sys.argv = [target.__file__ or module, *args]
        status = int(target.main())
    except SystemExit as done:
        status = done.code if isinstance(done.code, int) else 1
    except BaseException:  # noqa: BLE001 - a child must never return into the parent's code
        traceback.print_exc()
    finally:
        try:
            sys.stdout.flush()
            sys.stderr.flush()
            _libc().fflush(None)
        finally:
            # no interpreter finalization: the node has shut its ROS context down, and what
            # the parent still holds (open files, its own state) is not the child's to clean
            os._exit(status)
    raise AssertionError("unreachable")  # pragma: no cover


def _libc() -> ctypes.CDLL:
    return ctypes.CDLL(ctypes.util.find_library("c") or None)


def _name_process(name: str) -> None:
    """The process name that ``top`` and ``ps -o comm`` show (``/proc/PID/comm``, Linux; the
    command line stays the replay's)."""
    if sys.platform.startswith("linux"):
        pr_set_name = 15
        _libc().prctl(pr_set_name, f"cp-{name}"[:15].encode(), 0, 0, 0)
