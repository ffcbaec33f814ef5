"""The MCAP block reader against the mcap library's own reader, on chunk layouts that overlap
in time (a chunk per channel, a shared chunk flushed at the end, messages written late)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from crash_pipeline.io.mcap_blocks import iter_blocks

TOPICS = ("/a", "/b")
T0_NS = 1_700_000_000_000_000_000


def _payload(topic: str, i: int) -> bytes:
    # same size per topic (rows); the content says which message it is
    return topic.encode() + i.to_bytes(8, "little") * 3


def _write(path: Path, order: list[tuple[str, int, int]], chunk_size: int) -> None:
    with path.open("wb") as f:
        w = Writer(f, chunk_size=chunk_size, compression=CompressionType.ZSTD)
        w.start()
        schema = w.register_schema("test_msgs/msg/Blob", "ros2msg", b"uint8[] data")
        ids = {t: w.register_channel(t, "cdr", schema) for t in TOPICS}
        for topic, i, log_ns in order:
            w.add_message(ids[topic], log_ns, _payload(topic, i), log_ns)
        w.finish()


def _reference(path: Path, log_range=None) -> dict[str, list[bytes]]:
    out: dict[str, list[tuple[int, int, bytes]]] = {t: [] for t in TOPICS}
    with path.open("rb") as f:
        for n, (_, channel, message) in enumerate(
                make_reader(f).iter_messages(log_time_order=True)):
            if log_range is None or log_range[0] <= message.log_time < log_range[1]:
                out[channel.topic].append((message.log_time, n, message.data))
    return {t: [d for _, _, d in sorted(v)] for t, v in out.items()}


def _blocks(path: Path, log_range=None) -> dict[str, list[bytes]]:
    out: dict[str, list[bytes]] = {t: [] for t in TOPICS}
    events = iter_blocks(path, set(TOPICS), log_range)
    assert events is not None  # the block path, not the fallback
    for kind, topic, value in events:
        if kind == "rows":
            out[topic] += [bytes(r) for r in value]
        elif kind == "message":
            out[topic].append(value)
    return out


def _layout(kind: str, n: int, rng: np.random.Generator) -> list[tuple[str, int, int]]:
    period = 100_000
    a = [("/a", i, T0_NS + i * period) for i in range(n)]
    b = [("/b", i, T0_NS + i * period + period // 2) for i in range(n)]
    if kind == "interleaved":
        return [m for pair in zip(a, b, strict=True) for m in pair]
    if kind == "topic_after_topic":  # one channel's chunks, then the other's: they overlap
        return a + b
    if kind == "tail_first":  # the record's last messages written first (a shared chunk)
        return a[-50:] + b[-50:] + a[:-50] + b[:-50]
    # a few messages written late, out of their time order
    order = [m for pair in zip(a, b, strict=True) for m in pair]
    late = sorted(rng.choice(len(order), size=40, replace=False))
    moved = [order[i] for i in late]
    rest = [m for i, m in enumerate(order) if i not in set(late)]
    return rest[:len(rest) // 2] + moved + rest[len(rest) // 2:]


@pytest.mark.parametrize("kind", ["interleaved", "topic_after_topic", "tail_first", "late"])
@pytest.mark.parametrize("chunk_size", [2_000, 50_000])
def test_blocks_equal_the_mcap_reader_in_log_time_order(tmp_path, kind, chunk_size):
    path = tmp_path / "t.mcap"
    _write(path, _layout(kind, 1500, np.random.default_rng(7)), chunk_size)
    want = _reference(path)
    assert all(len(v) == 1500 for v in want.values())
    assert _blocks(path) == want


def test_blocks_of_a_log_time_range(tmp_path):
    path = tmp_path / "t.mcap"
    _write(path, _layout("tail_first", 1500, np.random.default_rng(3)), 3_000)
    log_range = (T0_NS + 20_000_000, T0_NS + 120_000_000)
    want = _reference(path, log_range)
    assert 0 < len(want["/a"]) < 1500
    assert _blocks(path, log_range) == want
