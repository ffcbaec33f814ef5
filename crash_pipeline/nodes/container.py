"""The pipeline nodes as components of one process: one rclpy context, one executor.

What a ROS 2 component container does, for the pipeline's Python nodes: the same node classes,
built from the same parameters (``common.build_node``, the context's ``--params-file``) on the
same topics, QoS and namespace, spun by one executor next to the replay node. Each node keeps
its own supervision (``common.NodeWatch``: the READY handshake, the discovery, stall and finish
timeouts), so a node's fault still fails the run naming the node; what is given up is the
process boundary: a node that crashes the interpreter or blocks the executor takes every node
with it (``replay`` without ``--composed`` runs one process per node for that isolation).

The executor is rclpy's events executor (``common.new_executor``, as each node process uses)
unless asked otherwise: the callbacks are short (the end-of-run work runs on threads of its own)
and hold the GIL, so a thread pool only adds hand-overs (``MultiThreadedExecutor``: the pole's
batches streamed through in 4.1 s against 1.9 s with a ``SingleThreadedExecutor``), and the
events executor waits and dispatches in C++ (``benchmarks/bench_replay.py --mode composed
--composed-executor single|multi|events``; docs/decisions.md).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from contextlib import nullcontext

from rclpy.executors import Executor, MultiThreadedExecutor, SingleThreadedExecutor
from rclpy.logging import LoggingSeverity
from rclpy.node import Node

from crash_pipeline.nodes.common import (
    NodeWatch,
    ParameterError,
    PipelineNode,
    build_node,
    new_executor,
    private_nodes,
)

#: executor kinds a container can spin its nodes with
EXECUTORS: dict[str, Callable[[], Executor]] = {"events": new_executor,
                                                "single": SingleThreadedExecutor,
                                                "multi": MultiThreadedExecutor}
DEFAULT_EXECUTOR = "events"


class Container:
    """Pipeline nodes (``name -> class``) built and spun in this process, in the current
    context; ``destroy`` ends them (idempotent), the context's owner then shuts it down."""

    def __init__(self, classes: dict[str, type[PipelineNode]],
                 executor: str | None = None, *, private: bool = False) -> None:
        """``private``: the nodes are a private run's (the replay's): no parameter services
        (``common.private_run``)."""
        self.classes = dict(classes)
        self.private = private
        self.executor_kind = executor or DEFAULT_EXECUTOR
        self.executor = EXECUTORS[self.executor_kind]()
        self.nodes: dict[str, PipelineNode] = {}
        self._watches: dict[str, NodeWatch] = {}
        self._others: list[Node] = []
        self._failure: str | None = None
        self._destroyed = False

    def add(self, node: Node) -> None:
        """Spin ``node`` too (the replay node): not supervised, destroyed with the others."""
        self._others.append(node)
        self.executor.add_node(node)

    def build(self) -> None:
        """Build every node in order; one that can not be built (a bad or unknown parameter)
        is the container's failure, reported by ``check``."""
        for name, cls in self.classes.items():
            try:
                with private_nodes() if self.private else nullcontext():
                    node = build_node(cls)
            except Exception as err:  # noqa: BLE001 - one line naming the node, as a process
                text = str(err) if isinstance(err, ParameterError) \
                    else f"{type(err).__name__}: {err}"
                self._failure = f"node {name} failed: {' '.join(text.split())}"
                return
            # the node's failure reaches the user in the replay's error, naming it; its log
            # lines would only interleave with the progress line (as a process, they go to
            # its own log)
            node.get_logger().set_level(LoggingSeverity.FATAL)
            self.nodes[name] = node
            self._watches[name] = NodeWatch(node)
            self.executor.add_node(node)

    def spin_once(self, timeout_s: float) -> None:
        self.executor.spin_once(timeout_sec=timeout_s)

    def check(self) -> str | None:
        """The checks each node's own spin loop makes (``NodeWatch``); the first failure, as
        ``node NAME failed: ...``, or None."""
        if self._failure is not None:
            return self._failure
        now = time.monotonic()
        for name, node in self.nodes.items():
            if node.failure is not None:
                self._failure = f"node {name} failed: {node.failure}"
                return self._failure
            if not node.done:
                self._watches[name].check(now)
        return None

    def wait_done(self, timeout_s: float) -> str | None:
        """Spin until every node is done and its messages are delivered; the failure (naming
        the node) if one fails or is not done within ``timeout_s``, else None."""
        deadline = time.monotonic() + timeout_s
        while (failure := self.check()) is None:
            pending = [name for name, node in self.nodes.items() if not node.done]
            if not pending:
                break
            if time.monotonic() > deadline:
                return f"node {pending[0]} did not finish within {timeout_s:g} s"
            self.spin_once(0.01)
        else:
            return failure
        for node in self.nodes.values():
            node.flush(self.spin_once)
        return None

    def destroy(self) -> None:
        """Stop the executor (waiting for callbacks in flight) and destroy every node; a
        recorder that is not done removes its partial file."""
        if self._destroyed:
            return
        self._destroyed = True
        nodes = [*self.nodes.values(), *self._others]
        for node in nodes:
            self.executor.remove_node(node)
        self.executor.shutdown(timeout_sec=5.0)
        for node in nodes:
            node.destroy_node()
