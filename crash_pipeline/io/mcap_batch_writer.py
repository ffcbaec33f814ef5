"""Many same-size messages into a rosbags MCAP writer at once: the bytes ``Writer.write`` would
write, one message at a time, built as one numpy block per chunk.

rosbags' MCAP storage writes each message as a Message record (opcode 0x05, length, channel
id, sequence 0, log time, publish time, data) into the open chunk, notes (time, offset) for
the chunk's message index, and closes the chunk when it has grown past 1 MiB. A crash test is
tens of thousands of IMU messages of one size, where that per-message Python work is most of
the time of writing a bag. :func:`write_fixed_size` does the same work per chunk and leaves
the writer in the state the single writes would have left it; anything it does not cover
(sqlite3, per-message compression, another rosbags) goes through ``Writer.write``. The tests
compare the files byte for byte with rosbags' own.
"""

from __future__ import annotations

import numpy as np

#: the chunk size after which rosbags' MCAP writer closes a chunk (storage_mcap.McapWriter)
_CHUNK_LIMIT = 2**20
#: opcode, record length, channel id, sequence, log time, publish time
_HEAD = np.dtype([("op", "u1"), ("length", "<u8"), ("channel", "<u2"), ("sequence", "<u4"),
                  ("log_time", "<u8"), ("publish_time", "<u8")])


def _mcap_storage(writer):
    """The writer's MCAP storage if this module can write into it, else None."""
    try:
        from rosbags.rosbag2.enums import CompressionMode
        from rosbags.rosbag2.storage_mcap import McapWriter
    except ImportError:         # another rosbags layout: the plain path
        return None
    storage = getattr(writer, "storage", None)
    if type(storage) is not McapWriter:
        return None
    if getattr(writer, "compression_mode", None) == CompressionMode.MESSAGE:
        return None
    return storage


def write_fixed_size(writer, connection, stamps_ns: np.ndarray, rows: np.ndarray) -> None:
    """Write ``rows[i]`` (an ``(n, size)`` uint8 array of serialised messages) at
    ``stamps_ns[i]`` to ``connection`` of the open rosbags ``writer``, as ``n`` calls of
    ``writer.write`` would."""
    stamps = np.asarray(stamps_ns, dtype=np.int64)
    rows = np.ascontiguousarray(rows, dtype=np.uint8)
    if rows.ndim != 2 or rows.shape[0] != stamps.size:
        raise ValueError("rows must be (n, size) uint8 with one row per stamp")
    storage = _mcap_storage(writer)
    if storage is None or connection not in writer.connections:
        for stamp, row in zip(stamps.tolist(), rows, strict=True):
            writer.write(connection, stamp, row.tobytes())
        return
    n, size = rows.shape
    if n == 0:
        return
    head = np.zeros(n, dtype=_HEAD)
    head["op"] = 0x05
    head["length"] = _HEAD.itemsize - 9 + size
    head["channel"] = connection.id
    head["log_time"] = stamps
    head["publish_time"] = stamps
    record = np.hstack([head.view(np.uint8).reshape(n, _HEAD.itemsize), rows])
    rec_size = record.shape[1]
    cid = connection.id
    i = 0
    while i < n:
        chunk = storage.chunk
        start = chunk.bio.tell()
        # the single writes close the chunk after the first message that takes it past 1 MiB
        k = min(n - i, max(1, (_CHUNK_LIMIT - start) // rec_size + 1))
        part = stamps[i:i + k]
        lo, hi = int(part.min()), int(part.max())
        chunk.message_start_time = min(lo, chunk.message_start_time)
        chunk.message_end_time = max(hi, chunk.message_end_time)
        offsets = start + rec_size * np.arange(k, dtype=np.int64)
        chunk.msgs[cid].extend(zip(part.tolist(), offsets.tolist(), strict=True))
        chunk.bio.write(record[i:i + k].tobytes())
        storage.message_start_time = min(lo, storage.message_start_time)
        storage.message_end_time = max(hi, storage.message_end_time)
        storage.channel_stats[cid] += k
        if chunk.bio.tell() > _CHUNK_LIMIT:
            storage.close_chunk()
        i += k
    writer.counts[cid] += n
    writer.min_timestamp = min(int(stamps.min()), writer.min_timestamp)
    writer.max_timestamp = max(int(stamps.max()), writer.max_timestamp)
