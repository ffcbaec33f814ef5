"""Real nodes on real topics: start a node process on a private domain and talk to it."""

from __future__ import annotations

import subprocess
import sys
import time
import uuid
from pathlib import Path

import pytest
import yaml

from crash_pipeline.nodes.isolation import isolated_env, pick_domain_id


class NodeHarness:
    """One node process under test plus an rclpy node of the test on the same domain."""

    def __init__(self, tmp: Path, monkeypatch) -> None:
        import rclpy
        from rclpy.signals import SignalHandlerOptions

        self.domain = pick_domain_id()
        self.env = isolated_env(self.domain)
        for key in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE", "RMW_IMPLEMENTATION"):
            monkeypatch.setenv(key, self.env[key])
        self.ns = f"/t{uuid.uuid4().hex[:10]}"
        self.tmp = tmp
        self.procs: list[subprocess.Popen] = []
        rclpy.init(domain_id=self.domain, signal_handler_options=SignalHandlerOptions.NO)
        from rclpy.node import Node

        self.node = Node("tester", namespace=self.ns)

    def start(self, module: str, params: dict) -> subprocess.Popen:
        f = self.tmp / f"{module.rsplit('.', 1)[-1]}.params.yaml"
        f.write_text(yaml.safe_dump({"/**": {"ros__parameters": params}}))
        proc = subprocess.Popen([sys.executable, "-m", module, "--ros-args", "-r",
                                 f"__ns:={self.ns}", "--params-file", str(f)], env=self.env,
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        self.procs.append(proc)
        return proc

    def spin_until(self, cond, timeout_s: float = 30.0, what: str = "condition") -> None:
        import rclpy

        deadline = time.monotonic() + timeout_s
        while not cond():
            rclpy.spin_once(self.node, timeout_sec=0.01)
            for p in self.procs:
                if p.poll() not in (None, 0):
                    raise AssertionError(f"node exited {p.returncode}: {p.stdout.read()}")
            if time.monotonic() > deadline:
                raise AssertionError(f"timed out waiting for {what}")

    def close(self) -> None:
        import rclpy

        for p in self.procs:
            if p.poll() is None:
                p.terminate()
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
        self.node.destroy_node()
        rclpy.shutdown()


@pytest.fixture
def harness(tmp_path, monkeypatch):
    h = NodeHarness(tmp_path, monkeypatch)
    yield h
    h.close()


def _numbers(doc, path=""):
    """Every number in a JSON document, by its path."""
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from _numbers(v, f"{path}.{k}")
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            yield from _numbers(v, f"{path}[{i}]")
    elif isinstance(doc, int | float) and not isinstance(doc, bool):
        yield path, float(doc)


@pytest.fixture
def json_numbers():
    """``json_numbers(doc)``: every number in a JSON document, by its path."""
    return _numbers
