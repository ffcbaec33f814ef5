"""The batched MCAP writer writes the bytes rosbags' own per-message writes write."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from crash_pipeline.io.mcap_batch_writer import write_fixed_size

STORE = get_typestore(Stores.ROS2_KILTED)


def _bag(path: Path, streams, batched: bool, compress: bool, plugin=StoragePlugin.MCAP
         ) -> bytes:
    path.parent.mkdir()
    writer = Writer(path, version=9, storage_plugin=plugin)
    if compress:
        writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
    with writer:
        for topic, stamps, rows in streams:
            conn = writer.add_connection(topic, "std_msgs/msg/String", typestore=STORE)
            if batched:
                write_fixed_size(writer, conn, stamps, rows)
            else:
                for stamp, row in zip(stamps.tolist(), rows, strict=True):
                    writer.write(conn, stamp, row.tobytes())
    files = sorted(p for p in path.iterdir() if p.suffix in (".mcap", ".db3"))
    return b"".join(p.read_bytes() for p in files) + (path / "metadata.yaml").read_bytes()


def _stream(topic: str, n: int, size: int, seed: int, t0: int = 10**18):
    rng = np.random.default_rng(seed)
    stamps = t0 + np.cumsum(rng.integers(1, 200_000, n))
    return topic, stamps, rng.integers(0, 256, (n, size), dtype=np.uint8)


@pytest.mark.parametrize("compress", [False, True])
@pytest.mark.parametrize("streams", [
    # one small chunk; many chunks (a 1 MiB limit crossed several times); an exact multiple
    # of the record size near the limit; two topics, the second starting in an open chunk
    [("/a", 5, 24, 1)],
    [("/a", 40_000, 96, 2)],
    [("/a", 2**20 // 64 + 3, 64 - 31, 3)],
    [("/a", 20_000, 352, 4), ("/b", 20_000, 344, 5)],
    [("/a", 0, 16, 6), ("/b", 3, 16, 7)],
])
def test_bytes_equal_rosbags_single_writes(tmp_path: Path, streams, compress) -> None:
    made = [_stream(*s) for s in streams]
    one = _bag(tmp_path / "single" / "bag", made, batched=False, compress=compress)
    batch = _bag(tmp_path / "batched" / "bag", made, batched=True, compress=compress)
    assert batch == one


def test_sqlite3_takes_the_plain_path(tmp_path: Path) -> None:
    made = [_stream("/a", 50, 40, 8)]
    one = _bag(tmp_path / "single" / "bag", made, batched=False, compress=False,
               plugin=StoragePlugin.SQLITE3)
    batch = _bag(tmp_path / "batched" / "bag", made, batched=True, compress=False,
                 plugin=StoragePlugin.SQLITE3)
    assert len(one) > 50 * 40
    assert batch == one


def test_rows_must_match_the_stamps(tmp_path: Path) -> None:
    writer = Writer(tmp_path / "bag", version=9)
    with writer:
        conn = writer.add_connection("/a", "std_msgs/msg/String", typestore=STORE)
        with pytest.raises(ValueError, match="one row per stamp"):
            write_fixed_size(writer, conn, np.arange(3), np.zeros((2, 8), np.uint8))
