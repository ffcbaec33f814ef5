"""nodes/forked.py: what it finds about LTTng-UST is looked up once, once it is loaded."""

from __future__ import annotations

import subprocess
import sys

CODE = """
import rclpy  # loads the ROS libraries, and with them LTTng-UST
from crash_pipeline.nodes import forked
path = forked._lttng_library()
hooks = forked._lttng()
def refuse(*a, **k):
    raise AssertionError("/proc/self/maps read again")
forked.open = refuse
assert forked._lttng_library() == path
assert forked._lttng() is hooks
print("found" if path else "none")
"""


def test_the_lttng_library_and_its_fork_hooks_are_looked_up_once() -> None:
    out = subprocess.run([sys.executable, "-c", CODE], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    # the pinned wheels load LTTng-UST with rclpy: the cache is exercised, not bypassed
    assert out.stdout.strip() == "found"
