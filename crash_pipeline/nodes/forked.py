"""Node processes forked from the replay's process: the same nodes, without five cold starts.

A node process started with ``python -m`` spends ~1-2 s of CPU importing rclpy, numpy and its
part of scipy; the replay starts five on a 2-core machine, so start-up was mostly imports
(docs/decisions.md, "Node processes are forked"). :func:`preload` imports every node module
once in the replay's process; :func:`fork_node` then forks a child that runs one node's
``main()`` exactly as its executable does: its own process group, its own log, its own
environment (domain, discovery), its own rcl context initialised after the fork. The child
shares the parent's imported modules copy-on-write. It is still a separate process: killing it
stops only it, and the replay sees its exit status as with a started executable.

Linux and macOS (``os.fork``), from a process that has not initialised DDS and runs no other
thread (the ``crash-pipeline`` command); else, or with ``CRASH_PIPELINE_NODE_START=exec``,
each node starts as its executable.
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
    this process runs no thread but its own and LTTng's (see :func:`_foreign_threads`)."""
    return (hasattr(os, "fork") and os.environ.get(START_ENV, "fork") != "exec"
            and _foreign_threads() == 0 and (_lttng() is not None or not _lttng_loaded()))


def _foreign_threads() -> int:
    """Threads besides this one and LTTng-UST's two listeners (which rclpy's libraries start
    when they load, and which :func:`fork_node` forks the way LTTng prescribes). Any other
    may hold a lock the child then waits for forever; and a process that has used DDS (a
    caller's own rclpy, an earlier composed run) keeps Fast DDS threads whose state a child
    would inherit without them: replays forked from such a process never became ready."""
    import threading

    if threading.active_count() > 1:
        return threading.active_count() - 1
    try:
        native = len(os.listdir("/proc/self/task"))
    except OSError:  # not Linux: the Python threads are all we can see
        return 0
    return native - 1 - (2 if _lttng_loaded() else 0)


#: what was found: a library, once loaded, stays (only a miss is looked up again: rclpy may
#: load it later)
_found: dict[str, object] = {}


def _lttng_library() -> str | None:
    """The path of the LTTng-UST library loaded in this process (Linux), or None."""
    if "path" in _found:
        return _found["path"]  # type: ignore[return-value]
    try:
        with open("/proc/self/maps") as maps:
            for line in maps:
                path = line.rsplit(None, 1)[-1]
                if "/liblttng-ust-" in path and "tracepoint" not in path \
                        or path.endswith("/liblttng-ust.so.0") or "/liblttng-ust.so." in path:
                    _found["path"] = path
                    return path
    except OSError:
        pass
    return None


def _lttng_loaded() -> bool:
    return _lttng_library() is not None


def _lttng() -> tuple | None:
    """LTTng-UST's fork hooks (what its liblttng-ust-fork.so wraps fork with): before, after
    in the parent, after in the child, each taking a ``sigset_t *``; None if not loaded or
    not found."""
    path = _lttng_library()
    if path is None:
        return None
    if "hooks" not in _found:
        lib = ctypes.CDLL(path)
        _found["hooks"] = None
        for prefix in ("ust_", "lttng_ust_"):  # LTTng-UST < 2.13, >= 2.13
            try:
                _found["hooks"] = tuple(getattr(lib, f"{prefix}{hook}") for hook in (
                    "before_fork", "after_fork_parent", "after_fork_child"))
                break
            except AttributeError:
                continue
    return _found["hooks"]  # type: ignore[return-value]


def preload(modules: Iterable[str]) -> None:
    """Import ``modules`` here, before forking, so that no child imports them again."""
    for module in modules:
        importlib.import_module(module)
    # rclpy's logger finds its caller's source file through inspect, whose first call maps
    # every loaded module to its file (~0.15 s of CPU here): once, for all children
    inspect.getframeinfo(inspect.currentframe())  # type: ignore[arg-type]
    # a message type's first publisher or subscription loads its C type support and, once,
    # rosidl's parser (~0.05 s of a node's ~0.1 s start on its first types): once, here
    from crash_pipeline_msgs import msg
    from rcl_interfaces.msg import Log, ParameterEvent
    from rclpy.type_support import check_for_type_support

    for msg_type in (msg.Ack, msg.Kinematics, msg.ModelState, msg.Residuals, msg.SampleBatch,
                     msg.Summary, Log, ParameterEvent):
        check_for_type_support(msg_type)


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
    hooks = _lttng()
    sigset = ctypes.create_string_buffer(256)  # a sigset_t (128 bytes on Linux), with room
    if hooks is not None:
        hooks[0](sigset)  # LTTng's locks taken, signals blocked, for the fork
    pid = os.fork()
    if pid:
        if hooks is not None:
            hooks[1](sigset)
        return ForkedProcess(pid, [module, *args])
    if hooks is not None:
        hooks[2](sigset)  # LTTng re-initialised in the child (its listener threads restart)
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
