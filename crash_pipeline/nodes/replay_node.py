"""Replay node: publishes a recorded test's channels as batches, in lock-step with the pipeline.

Flow control: batch k is published only while k - (last batch the recorder has seen pass the
whole pipeline) < ``window`` batches, so nothing is dropped at any speed and memory stays
bounded. ``rate`` 0 = as fast as that allows, 1 = real time (paced by the stamps). Optionally
publishes ``/clock`` with each batch's stamp.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator

import numpy as np
from crash_pipeline_msgs.msg import Ack, SampleBatch, Summary
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.node import Node
from rclpy.parameter import Parameter

from crash_pipeline.core.record import AXIS_INDEX, CrashTest
from crash_pipeline.errors import CrashInputError
from crash_pipeline.nodes import cdr
from crash_pipeline.nodes.common import READY, Param, quiet_publisher, quiet_subscription
from crash_pipeline.nodes.qos import LOSSLESS


def raw_channel_names(test: CrashTest) -> list[str]:
    """The replayed channels: every measured one (never an unmeasured axis)."""
    names = []
    for axis in test.accel_axes:
        names.append(f"accel1_{axis}_mps2")
        if test.accel2_mps2 is not None:
            names.append(f"accel2_{axis}_mps2")
    names += [f"gyro_{axis}_radps" for axis in test.gyro_axes]
    return names


def _columns(names: list[str], acc1: np.ndarray, acc2: np.ndarray | None,
             gyro: np.ndarray) -> np.ndarray:
    arrays = {"accel1": acc1, "accel2": acc2, "gyro": gyro}
    return np.column_stack([arrays[n.split("_")[0]][:, AXIS_INDEX[n.split("_")[1]]]
                            for n in names])


def raw_channels(test: CrashTest) -> tuple[list[str], np.ndarray]:
    """Names and (N, channels) samples of every measured channel of ``test``."""
    names = raw_channel_names(test)
    return names, _columns(names, test.accel1_mps2, test.accel2_mps2, test.gyro_radps)


#: the replay's settings, as parameters of its node (given by ``run_replay``'s arguments)
PARAMETERS = (
    Param("batch_size", Parameter.Type.INTEGER, "samples per raw batch", range=(1, 10**7)),
    Param("window", Parameter.Type.INTEGER,
          "flow control: batches published ahead of the last one recorded", range=(1, 10**6)),
    Param("rate", Parameter.Type.DOUBLE, "0: as fast as lock-step allows; 1: real time",
          range=(0.0, 1e6)),
    Param("clock", Parameter.Type.BOOL, "also publish /clock with each batch's stamp"),
    Param("subscribers.raw", Parameter.Type.INTEGER,
          "matched subscribers of 'raw' needed before the first batch", range=(0, 64)),
)


class ReplayNode(Node):
    """Publishes ``raw`` batches; listens to ``acks`` and ``summary``."""

    def __init__(self, test: CrashTest, *, nodes: list[str], batch_size: int = 500,
                 window: int = 8, rate: float = 0.0, clock: bool = False,
                 namespace: str | None = None, raw_subscribers: int = 1,
                 chunks: Iterator | None = None) -> None:
        """``chunks``: the whole record as ``(t_s, accel1, accel2, gyro)`` chunks (default:
        ``test``'s arrays); a long record streams from its bag (``bag_reader.iter_record``)."""
        given = {"batch_size": int(batch_size), "window": int(window), "rate": float(rate),
                 "clock": bool(clock), "subscribers.raw": int(raw_subscribers)}
        # always a node of its own private run: no parameter services (common.private_run)
        super().__init__("replay", namespace=namespace, start_parameter_services=False,
                         parameter_overrides=[Parameter(n, value=v) for n, v in given.items()])
        for spec in PARAMETERS:
            try:
                self.declare_parameter(spec.name, spec.type, spec.descriptor())
            except (InvalidParameterTypeException, InvalidParameterValueException) as err:
                raise ValueError(f"replay: parameter '{spec.name}' ({spec.description}): "
                                 f"{' '.join(str(err).split())}") from None
        self.test = test
        self.names = raw_channel_names(test)
        self.n_samples = int(test.record_n_samples or test.n_samples)
        self._chunks = chunks if chunks is not None else iter(
            [(test.t_s, test.accel1_mps2, test.accel2_mps2, test.gyro_radps)])
        self._buf_t = np.empty(0)
        self._buf = np.empty((0, len(self.names)))
        self.batch_size = self.get_parameter("batch_size").value
        self.window = self.get_parameter("window").value
        self.raw_subscribers = self.get_parameter("subscribers.raw").value
        self.rate = self.get_parameter("rate").value
        self.n_batches = -(-self.n_samples // self.batch_size)
        self.next_seq = 0
        self.expected_nodes = list(nodes)
        self.ready_nodes: set[str] = set()
        self.acked: dict[str, int] = {}
        self.last_progress = time.monotonic()
        self.summary: Summary | None = None
        self.pub = self.create_publisher(SampleBatch, "raw", LOSSLESS, **quiet_publisher())
        self.create_subscription(Ack, "acks", lambda raw: self._on_ack(cdr.decode("Ack", raw)),
                                 LOSSLESS, raw=True, **quiet_subscription())
        self.create_subscription(Summary, "summary", self._on_summary, LOSSLESS,
                                 **quiet_subscription())
        self.clock_pub = None
        if self.get_parameter("clock").value:
            from rosgraph_msgs.msg import Clock

            self._clock_type = Clock
            self.clock_pub = self.create_publisher(Clock, "/clock", 10)
        self._t_start: float | None = None
        #: per batch seq (monotonic s): when it was published, when the next one was due
        #: (rate > 0), when the recorder acknowledged it: the batch latencies of the report
        self.published_at: dict[int, float] = {}
        self.next_due_at: dict[int, float] = {}
        self.recorded_at: dict[int, float] = {}

    def _on_ack(self, msg) -> None:
        if msg.seq == READY:
            self.ready_nodes.add(msg.node)
        else:
            self.acked[msg.node] = int(msg.seq)
            self.last_progress = time.monotonic()
            if msg.node == "recorder":
                self.recorded_at[int(msg.seq)] = self.last_progress

    def _on_summary(self, msg: Summary) -> None:
        self.summary = msg

    @property
    def all_ready(self) -> bool:
        return (set(self.expected_nodes) <= self.ready_nodes
                and self.pub.get_subscription_count() >= self.raw_subscribers)

    @property
    def finished_sending(self) -> bool:
        return self.next_seq >= self.n_batches

    def recorded(self) -> int:
        """Batches that have passed the whole pipeline (acknowledged by the recorder)."""
        return self.acked.get("recorder", -1) + 1

    def slowest(self) -> str:
        return min(self.expected_nodes, key=lambda n: self.acked.get(n, -1))

    def try_publish(self) -> bool:
        """Publish the next batch if flow control and pacing allow; True if one was sent."""
        if self.finished_sending or self.next_seq - self.recorded() >= self.window:
            return False
        i0 = self.next_seq * self.batch_size
        i1 = min(i0 + self.batch_size, self.n_samples)
        t, rows = self._peek(i1 - i0)
        if self.rate > 0.0:
            if self._t_start is None:
                self._t_start = time.monotonic()
            if time.monotonic() - self._t_start < t[0] / self.rate:
                return False
            # the next batch is due at the stamp after this batch's last sample; the final
            # batch has no next one (its latency still counts in the percentiles)
            if self.next_seq < self.n_batches - 1:
                t_next = t[-1] + 1.0 / self.test.sample_rate_hz
                self.next_due_at[self.next_seq] = self._t_start + t_next / self.rate
        stamp = self.test.start_stamp_ns + int(round(t[0] * 1e9))
        sec, nanosec = divmod(stamp, 1_000_000_000)
        self.pub.publish(cdr.encode(
            "SampleBatch", header=(sec, nanosec, "base_link"), seq=self.next_seq,
            first_index=i0, sample_rate_hz=self.test.sample_rate_hz, channels=self.names,
            t_s=t, data=rows, final=self.next_seq == self.n_batches - 1))
        self.published_at[self.next_seq] = time.monotonic()
        self._buf_t, self._buf = self._buf_t[t.size:], self._buf[t.size:]
        if self.clock_pub is not None:
            clock = self._clock_type()
            clock.clock.sec, clock.clock.nanosec = sec, nanosec
            self.clock_pub.publish(clock)
        self.next_seq += 1
        return True

    def next_due_in(self) -> float | None:
        """Paced (``rate`` > 0): seconds until the next batch may be published (<= 0: now);
        None when unpaced, not started or every batch is sent."""
        if self.rate <= 0.0 or self._t_start is None or self.finished_sending:
            return None
        t, _ = self._peek(min(self.batch_size, self.n_samples - self.next_seq * self.batch_size))
        return self._t_start + t[0] / self.rate - time.monotonic()

    def latency_timings(self) -> dict[str, float | int]:
        """Batch latency (published -> its last result recorded), p50 / p99 in ms, and the
        batches that finished after the next one was due (paced runs only; every batch but
        the final one, which has no next)."""
        seqs = [k for k in self.published_at if k in self.recorded_at]
        if not seqs:
            return {}
        lat = np.array([self.recorded_at[k] - self.published_at[k] for k in seqs])
        out: dict[str, float | int] = {
            "batch_latency_ms_p50": float(np.percentile(lat, 50) * 1e3),
            "batch_latency_ms_p99": float(np.percentile(lat, 99) * 1e3)}
        if self.next_due_at:
            out["late_batches"] = sum(1 for k in seqs if k in self.next_due_at
                                      and self.recorded_at[k] > self.next_due_at[k])
        return out

    def _peek(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """The next ``n`` samples (times, rows), pulling chunks from the source as needed."""
        while self._buf_t.size < n:
            try:
                t, a1, a2, g = next(self._chunks)
            except StopIteration:
                raise CrashInputError(self.test.source, f"the bag changed while it was "
                                      f"replayed: it ended {n - self._buf_t.size} samples "
                                      "early") from None
            self._buf_t = np.concatenate([self._buf_t, t])
            self._buf = np.concatenate([self._buf, _columns(self.names, a1, a2, g)])
        return self._buf_t[:n], self._buf[:n]

    def progress(self, write: Callable[[str], None]) -> None:
        done = min(self.recorded(), self.n_batches)
        write(f"replay: {100 * done / self.n_batches:5.1f} % "
              f"({min(done * self.batch_size, self.n_samples)}/{self.n_samples} "
              "samples through the pipeline)")
