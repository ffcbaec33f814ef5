"""The node processes' teardown watchdog (``crash_pipeline.nodes.watchdog``) ends a process
that is blocked in C with the interpreter lock held, which no Python thread can do."""

from __future__ import annotations

import subprocess
import sys
import time

import pytest

from crash_pipeline.nodes import watchdog

# libc's sleep called through ctypes.PyDLL keeps the interpreter lock, like a C++ call
# that blocks inside a DDS teardown; a Python timer armed before it cannot fire.
BLOCKED = """
import ctypes, sys, threading, os
from crash_pipeline.nodes import watchdog
{arm}
threading.Timer(0.2, lambda: (os.write(1, b"python ran"), os._exit(9))).start()
ctypes.PyDLL(None).sleep({sleep})
sys.exit(0)
"""


def _run(arm: str, sleep: int) -> tuple[subprocess.CompletedProcess, float]:
    t0 = time.monotonic()
    proc = subprocess.run([sys.executable, "-c", BLOCKED.format(arm=arm, sleep=sleep)],
                          capture_output=True, text=True, timeout=60)
    return proc, time.monotonic() - t0


@pytest.mark.skipif(not watchdog.native(), reason="the compiled watchdog is not built")
def test_watchdog_ends_a_process_blocked_with_the_lock_held():
    proc, wall = _run('watchdog.arm(0.5, 7, "node: warning: teardown hung\\n")', sleep=20)
    assert proc.returncode == 7, proc.stderr
    assert proc.stderr == "node: warning: teardown hung\n"
    assert "python ran" not in proc.stdout  # the lock was held throughout
    assert wall < 10.0


@pytest.mark.skipif(not watchdog.native(), reason="the compiled watchdog is not built")
def test_disarmed_or_rearmed_watchdog_does_not_fire():
    # disarmed: the blocked call returns, then the Python timer (overdue) runs
    proc, _ = _run("watchdog.arm(0.3, 7, 'x'); watchdog.disarm()", sleep=1)
    assert proc.returncode == 9 and proc.stdout == "python ran" and proc.stderr == ""
    # re-armed: only the last one counts
    proc, _ = _run("watchdog.arm(0.3, 7, 'first'); watchdog.arm(0.6, 5, 'second')", sleep=20)
    assert proc.returncode == 5 and proc.stderr == "second"
    # disarm_if: the replay's teardown bound gives way to an interrupt's, armed since
    proc, _ = _run("t = watchdog.arm(5.0, 3, 'teardown'); watchdog.arm(0.3, 130, 'interrupt');"
                   " watchdog.disarm_if(t)", sleep=20)
    assert proc.returncode == 130 and proc.stderr == "interrupt"
    proc, _ = _run("t = watchdog.arm(0.3, 3, 'teardown'); watchdog.disarm_if(t)", sleep=1)
    assert proc.returncode == 9 and proc.stderr == ""


@pytest.mark.skipif(not watchdog.native(), reason="the compiled watchdog is not built")
def test_watchdog_takes_the_registered_children_with_it():
    """An interrupted replay whose clean-up blocks ends its node processes too."""
    script = """
import ctypes, subprocess, sys
from crash_pipeline.nodes import watchdog
child = subprocess.Popen(["sleep", "60"], start_new_session=True)
print(child.pid, flush=True)
watchdog.add_group(child.pid)
watchdog.arm(0.3, 130, "interrupted\\n")
ctypes.PyDLL(None).sleep(20)
"""
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 130 and proc.stderr == "interrupted\n"
    child = int(proc.stdout.split()[0])
    time.sleep(0.2)
    try:
        state = open(f"/proc/{child}/stat").read().split()[2]
    except OSError:
        state = "gone"
    assert state in ("gone", "Z")
