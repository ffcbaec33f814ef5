"""The node pipeline under faults: flow control that waits for a slow consumer instead of
dropping, a killed node or an interrupt that stops the run cleanly, two runs at once."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from crash_pipeline.io.results_mcap import canonical_payloads, read_results
from crash_pipeline.workflow.replay import NODES

ROOT = Path(__file__).resolve().parents[2]
POLE = ROOT / "bags" / "pole_35kmh"
EXE = Path(sys.executable).with_name("crash-pipeline")


def test_replay_waits_for_a_slow_consumer(harness, tmp_path):
    """Real cfc node, the test as a slow last stage: the replay never runs more than its window
    ahead and nothing is dropped."""
    import rclpy
    from crash_pipeline_msgs.msg import Ack, SampleBatch

    from crash_pipeline import read_test
    from crash_pipeline.nodes.common import READY
    from crash_pipeline.nodes.qos import LOSSLESS
    from crash_pipeline.nodes.replay_node import ReplayNode

    h = harness
    test = read_test(POLE)
    h.start("crash_pipeline.nodes.cfc_node", {"sample_rate_hz": test.sample_rate_hz})
    window = 3
    replay = ReplayNode(test, nodes=["cfc_filter", "recorder"], batch_size=2000, window=window,
                        namespace=h.ns)
    seen: list[int] = []
    ack_pub = h.node.create_publisher(Ack, "acks", LOSSLESS)

    def slow(msg: SampleBatch) -> None:
        time.sleep(0.05)  # a consumer much slower than the replay
        seen.append(msg.seq)
        ack_pub.publish(Ack(node="recorder", seq=msg.seq))

    h.node.create_subscription(SampleBatch, "filtered", slow, LOSSLESS)
    executor = rclpy.executors.SingleThreadedExecutor()
    executor.add_node(h.node)
    executor.add_node(replay)
    ack_pub.publish(Ack(node="recorder", seq=READY))
    deadline = time.monotonic() + 60
    max_ahead = 0
    while len(seen) < replay.n_batches:
        if replay.all_ready:
            replay.try_publish()
            max_ahead = max(max_ahead, replay.next_seq - replay.recorded())
        else:
            ack_pub.publish(Ack(node="recorder", seq=READY))
        executor.spin_once(timeout_sec=0.01)
        assert time.monotonic() < deadline, "pipeline did not complete"
    assert seen == list(range(replay.n_batches))
    assert max_ahead <= window
    executor.remove_node(replay)
    replay.destroy_node()


def _children(pid: int) -> list[int]:
    out = subprocess.run(["ps", "-o", "pid=", "--ppid", str(pid)], capture_output=True,
                         text=True).stdout
    return [int(x) for x in out.split()]


def _start_replay(out: Path) -> subprocess.Popen:
    return subprocess.Popen([str(EXE), "replay", str(POLE), "--out", str(out), "--rate", "1",
                             "--no-plots"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)


def _wait_for_nodes(proc: subprocess.Popen, n: int = 5, timeout_s: float = 60) -> list[int]:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        kids = _children(proc.pid)
        if len(kids) >= n:
            return kids
        time.sleep(0.1)
    raise AssertionError("replay never started its nodes")


def _wait_until_streaming(out: Path, timeout_s: float = 60) -> None:
    """The recorder has opened its file: the nodes are configured and the replay is on."""
    deadline = time.monotonic() + timeout_s
    while not list(out.glob(".staging-*/.results-*")):
        assert time.monotonic() < deadline, "the replay never started streaming"
        time.sleep(0.05)


def _node_of(pid: int) -> str:
    """What names a node process: its command line (started as an executable) and its process
    name (forked from the replay: ``cp-<node>``, nodes/forked.py)."""
    cmdline = Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
    return cmdline + " " + Path(f"/proc/{pid}/comm").read_text().strip()


@pytest.mark.parametrize("name, module", [("cfc_filter", "cfc_node"),
                                          ("kinematics", "kinematics_node"),
                                          ("kelvin_model", "model_node"),
                                          ("diagnosis", "diagnosis_node"),
                                          ("recorder", "recorder_node")])
def test_killing_a_node_stops_the_run_naming_it(tmp_path, name, module):
    out = tmp_path / "killed"
    proc = _start_replay(out)
    kids = _wait_for_nodes(proc)
    _wait_until_streaming(out)
    time.sleep(1.0)  # mid-replay: the record takes 3.3 s at --rate 1
    victim = next(k for k in kids if module in _node_of(k) or f"cp-{name}"[:15] in _node_of(k))
    os.kill(victim, signal.SIGKILL)
    t0 = time.monotonic()
    rc = proc.wait(timeout=30)
    assert time.monotonic() - t0 < 5.0
    err = proc.stderr.read()
    assert rc == 3 and f"node {name} failed" in err and "Traceback" not in err
    assert not any(Path(f"/proc/{k}").exists() and "Z" not in _stat(k) for k in kids)
    assert not (out / "report.json").exists() and not (out / "results.mcap").exists()


def _stat(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/stat").read_text().split()[2]
    except OSError:
        return "Z"


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_interrupting_replay_stops_everything(tmp_path, sig):
    out = tmp_path / "stopped"
    proc = _start_replay(out)
    kids = _wait_for_nodes(proc)
    # the command forks its node processes (nodes/forked.py), each named after its node as
    # soon as it runs
    names, deadline = None, time.monotonic() + 10.0
    while names != sorted(f"cp-{name}"[:15] for name in NODES) and time.monotonic() < deadline:
        names = sorted(Path(f"/proc/{k}/comm").read_text().strip() for k in kids)
        time.sleep(0.05)
    assert names == sorted(f"cp-{name}"[:15] for name in NODES)
    time.sleep(1.0)
    proc.send_signal(sig)
    t0 = time.monotonic()
    rc = proc.wait(timeout=30)
    assert time.monotonic() - t0 < 5.0
    assert rc == 130, proc.stderr.read()
    time.sleep(0.2)
    assert not any(Path(f"/proc/{k}").exists() and _stat(k) != "Z" for k in kids)
    assert not (out / "report.json").exists() and not (out / "results.mcap").exists()


def test_two_replays_at_once_do_not_see_each_other(tmp_path):
    """Each run has its own domain and namespace: run two on one machine at the same time.
    One forks its node processes (the default), the other starts them as executables
    (nodes/forked.py): the recordings must be the same."""
    outs = [tmp_path / "a", tmp_path / "b"]
    envs = [dict(os.environ), dict(os.environ, CRASH_PIPELINE_NODE_START="exec")]
    procs = [subprocess.Popen([str(EXE), "replay", str(POLE), "--out", str(o), "--no-plots"],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=e)
             for o, e in zip(outs, envs, strict=True)]
    for p in procs:
        assert p.wait(timeout=300) == 0, p.stderr.read()
    pa, pb = (canonical_payloads(o) for o in outs)
    assert pa == pb  # neither picked up the other's messages (and both are complete)
    ra, rb = (json.loads((o / "report.json").read_text()) for o in outs)
    ra["pipeline"].pop("timings"), rb["pipeline"].pop("timings")
    assert ra == rb
    assert sum(1 for _ in pa["/crash_pipeline/kinematics"]) == len(
        read_results(outs[0])["/crash_pipeline/filtered"])
