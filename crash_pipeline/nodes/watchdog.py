"""A watchdog over a node process's teardown that needs no interpreter lock.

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
import sys
import threading
from functools import cache

__all__ = ["arm", "disarm", "native"]

_timer: threading.Timer | None = None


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
    return lib


def native() -> bool:
    """True when the compiled watchdog is there (it then works with the lock held)."""
    return _load() is not None


def arm(seconds: float, status: int, line: str = "") -> None:
    """After ``seconds``, write ``line`` to stderr and end the process with ``status``
    (``os._exit``: no clean-up runs), unless ``disarm`` is called first. Re-arming replaces."""
    global _timer
    disarm()
    sys.stdout.flush()
    sys.stderr.flush()
    lib = _load()
    if lib is not None and lib.watchdog_arm(float(seconds), int(status), line.encode()) == 0:
        return

    def fire() -> None:
        if line:
            os.write(2, line.encode())
        os._exit(status)

    _timer = threading.Timer(seconds, fire)
    _timer.daemon = True
    _timer.start()


def disarm() -> None:
    """Cancel what ``arm`` set up."""
    global _timer
    lib = _load()
    if lib is not None:
        lib.watchdog_disarm()
    if _timer is not None:
        _timer.cancel()
        _timer = None
