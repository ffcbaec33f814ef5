"""What every pipeline node shares: typed parameters, lossless topics, sequence checks, acks,
end-of-run work off the callbacks, timeouts and exit codes.

Lock-step contract: batch ``seq`` k of every stage is computed from exactly batch k of its
inputs (plus the node's own state), so results never depend on scheduling. Every node checks
that sequence numbers arrive without gaps and fails loudly on a gap, on a peer that never
appears (discovery timeout) or one that stops sending (stall timeout). The recorder publishes
``Ack(node, seq)`` on the run's ``acks`` topic after each batch (the replay's flow control), the
other stages after every ``ACK_EVERY``-th (the replay names a stalled stage by them).

Parameters are declared with their types and descriptors (``Param``); the physical ones have no
default, so a missing one stops the node with one line naming it, and a parameter the node does
not declare (a typo in the parameters file) is refused rather than silently ignored.
"""

from __future__ import annotations

import array
import faulthandler
import math
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import rclpy
from crash_pipeline_msgs.msg import Ack
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.exceptions import (
    InvalidParameterTypeException,
    InvalidParameterValueException,
    ParameterUninitializedException,
)
from rclpy.executors import Executor, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions

from crash_pipeline.nodes import cdr, watchdog
from crash_pipeline.nodes.qos import LOSSLESS

#: Ack.seq a node sends once all its inputs and outputs are matched (it is safe to start).
READY = 2**64 - 1

EXIT_OK = 0
EXIT_FAILED = 3       # a pipeline fault: gap, stall, no peer, bad data, bad parameter
EXIT_INTERRUPTED = 130

INF = math.inf


#: a stage acknowledges every ACK_EVERY-th batch (and the final one): only the recorder's acks,
#: one per batch, drive the flow control; the others name a stalled stage, and an ack per
#: batch from each stage was a third of the replay's callbacks (docs/decisions.md)
ACK_EVERY = 8


def quiet_publisher() -> dict:
    """``create_publisher`` keywords for a pipeline topic without rclpy's QoS event handlers.

    By default every publisher and subscription gets two (incompatible QoS, incompatible type:
    a warning in the log), and the executor walks each of them in Python at every
    ``spin_once``, a dozen times per batch and node. Without them the pole sample streamed
    through the composed nodes in 0.66 s instead of 1.09 s (median of 3, one session). The
    pipeline's topics are private to its run (a namespace and a DDS domain of its own, one QoS
    and one type each): there is nobody whose mismatch those handlers would report.
    """
    return {"event_callbacks": PublisherEventCallbacks(use_default_callbacks=False)}


def quiet_subscription() -> dict:
    """``create_subscription`` keywords without the QoS event handlers (``quiet_publisher``)."""
    return {"event_callbacks": SubscriptionEventCallbacks(use_default_callbacks=False)}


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


@dataclass(frozen=True)
class Param:
    """One node parameter: name, type, meaning and (inclusive) range.

    ``default=None`` declares it without a default: it must come from the parameters file,
    and reading it unset is an error naming it. Every parameter is read once, at start-up,
    so all are read-only.
    """

    name: str
    type: Parameter.Type
    description: str
    default: Any = None
    range: tuple[float, float] | None = None

    @property
    def required(self) -> bool:
        return self.default is None

    def descriptor(self) -> ParameterDescriptor:
        desc = ParameterDescriptor(name=self.name, type=self.type.value, read_only=True,
                                   description=self.description)
        if self.range is not None and self.type == Parameter.Type.DOUBLE:
            desc.floating_point_range = [FloatingPointRange(
                from_value=float(self.range[0]), to_value=float(self.range[1]), step=0.0)]
        elif self.range is not None and self.type == Parameter.Type.INTEGER:
            desc.integer_range = [IntegerRange(from_value=int(self.range[0]),
                                               to_value=int(self.range[1]), step=0)]
        if self.required:
            desc.additional_constraints = "required (no default)"
        return desc


def subscribers_param(topic: str) -> Param:
    """How many readers of ``topic`` must match before the node reports itself ready."""
    return Param(f"subscribers.{topic}", Parameter.Type.INTEGER,
                 f"matched subscribers of '{topic}' needed before the first batch", 1, (0, 64))


#: declared by every pipeline node
COMMON_PARAMETERS = (
    Param("discovery_timeout_s", Parameter.Type.DOUBLE,
          "give up if inputs/outputs have not matched within this time [s]", 30.0, (0.1, 3600)),
    Param("stall_timeout_s", Parameter.Type.DOUBLE,
          "give up if no input arrives for this long while batches flow [s]", 30.0,
          (0.1, 3600)),
    Param("finish_timeout_s", Parameter.Type.DOUBLE,
          "give up if the end-of-run work (own, or the peer's it waits for) takes longer [s]",
          600.0, (0.1, 36000)),
    subscribers_param("acks"),
)


#: Set by the replay for the nodes of its run (workflow/replay.py). Their domain and namespace
#: are private, so no tool can reach a node's parameter services; without them a node has seven
#: services fewer to announce and to walk at every ``spin_once`` (measured in docs/decisions.md,
#: "Start-up and exit of a run"). Started on their own, the nodes keep them.
PRIVATE_RUN_ENV = "CRASH_PIPELINE_PRIVATE_RUN"

#: set while :func:`private_nodes` builds a composed run's nodes
_private_here = False


def private_run() -> bool:
    """True for a node of a replay's own run: a node process it started (``PRIVATE_RUN_ENV``)
    or a node it builds in its own process (:func:`private_nodes`)."""
    return _private_here or os.environ.get(PRIVATE_RUN_ENV) == "1"


@contextmanager
def private_nodes() -> Iterator[None]:
    """The pipeline nodes built inside are a private run's (the composed replay's)."""
    global _private_here
    before, _private_here = _private_here, True
    try:
        yield
    finally:
        _private_here = before


class ParameterError(ValueError):
    """A parameter is missing, of the wrong type, out of range or unknown."""


class SequenceChecker:
    """Batches on one topic must arrive as 0, 1, 2, ... (RELIABLE + KEEP_ALL: a gap is a fault)."""

    def __init__(self, topic: str) -> None:
        self.topic = topic
        self.expected = 0

    def check(self, seq: int) -> str | None:
        if seq != self.expected:
            return (f"sequence gap on {self.topic}: expected batch {self.expected}, got {seq} "
                    "(lost or reordered messages)")
        self.expected += 1
        return None


class PipelineNode(Node):
    """Base of the pipeline nodes: ``NAME`` and ``PARAMETERS`` are set by each node class."""

    NAME: ClassVar[str]
    PARAMETERS: ClassVar[tuple[Param, ...]] = ()

    @classmethod
    def prepare(cls) -> None:
        """Work a node process can do before its parameters exist (slow imports): the replay
        starts the processes while it still analyses the bag, and they wait for it."""

    def __init__(self) -> None:
        super().__init__(self.NAME, start_parameter_services=not private_run())
        self._specs: dict[str, Param] = {}
        for spec in COMMON_PARAMETERS + self.PARAMETERS:
            self.declare(spec)
        self._ack_pub = self.create_publisher(Ack, "acks", LOSSLESS, **quiet_publisher())
        self._acks_needed = self.value("subscribers.acks")
        self.failure: str | None = None
        self.done = False
        #: since when the node is in its end phase (monotonic s): every batch is in, what is
        #: left is end-of-run work (its own, or a peer's it waits for); no stall timeout then
        self.finishing_since: float | None = None
        self.last_input = time.monotonic()
        self.inputs: list[str] = []
        self._subs: list = []
        self._outputs: list[tuple[object, int]] = []  # (publisher, matched subscribers needed)
        self._end_result: tuple[Callable[[Any], None], Any] | None = None
        self._end_error: BaseException | None = None

    # -- parameters ---------------------------------------------------------------------
    def declare(self, spec: Param) -> None:
        """Declare ``spec`` (typed, with its descriptor; without a default if required)."""
        self._specs[spec.name] = spec
        try:
            self.declare_parameter(spec.name, spec.type if spec.required else spec.default,
                                   spec.descriptor())
        except (InvalidParameterTypeException, InvalidParameterValueException) as err:
            raise ParameterError(f"parameter '{spec.name}' ({spec.description}): "
                                 f"{' '.join(str(err).split())}") from None

    def value(self, name: str) -> Any:
        """A declared parameter's value; a required one that was not given is an error."""
        try:
            return self.get_parameter(name).value
        except ParameterUninitializedException:
            spec = self._specs[name]
            raise ParameterError(f"missing required parameter '{name}' ({spec.description})"
                                 ) from None

    def reject_unknown_parameters(self) -> None:
        """Every parameter given to this node must be one it declares (catches typos)."""
        # rclpy keeps the parameters-file values meant for this node in _parameter_overrides;
        # there is no public accessor.
        given = getattr(self, "_parameter_overrides", {})
        unknown = sorted(n for n in given if not self.has_parameter(n))
        if unknown:
            raise ParameterError(f"unknown parameter(s) {', '.join(unknown)} (declared: "
                                 f"{', '.join(sorted(self._specs))})")

    # -- topics ---------------------------------------------------------------------------
    def output(self, msg_type, topic: str):
        """A lossless output; ``subscribers.<topic>`` (default 1) readers must match first."""
        pub = self.create_publisher(msg_type, topic, LOSSLESS, **quiet_publisher())
        self.declare(subscribers_param(topic))
        self._outputs.append((pub, self.value(f"subscribers.{topic}")))
        return pub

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

        sub = self.create_subscription(msg_type, topic, wrapped, LOSSLESS, raw=raw,
                                       **quiet_subscription())
        self._subs.append(sub)
        return sub

    def subscribe_batches(self, msg_type, topic: str, callback: Callable):
        """A lossless batch input taken as CDR bytes: ``callback`` gets the fields with the
        ``float64[]`` ones as numpy views of the received bytes (``cdr.decode``)."""
        kind = msg_type.__name__
        return self.subscribe(msg_type, topic, lambda raw: callback(cdr.decode(kind, raw)),
                              raw=True)

    def ready(self) -> bool:
        """Every input has a publisher and every output its subscribers (nothing can be lost)."""
        return (all(s.get_publisher_count() > 0 for s in self._subs)
                and all(p.get_subscription_count() >= n for p, n in self._outputs)
                and self._ack_pub.get_subscription_count() >= self._acks_needed)

    def ack(self, seq: int) -> None:
        self._ack_pub.publish(cdr.encode("Ack", node=self.get_name(), seq=int(seq)))

    def publish_batch(self, pub, *, last: bool = False, **fields) -> None:
        """Publish a batch of ``pub``'s type (CDR bytes written from numpy: ``cdr.encode``)
        and acknowledge every ACK_EVERY-th ``seq`` and the record's final one; ``last``: the
        node is done."""
        pub.publish(cdr.encode(pub.msg_type.__name__, **fields))
        if last or fields.get("final") or fields["seq"] % ACK_EVERY == 0:
            self.ack(fields["seq"])
        if last:
            self.done = True

    def publishers_flushed(self) -> bool:
        """Every publisher's messages acknowledged by its (reliable) subscribers."""
        timeout = rclpy.duration.Duration(seconds=0.05)
        return all(pub.wait_for_all_acked(timeout) for pub in self.publishers)

    def flush(self, spin_once: Callable[[float], None], timeout_s: float = 5.0) -> None:
        """Spin (``spin_once(seconds)``) until every publisher's messages are acknowledged, for
        at most ``timeout_s``: a done node leaves nothing half-delivered behind."""
        deadline = time.monotonic() + timeout_s
        while not self.publishers_flushed() and time.monotonic() < deadline:
            spin_once(0.01)

    # -- failures and the end of the run ---------------------------------------------------
    def fail(self, message: str) -> None:
        """Record the node's first fault (logged now; the process exits with it)."""
        if self.failure is None:
            self.failure = " ".join(str(message).split())
            self.get_logger().error(self.failure)

    def begin_finish(self) -> None:
        """Every batch is in: from now on the finish timeout applies, not the stall timeout."""
        if self.finishing_since is None:
            self.finishing_since = time.monotonic()

    def run_at_end(self, work: Callable[[], Any], then: Callable[[Any], None]) -> None:
        """Run the end-of-run ``work`` on a worker thread, then ``then(result)`` on the
        spinning thread (where the node publishes; :meth:`poll_end_of_run`, which the spin
        loop's ``NodeWatch`` calls): the callback that saw the last input returns at once."""
        self.begin_finish()

        def target() -> None:
            try:
                self._end_result = (then, work())
            except Exception as err:  # noqa: BLE001 - reported on the spinning thread
                self._end_error = err

        threading.Thread(target=target, name=f"{self.get_name()}-end-of-run",
                         daemon=True).start()

    def poll_end_of_run(self) -> None:
        """Hand the end-of-run result (or error) to the node, if the worker has one. Polled,
        not signalled: the events executor has no guard conditions."""
        if self._end_error is not None:
            err, self._end_error = self._end_error, None
            self.fail(f"end of run: {type(err).__name__}: {err}")
            return
        if self._end_result is None:
            return
        (then, result), self._end_result = self._end_result, None
        try:
            then(result)
        except Exception as err:  # noqa: BLE001 - a node reports and exits, never hangs
            self.fail(f"end of run: {type(err).__name__}: {err}")


class NodeWatch:
    """What a node's spin loop checks between callbacks: once its inputs and outputs are matched
    it announces itself ready (``Ack(READY)``); before that the discovery timeout applies,
    while batches flow the stall timeout, in the end phase the finish timeout (a timeout is a
    failure of the node, ``node.failure``). One per node, in a process of its own or composed."""

    def __init__(self, node: PipelineNode) -> None:
        self.node = node
        self.discovery_s = node.value("discovery_timeout_s")
        self.stall_s = node.value("stall_timeout_s")
        self.finish_s = node.value("finish_timeout_s")
        self.started = time.monotonic()
        self.discovered = False

    def check(self, now: float) -> None:
        node = self.node
        node.poll_end_of_run()
        if not self.discovered:
            if node.ready():
                self.discovered = True
                # logged first: rclpy's first log call in a process looks its caller up through
                # every loaded module's file (~160 ms of CPU), which must not delay the first batch
                node.get_logger().info(f"ready: inputs {', '.join(node.inputs)} matched")
                node.ack(READY)
                node.last_input = now
            elif now - self.started > self.discovery_s:
                missing = [t for t in node.inputs if node.count_publishers(t) == 0]
                what = (f"no publisher on {', '.join(missing)}" if missing
                        else "its outputs' subscribers never matched")
                node.fail(f"{what} after {self.discovery_s:g} s (peer not started, or on "
                          "another ROS_DOMAIN_ID?)")
        elif node.finishing_since is not None:
            if now - node.finishing_since > self.finish_s:
                node.fail(f"the end of the run took longer than {self.finish_s:g} s")
        elif now - node.last_input > self.stall_s:
            node.fail(f"no message on {', '.join(node.inputs)} for {self.stall_s:g} s "
                      "(stalled peer?)")


def spin_node(node: PipelineNode, executor: Executor) -> int:
    """Spin until the node is done (0) or has failed (3); ``node.failure`` says why."""
    executor.add_node(node)
    watch = NodeWatch(node)
    try:
        while True:
            # in the end phase the loop also polls for the end-of-run work's result
            executor.spin_once(timeout_sec=0.02 if node.finishing_since is None else 0.005)
            if node.failure is not None:
                return EXIT_FAILED
            if node.done:
                node.flush(lambda t: executor.spin_once(timeout_sec=t))
                node.get_logger().info("done")
                return EXIT_OK
            watch.check(time.monotonic())
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED


def new_executor() -> Executor:
    """The executor a node is spun with: rclpy's events executor (its waiting and dispatch in
    C++), else the single-threaded one. Measured in docs/decisions.md ("The events
    executor"): at ``--rate 1`` with 10 ms batches the latency p50 ~5 -> 2-4 ms."""
    try:
        from rclpy.experimental import EventsExecutor
    except ImportError:  # an rclpy without it
        return SingleThreadedExecutor()
    return EventsExecutor()


def build_node(factory: type[PipelineNode]) -> PipelineNode:
    """The node built from the parameters of the current rclpy context (a node process's
    ``--params-file``, or the replay's when the nodes are composed into it); a parameter the
    node does not declare is refused (``ParameterError``; shutting the context down destroys
    the refused node)."""
    node = factory()
    node.reject_unknown_parameters()
    return node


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


#: how long a finished node's DDS teardown may take before its watchdog ends the process
TEARDOWN_TIMEOUT_S = 5.0


def _fatal_line(name: str, message: str) -> str:
    return f"{name}: error: {' '.join(message.split())}\n"


def _fatal(name: str, message: str) -> None:
    """The one line a failing node leaves on stderr (the replay quotes it, naming the node)."""
    sys.stderr.write(_fatal_line(name, message))
    sys.stderr.flush()


def run_node(factory: type[PipelineNode], args: Sequence[str] | None = None) -> int:
    """Entry point shared by the node executables (``ros2 run crash_pipeline NAME``)."""
    # SIGTERM (the replay stopping its children) ends the node like Ctrl-C does; rclpy's own
    # handlers are off so that both end the spin loop the same, clean way.
    def interrupt(*_):
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, interrupt)
    signal.signal(signal.SIGINT, interrupt)
    try:
        factory.prepare()
        _wait_for_params_file()
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED
    try:
        rclpy.init(args=list(sys.argv if args is None else args),
                   signal_handler_options=SignalHandlerOptions.NO)
    except Exception as err:  # noqa: BLE001 - e.g. an unreadable parameters file
        _fatal(factory.NAME, f"{type(err).__name__}: {err}")
        return EXIT_FAILED
    node = None
    executor = new_executor()
    rc = EXIT_FAILED
    fatal: str | None = None
    try:
        node = build_node(factory)
        rc = spin_node(node, executor)
        if rc == EXIT_FAILED:
            fatal = node.failure or "failed"
    except KeyboardInterrupt:
        rc = EXIT_INTERRUPTED
    except Exception as err:  # noqa: BLE001 - one line, no traceback (INTERFACE.md)
        # a bad parameter or input while the node is being set up
        fatal = str(err) if isinstance(err, ParameterError) else f"{type(err).__name__}: {err}"
        rclpy.logging.get_logger(factory.NAME).error(" ".join(fatal.split()))
        rc = EXIT_FAILED
    finally:
        name = node.get_name() if node is not None else factory.NAME
        # The node's work is done (or failed) here. Destroying its DDS entities can block in
        # Fast DDS, with the interpreter lock held, when peers vanish at the same time; a C
        # watchdog then ends the process with the node's status: nothing of value is lost now.
        # It stays armed through interpreter finalization, which can block the same way.
        # Before it fires, faulthandler writes where it blocked to the node's log (the cause
        # to report upstream).
        faulthandler.dump_traceback_later(0.8 * TEARDOWN_TIMEOUT_S)
        last = _fatal_line(name, fatal) if fatal is not None else ""
        watchdog.arm(TEARDOWN_TIMEOUT_S, rc, last + f"{name}: warning: DDS teardown took over "
                     f"{TEARDOWN_TIMEOUT_S:g} s; the process ended without it\n")
        executor.shutdown(timeout_sec=0.0)
        if node is not None:
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
        if fatal is not None:  # last, after whatever the node logged while stopping
            _fatal(name, fatal)
    return rc
