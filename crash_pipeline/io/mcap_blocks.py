"""Indexed MCAP files read as blocks of same-size messages (the reader's fast path).

A recorder writes a crash test as long runs of equal-size ``sensor_msgs/Imu`` records, so a
decompressed MCAP chunk is, run by run, a regular 2-D array of records. Cutting the payloads
out with numpy instead of yielding messages one by one saves ~1 µs of Python per message (a
60 s record has 1.2 million). Message order per topic is log-time order, as a reader that
merges the chunks by time gives it (chunks of one channel may overlap in time: a writer that
keeps a chunk per channel flushes a shared one at the end); a message is released once no
later chunk can hold an earlier one (the next chunk's start time is a watermark), so memory
stays at a few chunks.

MCAP format: https://mcap.dev/spec (Chunk opcode 0x06, Message opcode 0x05).
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Iterator
from pathlib import Path

import numpy as np

_CHUNK, _MESSAGE = 0x06, 0x05
_MESSAGE_DATA_OFFSET = 9 + 2 + 4 + 8 + 8  # opcode, length, channel, sequence, log/publish time
_MAX_RUN = 4096  # records compared at once when looking for a run


def iter_blocks(path: Path, topics: set[str], log_range_ns: tuple[int, int] | None = None
                ) -> Iterator[tuple[str, str, object]] | None:
    """Events of ``topics`` in ``path``, or None if the file is not a case for this path.

    Events: ``("connection", topic, msgtype)`` first, then per topic in log-time order
    ``("rows", topic, (n, size) uint8 CDR payloads)`` or ``("message", topic, bytes)`` (for
    a topic whose message size changes). ``log_range_ns`` = (start, stop) keeps messages with
    start <= log time < stop and skips the chunks outside. None (use a general reader) for
    files without a chunk index, with an unknown compression or with non-ROS 2 channels.
    """
    from mcap.reader import make_reader

    with path.open("rb") as stream:
        summary = make_reader(stream).get_summary()
    if summary is None or not summary.chunk_indexes:
        return None
    if any(c.compression not in ("", "zstd", "lz4") for c in summary.chunk_indexes):
        return None
    wanted = {cid: ch.topic for cid, ch in summary.channels.items() if ch.topic in topics}
    names = {}
    for cid in wanted:
        ch = summary.channels[cid]
        schema = summary.schemas.get(ch.schema_id)
        if schema is None or schema.encoding != "ros2msg" or ch.message_encoding != "cdr":
            return None
        names[cid] = schema.name
    chunks = sorted(summary.chunk_indexes, key=lambda c: (c.message_start_time,
                                                          c.chunk_start_offset))
    if log_range_ns is not None:
        start, stop = log_range_ns
        chunks = [c for c in chunks if c.message_end_time >= start and c.message_start_time < stop]
    return _events(path, chunks, wanted, names, log_range_ns)


def _events(path: Path, chunks, wanted: dict[int, str], names: dict[int, str],
            log_range_ns) -> Iterator[tuple[str, str, object]]:
    for cid, topic in wanted.items():
        yield "connection", topic, names[cid]
    pending: dict[int, list[tuple[np.ndarray, np.ndarray]]] = {cid: [] for cid in wanted}
    with path.open("rb") as stream:
        for i, chunk in enumerate(chunks):
            if any(cid in wanted for cid in chunk.message_index_offsets):
                stream.seek(chunk.chunk_start_offset)
                records = _decompress(stream.read(chunk.chunk_length), chunk)
                for cid, log_times, rows in _runs(records, wanted, log_range_ns):
                    _insert(pending[cid], (log_times, rows))
            watermark = chunks[i + 1].message_start_time if i + 1 < len(chunks) else None
            for cid in wanted:
                yield from _release(wanted[cid], pending[cid], watermark)


def _decompress(record: bytes, index) -> bytes:
    """The records of one Chunk record, checked against its CRC (0 = not computed)."""
    if len(record) < 41 or record[0] != _CHUNK:
        raise ValueError(f"no chunk at offset {index.chunk_start_offset}")
    crc = struct.unpack_from("<I", record, 33)[0]
    (n,) = struct.unpack_from("<I", record, 37)
    pos = 41 + n
    (size,) = struct.unpack_from("<Q", record, pos)
    data = record[pos + 8: pos + 8 + size]
    if index.compression == "zstd":
        import zstandard

        data = zstandard.ZstdDecompressor().decompress(data,
                                                       max_output_size=index.uncompressed_size)
    elif index.compression == "lz4":
        import lz4.frame

        data = lz4.frame.decompress(data)
    if crc and zlib.crc32(data) != crc:
        raise ValueError(f"chunk at offset {index.chunk_start_offset}: CRC mismatch")
    return data


def _runs(buf: bytes, wanted: dict[int, str], log_range_ns
          ) -> Iterator[tuple[int, np.ndarray, np.ndarray]]:
    """(channel, log times, payload rows) for each run of equal-size message records."""
    arr = np.frombuffer(buf, dtype=np.uint8)
    pos, end = 0, len(buf)
    while pos < end:
        if pos + 9 > end:
            raise ValueError("truncated record in chunk")
        (length,) = struct.unpack_from("<Q", buf, pos + 1)
        stride = 9 + length
        if pos + stride > end:
            raise ValueError("truncated record in chunk")
        if buf[pos] != _MESSAGE or stride < _MESSAGE_DATA_OFFSET:
            pos += stride
            continue
        n = min((end - pos) // stride, _MAX_RUN)
        block = arr[pos: pos + n * stride].reshape(n, stride)
        regular = (block[:, 0] == _MESSAGE) & np.all(block[:, 1:9] == block[0, 1:9], axis=1)
        if not regular.all():
            n = int(np.argmin(regular))  # row 0 is regular, so n >= 1
            block = block[:n]
        channels = block[:, 9:11].copy().view("<u2")[:, 0]
        log_times = block[:, 15:23].copy().view("<u8")[:, 0].astype(np.int64)
        keep = np.ones(n, dtype=bool) if log_range_ns is None else \
            (log_times >= log_range_ns[0]) & (log_times < log_range_ns[1])
        for cid in np.unique(channels).tolist():
            if cid in wanted:
                sel = keep & (channels == cid)
                if sel.any():
                    yield cid, log_times[sel], block[sel, _MESSAGE_DATA_OFFSET:]
        pos += n * stride


def _insert(pieces: list[tuple[np.ndarray, np.ndarray]],
            piece: tuple[np.ndarray, np.ndarray]) -> None:
    """Add ``piece`` where its first log time belongs: the pieces of a topic stay ordered by
    their start even when a chunk that spans the record (a shared one flushed at the end)
    came first."""
    i = len(pieces)
    while i > 0 and pieces[i - 1][0][0] > piece[0][0]:
        i -= 1
    pieces.insert(i, piece)


def _in_order(pieces: list[tuple[np.ndarray, np.ndarray]]) -> bool:
    """The pieces' messages are in log-time order as they stand (and none is empty)."""
    last = None
    for log_times, _ in pieces:
        if not log_times.size or (last is not None and log_times[0] < last):
            return False
        if log_times.size > 1 and not np.all(log_times[1:] >= log_times[:-1]):
            return False
        last = log_times[-1]
    return True


def _release(topic: str, pieces: list[tuple[np.ndarray, np.ndarray]], watermark: int | None
             ) -> Iterator[tuple[str, str, object]]:
    """Messages of one topic logged before ``watermark`` (all if None), in log-time order."""
    if not pieces:
        return
    if _in_order(pieces):
        # a recorder's usual chunks: piece by piece, as views (no sort, no copy)
        for i, (log_times, rows) in enumerate(pieces):
            k = log_times.size if watermark is None else int(np.searchsorted(log_times,
                                                                               watermark))
            if k:
                yield "rows", topic, rows[:k]
            if k < log_times.size:
                # this piece goes on past the watermark, so every later one starts past it
                pieces[:] = [(log_times[k:], rows[k:])] + pieces[i + 1:]
                return
        pieces[:] = []
        return
    log_times = np.concatenate([p[0] for p in pieces])
    widths = {p[1].shape[1] for p in pieces}
    order = np.argsort(log_times, kind="stable")
    k = order.size if watermark is None else int(np.searchsorted(log_times[order], watermark))
    if len(widths) == 1:
        rows = np.concatenate([p[1] for p in pieces])
        if k:
            yield "rows", topic, rows[order[:k]]
        rest = order[k:]
        pieces[:] = [(log_times[rest], rows[rest])] if rest.size else []
        return
    # the topic's message size changes: one message at a time, still in order
    flat = [bytes(r) for p in pieces for r in p[1]]
    for j in order[:k].tolist():
        yield "message", topic, flat[j]
    rest = order[k:].tolist()
    pieces[:] = [(log_times[[j]], np.frombuffer(flat[j], dtype=np.uint8)[None, :]) for j in rest]
