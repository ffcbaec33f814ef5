"""results.mcap's writer, whose own thread writes the queued messages: order, faults, abort."""

from __future__ import annotations

import numpy as np
import pytest

from crash_pipeline.io.results_mcap import RESULTS_NAME, ResultsWriter, read_results
from crash_pipeline.nodes import cdr

TOPIC, TYPE = "/crash_pipeline/residuals", "crash_pipeline_msgs/msg/Residuals"


def _message(seq: int) -> bytes:
    return cdr.encode("Residuals", header=(100 + seq, 0, ""), seq=seq,
                      t_s=np.arange(50.0) + seq, crush_m=np.full(50, 0.5 * seq))


@pytest.mark.parametrize("queue_bytes", [1, 2**26])
def test_every_message_is_written_in_order(tmp_path, queue_bytes):
    # queue_bytes=1: each write waits until the writer thread has taken the one before
    w = ResultsWriter(tmp_path, queue_bytes=queue_bytes)
    w.add_topic(TOPIC, TYPE)
    for seq in range(40):
        w.write(TOPIC, (100 + seq) * 10**9, _message(seq))
    assert w.close() == tmp_path / RESULTS_NAME
    got = read_results(tmp_path)[TOPIC]
    assert [m.seq for m in got] == list(range(40))
    assert np.array_equal(got[7].t_s, np.arange(50.0) + 7)
    assert np.array_equal(got[39].crush_m, np.full(50, 19.5))
    assert not list(tmp_path.glob(".results-*"))


def test_a_message_the_thread_cannot_write_fails_close_and_later_writes(tmp_path):
    w = ResultsWriter(tmp_path)
    w.add_topic(TOPIC, TYPE)
    w.write(TOPIC, -1, _message(0))  # a stamp before 1970: MCAP log times are unsigned
    with pytest.raises(OSError, match=RESULTS_NAME):
        w.close()  # waits for the thread, which failed on that message
    with pytest.raises(OSError, match=RESULTS_NAME):
        w.write(TOPIC, 1, _message(1))
    w.abort()
    assert not (tmp_path / RESULTS_NAME).exists()
    assert not list(tmp_path.glob(".results-*"))


def test_abort_drops_queued_messages_and_the_file(tmp_path):
    w = ResultsWriter(tmp_path)
    w.add_topic(TOPIC, TYPE)
    for seq in range(20):
        w.write(TOPIC, seq, _message(seq))
    w.abort()
    assert list(tmp_path.iterdir()) == []


def test_schemas_equal_those_of_rosbags_full_ros2_store():
    """The recorder's small typestore (crash_pipeline_msgs + Header + Time) embeds exactly the
    message definitions rosbags' full ROS 2 store would: text, MD5 and RIHS01 hash of every
    type."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    from crash_pipeline.io.results_mcap import PACKAGE, msg_definitions_dir, project_typestore

    small = project_typestore()
    full = get_typestore(Stores.ROS2_KILTED)
    names = []
    for path in sorted(msg_definitions_dir().glob("*.msg")):
        name = f"{PACKAGE}/msg/{path.stem}"
        full.register(get_types_from_msg(path.read_text(), name))
        names.append(name)
    assert len(names) >= 6
    for name in names + ["std_msgs/msg/Header", "builtin_interfaces/msg/Time"]:
        assert small.generate_msgdef(name) == full.generate_msgdef(name), name
        assert small.generate_msgdef(name, ros_version=2) == full.generate_msgdef(
            name, ros_version=2), name
        assert small.hash_rihs01(name) == full.hash_rihs01(name), name
