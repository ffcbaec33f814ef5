"""A watchdog that needs no interpreter lock: over a node process's DDS teardown, and over the
clean-up of an interrupted ``crash-pipeline`` (which registers its node processes' groups with
``add_group``, so that they end with it).

When a node's work is done, destroying its DDS entities can block inside Fast DDS; when that
happens with the interpreter lock held, or during interpreter finalization, no Python thread
can end the process. ``arm`` starts a C thread (``native/watchdog.c``) that ends the process
with the node's own exit status after the given time; the caller writes its last line first.
Without the compiled extension (a source checkout used without ``pip install``) a Python timer
does the same, for the hangs that leave the lock free.
"""

from __future__ import annotations

import ctypes
import importlib.util
import os
import signal
import sys
import threading
from functools import cache

__all__ = ["add_group", "arm", "disarm", "disarm_if", "forget_groups", "native",
           "remove_group"]

_timer: threading.Timer | None = None
_groups: set[int] = set()
_armed = 0  # how many times arm() was called: the token of the current arming


@cache
def _load() -> ctypes.CDLL | None:
    spec = importlib.util.find_spec("crash_pipeline.nodes.native._watchdog")
    if spec is None or not spec.origin:
        return None
    lib = ctypes.CDLL(spec.origin)
    lib.watchdog_arm.argtypes = [ctypes.c_double, ctypes.c_int, ctypes.c_char_p]
    lib.watchdog_arm.restype = ctypes.c_int
    lib.watchdog_disarm.argtypes = []
    lib.watchdog_disarm.restype = None
    lib.watchdog_add_group.argtypes = [ctypes.c_int]
    lib.watchdog_add_group.restype = ctypes.c_int
    lib.watchdog_remove_group.argtypes = [ctypes.c_int]
    lib.watchdog_remove_group.restype = None
    return lib


def native() -> bool:
    """True when the compiled watchdog is there (it then works with the lock held)."""
    return _load() is not None


def arm(seconds: float, status: int, line: str = "") -> int:
    """After ``seconds``, SIGKILL the registered process groups (``add_group``), write
    ``line`` to stderr and end the process with ``status`` (``os._exit``: no clean-up runs),
    unless ``disarm`` is called first. Re-arming replaces. Returns a token for
    :func:`disarm_if`."""
    global _timer, _armed
    disarm()
    _armed += 1
    sys.stdout.flush()
    sys.stderr.flush()
    lib = _load()
    if lib is not None and lib.watchdog_arm(float(seconds), int(status), line.encode()) == 0:
        return _armed

    def fire() -> None:
        for g in list(_groups):
            try:
                os.killpg(g, signal.SIGKILL)
            except OSError:
                pass
        if line:
            os.write(2, line.encode())
        os._exit(status)

    _timer = threading.Timer(seconds, fire)
    _timer.daemon = True
    _timer.start()
    return _armed


def disarm_if(token: int) -> None:
    """Disarm, unless the watchdog was armed again since ``arm`` returned ``token`` (an
    interrupt's own bound, say, stays)."""
    if token == _armed:
        disarm()


def disarm() -> None:
    """Cancel what ``arm`` set up."""
    global _timer
    lib = _load()
    if lib is not None:
        lib.watchdog_disarm()
    if _timer is not None:
        _timer.cancel()
        _timer = None


def add_group(pgid: int) -> None:
    """When a watchdog fires, first SIGKILL process group ``pgid`` (a child it started)."""
    _groups.add(int(pgid))
    lib = _load()
    if lib is not None:
        lib.watchdog_add_group(int(pgid))


def remove_group(pgid: int) -> None:
    """Forget ``pgid`` (the child is gone)."""
    _groups.discard(int(pgid))
    lib = _load()
    if lib is not None:
        lib.watchdog_remove_group(int(pgid))


def forget_groups() -> None:
    """Forget every registered group (a forked child: its parent's children are not its own)."""
    for pgid in list(_groups):
        remove_group(pgid)
