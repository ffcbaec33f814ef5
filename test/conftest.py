"""Helpers shared by the test packages."""

from __future__ import annotations

import shutil
from collections.abc import Callable
from pathlib import Path

import pytest


def copy_bag(src: Path, dst: Path, *, log_time_shift_ns: int = 0,
             every: Callable[[int, int], list[tuple[str, str]]] | None = None) -> Path:
    """Copy a rosbag2 (and its parameters file) message by message through rosbags.

    ``log_time_shift_ns`` moves every log time; ``every(i, log_time)`` may return extra
    ``(topic, text)`` std_msgs/String messages to write after message ``i``.
    """
    from rosbags.rosbag2 import Reader, StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_KILTED)
    string = store.types["std_msgs/msg/String"]
    extra: dict[str, object] = {}
    with Reader(src) as r, Writer(dst, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        conns = {c.id: w.add_connection(c.topic, c.msgtype, typestore=store)
                 for c in r.connections}
        for i, (c, t, raw) in enumerate(r.messages()):
            w.write(conns[c.id], t + log_time_shift_ns, raw)
            for topic, text in (every(i, t) if every else []):
                if topic not in extra:
                    extra[topic] = w.add_connection(topic, "std_msgs/msg/String",
                                                    typestore=store)
                w.write(extra[topic], t + log_time_shift_ns,
                        store.serialize_cdr(string(data=text), "std_msgs/msg/String"))
    shutil.copy(src.with_name(src.name + ".params.yaml"), dst.with_name(dst.name + ".params.yaml"))
    return dst


@pytest.fixture
def bag_copier() -> Callable[..., Path]:
    return copy_bag
