"""The node processes of one replay run: started (forked, or as executables), watched for
failure, awaited and stopped, never left behind."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from crash_pipeline.nodes import forked, watchdog


class PipelineError(RuntimeError):
    """A node failed, stalled or never appeared (exit status 3)."""


class Children:
    """The node processes of one run; stopping them is idempotent and leaves no orphans."""

    def __init__(self) -> None:
        self.procs: dict[str, subprocess.Popen | forked.ForkedProcess] = {}
        self.logs: dict[str, Any] = {}

    def start(self, name: str, module: str, ns: str, params_file: Path, env: dict) -> None:
        log = tempfile.TemporaryFile(mode="w+")
        self.logs[name] = log
        args = ["--ros-args", "-r", f"__ns:={ns}", "-r", f"__node:={name}", "--params-file",
                str(params_file)]
        if forked.enabled():
            self.procs[name] = forked.fork_node(name, module, args, env, log)
        else:
            self.procs[name] = subprocess.Popen(
                [sys.executable, "-m", module, *args], env=env, stdout=log,
                stderr=subprocess.STDOUT, start_new_session=True)
        # an interrupted command that cannot finish its clean-up in time ends its children
        # with it (cli.console_main)
        watchdog.add_group(self.procs[name].pid)

    def failed(self) -> tuple[str, int] | None:
        for name, p in self.procs.items():
            rc = p.poll()
            if rc is not None and rc != 0:
                return name, rc
        return None

    def failure(self) -> str | None:
        """The first node that failed, named with its exit status and last line, or None."""
        if (bad := self.failed()) is None:
            return None
        name, rc = bad
        return f"node {name} failed (exit {rc}): {self.last_line(name)}"

    def last_line(self, name: str) -> str:
        log = self.logs[name]
        log.seek(0)
        lines = [ln.strip() for ln in log.read().splitlines() if ln.strip()]
        errors = [ln for ln in lines if "error" in ln.lower()]
        return (errors or lines or ["(no output)"])[-1]

    def wait_all(self, timeout_s: float) -> None:
        """Wait for every node to exit on its own (0), the recorder (results.mcap) included.

        This side's participant stays until they are all gone: destroying it while peers are
        being torn down can make Fast DDS spin forever in ``set_listener`` (seen once in 40
        runs when the finished nodes were stopped instead of awaited).
        """
        deadline = time.monotonic() + timeout_s
        for name, p in self.procs.items():
            try:
                rc = p.wait(timeout=max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                self._terminate()  # each node says what it still waited for as it stops
                time.sleep(1.0)
                raise PipelineError(f"node {name} did not finish within {timeout_s:g} s "
                                    f"(last output: {self.last_line(name)})") from None
            if rc != 0:
                raise PipelineError(f"node {name} failed (exit {rc}): {self.last_line(name)}")

    def _terminate(self) -> None:
        for p in self.procs.values():
            if p.poll() is None:
                try:
                    os.killpg(p.pid, signal.SIGTERM)
                except ProcessLookupError:
                    pass

    def stop(self) -> None:
        self._terminate()
        deadline = time.monotonic() + 3.0
        for p in self.procs.values():
            try:
                p.wait(timeout=max(0.05, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()
            watchdog.remove_group(p.pid)
        for log in self.logs.values():
            log.close()
