"""What every pipeline node shares: lossless topics, sequence checks, acks, timeouts, exit codes.

Lock-step contract (issue 5): batch ``seq`` k of every stage is computed from exactly batch k
of its inputs (plus the node's own state), so results never depend on scheduling. Every node
checks that sequence numbers arrive without gaps and fails loudly on a gap, on a peer that
never appears (discovery timeout) or one that stops sending (stall timeout). After each batch a
node publishes ``Ack(node, seq)`` on the run's ``acks`` topic; the replay uses them for flow
control and to name a stalled stage.
"""

from __future__ import annotations

import array
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Sequence

import numpy as np
import rclpy
from crash_pipeline_msgs.msg import Ack
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from crash_pipeline.nodes.qos import LOSSLESS

#: Ack.seq a node sends once all its inputs and outputs are matched (it is safe to start).
READY = 2**64 - 1

EXIT_OK = 0
EXIT_FAILED = 3       # a pipeline fault: gap, stall, no peer, bad data
EXIT_INTERRUPTED = 130


def to_array(values: np.ndarray) -> array.array:
    """numpy → the ``array('d')`` rclpy float64[] fields hold (one copy, no Python loop)."""
    out = array.array("d")
    out.frombytes(np.ascontiguousarray(values, dtype=np.float64).tobytes())
    return out


def from_array(values) -> np.ndarray:
    """A float64[] message field as a numpy array (no copy for array('d'))."""
    if isinstance(values, array.array):
        return np.frombuffer(values, dtype=np.float64)
    return np.asarray(values, dtype=np.float64)


def in_analysis_window(t_s: np.ndarray, span_s, sample_rate_hz: float) -> np.ndarray:
    """Samples inside the span the offline analysis reads (parameter ``analysis_window_s``).

    A long record streams through the pipeline whole, but the end-of-run summaries use only
    this span, as ``analyze`` does (EventWindow): memory stays bounded by the window.
    """
    half = 0.5 / sample_rate_hz if sample_rate_hz > 0 else 0.0
    return (t_s >= span_s[0] - half) & (t_s <= span_s[1] + half)


class SequenceChecker:
    """Batches on one topic must arrive as 0, 1, 2, ... (RELIABLE + KEEP_ALL: a gap is a fault)."""

    def __init__(self, topic: str) -> None:
        self.topic = topic
        self.expected = 0

    def check(self, seq: int) -> str | None:
        if seq != self.expected:
            msg = (f"sequence gap on {self.topic}: expected batch {self.expected}, got {seq} "
                   "(lost or reordered messages)")
            return msg
        self.expected += 1
        return None


class PipelineNode(Node):
    """Base of the pipeline nodes (all parameters come from the run's params file)."""

    def __init__(self, name: str) -> None:
        super().__init__(name, automatically_declare_parameters_from_overrides=True)
        self._ack_pub = self.create_publisher(Ack, "acks", LOSSLESS)
        self.failure: str | None = None
        self.done = False
        self.last_input = time.monotonic()
        self.inputs: list[str] = []
        self._subs: list = []
        self._outputs: list[tuple[object, int]] = []  # (publisher, matched subscribers needed)

    def output(self, msg_type, topic: str):
        """A lossless output; ``subscribers.<topic>`` (default 1) readers must match first."""
        pub = self.create_publisher(msg_type, topic, LOSSLESS)
        self._outputs.append((pub, int(self.param(f"subscribers.{topic}", 1))))
        return pub

    def ready(self) -> bool:
        """Every input has a publisher and every output its subscribers (nothing can be lost)."""
        return (all(s.get_publisher_count() > 0 for s in self._subs)
                and all(p.get_subscription_count() >= n for p, n in self._outputs)
                and self._ack_pub.get_subscription_count() >= int(self.param("subscribers.acks",
                                                                             1)))

    def param(self, name: str, default=None):
        if self.has_parameter(name):
            return self.get_parameter(name).value
        if default is None:
            raise KeyError(f"{self.get_name()}: missing parameter '{name}'")
        return default

    def fail(self, message: str) -> None:
        if self.failure is None:
            self.failure = message

    def ack(self, seq: int) -> None:
        self._ack_pub.publish(Ack(node=self.get_name(), seq=int(seq)))

    def subscribe(self, msg_type, topic: str, callback: Callable, *, raw: bool = False):
        """A lossless input; every message counts as progress for the stall timeout."""
        self.inputs.append(topic)

        def wrapped(msg) -> None:
            self.last_input = time.monotonic()
            if self.failure is not None:
                return
            try:
                callback(msg)
            except Exception as err:  # noqa: BLE001 - a node reports and exits, never hangs
                self.fail(f"{type(err).__name__}: {err}")

        sub = self.create_subscription(msg_type, topic, wrapped, LOSSLESS, raw=raw)
        self._subs.append(sub)
        return sub

    def publishers_flushed(self) -> bool:
        """Every publisher's messages acknowledged by its (reliable) subscribers."""
        timeout = rclpy.duration.Duration(seconds=0.05)
        return all(pub.wait_for_all_acked(timeout) for pub in self.publishers)


def spin_node(node: PipelineNode, *, discovery_timeout_s: float = 30.0,
              stall_timeout_s: float = 30.0) -> int:
    """Spin until the node is done (0) or has failed (3); prints one line on failure."""
    started = time.monotonic()
    discovered = False
    try:
        while True:
            rclpy.spin_once(node, timeout_sec=0.02)
            now = time.monotonic()
            if node.failure is not None:
                print(f"{node.get_name()}: error: {node.failure}", file=sys.stderr, flush=True)
                return EXIT_FAILED
            if node.done:
                deadline = now + 5.0
                while not node.publishers_flushed() and time.monotonic() < deadline:
                    rclpy.spin_once(node, timeout_sec=0.01)
                return EXIT_OK
            if not discovered:
                if node.ready():
                    discovered = True
                    node.ack(READY)
                    node.last_input = now
                elif now - started > discovery_timeout_s:
                    missing = [t for t in node.inputs if node.count_publishers(t) == 0]
                    what = (f"no publisher on {', '.join(missing)}" if missing
                            else "its outputs' subscribers never matched")
                    print(f"{node.get_name()}: error: {what} after {discovery_timeout_s:g} s "
                          "(peer not started, or on another ROS_DOMAIN_ID?)", file=sys.stderr,
                          flush=True)
                    return EXIT_FAILED
            elif now - node.last_input > stall_timeout_s:
                print(f"{node.get_name()}: error: no message on {', '.join(node.inputs)} for "
                      f"{stall_timeout_s:g} s (stalled peer?)", file=sys.stderr, flush=True)
                return EXIT_FAILED
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED


#: Set by the replay, which starts the nodes while it is still analysing the bag: the node
#: process does its slow imports meanwhile and waits here for the run's parameters file.
WAIT_ENV = "CRASH_PIPELINE_WAIT_FOR_PARAMS"


def _wait_for_params_file(timeout_s: float = 120.0) -> None:
    path = os.environ.get(WAIT_ENV)
    if not path:
        return
    deadline = time.monotonic() + timeout_s
    parent = os.getppid()
    while not os.path.exists(path):
        if time.monotonic() > deadline or os.getppid() != parent:
            raise KeyboardInterrupt  # the replay went away: nothing to do
        time.sleep(0.01)


def run_node(factory: Callable[[], PipelineNode], args: Sequence[str] | None = None) -> int:
    """Entry point shared by the node executables (``ros2 run crash_pipeline NAME``)."""
    # SIGTERM (the replay stopping its children) ends the node like Ctrl-C does; rclpy's own
    # handlers are off so that both end the spin loop the same, clean way.
    def interrupt(*_):
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, interrupt)
    signal.signal(signal.SIGINT, interrupt)
    try:
        _wait_for_params_file()
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED
    rclpy.init(args=list(sys.argv if args is None else args),
               signal_handler_options=SignalHandlerOptions.NO)
    node = None
    rc = EXIT_FAILED
    try:
        node = factory()
        rc = spin_node(node, discovery_timeout_s=float(node.param("discovery_timeout_s", 30.0)),
                       stall_timeout_s=float(node.param("stall_timeout_s", 30.0)))
    except KeyboardInterrupt:
        rc = EXIT_INTERRUPTED
    except Exception as err:  # noqa: BLE001 - one line, no traceback (INTERFACE.md)
        name = node.get_name() if node is not None else "node"
        print(f"{name}: error: {type(err).__name__}: {err}", file=sys.stderr, flush=True)
        rc = EXIT_FAILED
    finally:
        # The node's work is done (or failed) here; a DDS participant can take long to go
        # away when its peers vanish first, so a watchdog ends the process if shutting down
        # hangs: nothing of value is lost at this point.
        watchdog = threading.Timer(5.0, lambda: os._exit(rc))
        watchdog.daemon = True
        watchdog.start()
        if node is not None:
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
        watchdog.cancel()
    return rc
