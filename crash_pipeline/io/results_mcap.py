"""``results.mcap``: the pipeline's topics as a rosbag2 (MCAP storage + metadata.yaml).

The output folder itself is the rosbag2 bag: ``DIR/metadata.yaml`` and ``DIR/results.mcap``;
``report.json`` and the plots sit beside them. Message definitions are embedded (rosbags writes
them into the MCAP schemas), so rosbags, the mcap tools and Foxglove decode the project's own
``crash_pipeline_msgs`` without having them built. The recorder writes the serialized CDR bytes
it received, unchanged.

The file is written under a temporary name and only renamed to ``results.mcap`` (with
``metadata.yaml`` written last) by :meth:`ResultsWriter.close`; :meth:`abort` removes it, so a
run that fails leaves no complete-looking result.

Writing happens on a thread of the writer's own: compressing a chunk takes milliseconds, and the
recorder's callbacks (which acknowledge the batches the replay's flow control waits for) return
meanwhile. The messages wait in order, at most ``queue_bytes`` of them (then ``write`` waits).
"""

from __future__ import annotations

import shutil
import tempfile
import threading
from collections import deque
from pathlib import Path

import yaml

RESULTS_NAME = "results.mcap"
PACKAGE = "crash_pipeline_msgs"


def msg_definitions_dir() -> Path:
    """The installed ``.msg`` files of crash_pipeline_msgs (ament index), else the repo's."""
    try:
        from ament_index_python.packages import get_package_share_directory

        share = Path(get_package_share_directory(PACKAGE)) / "msg"
        if share.is_dir():
            return share
    except Exception:  # noqa: BLE001 - not installed: fall back to the source tree
        pass
    return Path(__file__).resolve().parents[2] / "msg_defs" / "msg"


#: the standard types crash_pipeline_msgs use, as std_msgs and builtin_interfaces define them:
#: registered into an empty typestore, because rosbags' full ROS 2 store imports every
#: distribution's types (~0.14 s of the recorder node's start-up). The embedded schemas are the
#: same (test/io/test_results_mcap.py compares them with the full store's).
STANDARD_DEPENDENCIES = {
    "builtin_interfaces/msg/Time": "int32 sec\nuint32 nanosec\n",
    "std_msgs/msg/Header": "builtin_interfaces/Time stamp\nstring frame_id\n",
}


def project_typestore():
    """A rosbags typestore knowing crash_pipeline_msgs and the standard types they use."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.EMPTY)
    types = {}
    for name, text in STANDARD_DEPENDENCIES.items():
        types.update(get_types_from_msg(text, name))
    for path in sorted(msg_definitions_dir().glob("*.msg")):
        types.update(get_types_from_msg(path.read_text(), f"{PACKAGE}/msg/{path.stem}"))
    store.register(types)
    return store


#: messages queued for the writer's thread at most (bytes; one larger message is let through)
QUEUE_BYTES = 64 * 2**20


class ResultsWriter:
    """Write CDR messages of known types into ``DIR/results.mcap`` (rosbag2, zstd chunks)."""

    def __init__(self, out_dir: Path, *, custom: dict[str, str] | None = None,
                 queue_bytes: int = QUEUE_BYTES) -> None:
        from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer

        self.out_dir = Path(out_dir)
        self.out_dir.mkdir(parents=True, exist_ok=True)
        self._store = project_typestore()
        self._tmp_parent = Path(tempfile.mkdtemp(prefix=".results-", dir=self.out_dir))
        self._bag = self._tmp_parent / "bag"
        self._writer = Writer(self._bag, version=9, storage_plugin=StoragePlugin.MCAP)
        self._writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        for key, value in (custom or {}).items():
            self._writer.set_custom_data(key, value)
        self._writer.open()
        self._connections: dict[str, object] = {}
        self.counts: dict[str, int] = {}
        self._queue_limit = int(queue_bytes)
        self._queue: deque = deque()  # (connection, stamp_ns, bytes); None: stop
        self._queued_bytes = 0
        self._cond = threading.Condition()
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._drain, name="results-writer", daemon=True)
        self._thread.start()

    def add_topic(self, topic: str, msgtype: str) -> None:
        self._connections[topic] = self._writer.add_connection(topic, msgtype,
                                                               typestore=self._store)
        self.counts[topic] = 0

    def write(self, topic: str, stamp_ns: int, cdr: bytes) -> None:
        """Queue one message (``cdr`` is kept as it is until written: pass ``bytes``)."""
        item = (self._connections[topic], int(stamp_ns), cdr)
        with self._cond:
            while self._queued_bytes and self._queued_bytes + len(cdr) > self._queue_limit \
                    and self._error is None:
                self._cond.wait()
            self._raise_if_failed()
            self._queue.append(item)
            self._queued_bytes += len(cdr)
            self._cond.notify_all()
        self.counts[topic] += 1

    def _drain(self) -> None:
        while True:
            with self._cond:
                while not self._queue:
                    self._cond.wait()
                item = self._queue.popleft()
            if item is None:
                return
            try:
                self._writer.write(*item)
            except Exception as err:  # noqa: BLE001 - raised again by write / close
                with self._cond:
                    self._error = err
                    self._queue.clear()
                    self._cond.notify_all()
                return
            with self._cond:
                self._queued_bytes -= len(item[2])
                self._cond.notify_all()

    def _raise_if_failed(self) -> None:
        if self._error is not None:
            raise OSError(f"writing {RESULTS_NAME} failed: {self._error}") from self._error

    def _stop_thread(self) -> None:
        with self._cond:
            if self._error is None:
                self._queue.append(None)
                self._cond.notify_all()
        self._thread.join()

    def close(self) -> Path:
        """Finish the file and move it into place as ``DIR/results.mcap`` + ``metadata.yaml``."""
        self._stop_thread()
        self._raise_if_failed()
        self._writer.close()
        storage = next(self._bag.glob("*.mcap"))
        meta = yaml.safe_load((self._bag / "metadata.yaml").read_text())
        info = meta["rosbag2_bagfile_information"]
        info["relative_file_paths"] = [RESULTS_NAME]
        for entry in info.get("files", []):
            entry["path"] = RESULTS_NAME
        target = self.out_dir / RESULTS_NAME
        storage.replace(target)
        tmp_meta = self._tmp_parent / "metadata.yaml"
        tmp_meta.write_text(yaml.safe_dump(meta, sort_keys=False))
        tmp_meta.replace(self.out_dir / "metadata.yaml")
        shutil.rmtree(self._tmp_parent, ignore_errors=True)
        return target

    def abort(self) -> None:
        """Drop everything written so far."""
        with self._cond:  # what is not written yet goes with the file
            self._queued_bytes -= sum(len(item[2]) for item in self._queue if item is not None)
            self._queue.clear()
        self._stop_thread()
        try:
            self._writer.close()
        except Exception:  # noqa: BLE001 - the file is being thrown away anyway
            pass
        shutil.rmtree(self._tmp_parent, ignore_errors=True)


def read_results(out_dir: Path) -> dict[str, list[object]]:
    """Decode every message of ``DIR/results.mcap`` by topic (for tests and scripts)."""
    from rosbags.highlevel import AnyReader

    out: dict[str, list[object]] = {}
    with AnyReader([Path(out_dir)], default_typestore=project_typestore()) as reader:
        for conn, _, raw in reader.messages():
            out.setdefault(conn.topic, []).append(reader.deserialize(raw, conn.msgtype))
    return out


def canonical_payloads(out_dir: Path) -> dict[str, list[bytes]]:
    """Every message by topic as canonical CDR bytes (to compare two runs byte for byte).

    The recorded bytes are the publisher's serialization, whose alignment padding Fast DDS
    leaves uninitialised (it differs run to run while every field is equal), so the content is
    compared after a round trip through rosbags, which writes zero padding.
    """
    from rosbags.highlevel import AnyReader

    out: dict[str, list[bytes]] = {}
    store = project_typestore()
    with AnyReader([Path(out_dir)], default_typestore=store) as reader:
        for conn, _, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            out.setdefault(conn.topic, []).append(
                bytes(store.serialize_cdr(msg, conn.msgtype)))
    return out
