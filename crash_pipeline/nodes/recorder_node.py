"""Recorder node: writes every pipeline topic, as received, into ``results.mcap`` (rosbag2).

Subscribes to the pipeline topics as raw CDR and stores the bytes unchanged (log time =
header.stamp); the file's own thread writes them (``ResultsWriter``), so compressing a chunk
does not hold up the acknowledgements the replay's flow control waits for. After the summary
arrives it closes the file (only then is it named ``results.mcap``) and exits; on any failure
the partial file is removed.
"""

from __future__ import annotations

import sys
from pathlib import Path

from crash_pipeline_msgs.msg import Kinematics, ModelState, Residuals, SampleBatch, Summary
from rclpy.parameter import Parameter
from rclpy.serialization import deserialize_message

from crash_pipeline.io.results_mcap import ResultsWriter
from crash_pipeline.nodes import cdr
from crash_pipeline.nodes.common import Param, PipelineNode, SequenceChecker, run_node
from crash_pipeline.nodes.parameters import TEST_ID

#: topic -> message class, in the order of the pipeline
TOPICS = {
    "filtered": SampleBatch,
    "kinematics": Kinematics,
    "model": ModelState,
    "residuals": Residuals,
    "summary": Summary,
}
BATCH_TOPICS = ("filtered", "kinematics", "model", "residuals")


def recorded_name(topic: str) -> str:
    """The name a topic gets in results.mcap: fixed, not the run's private namespace, so that
    two runs of one bag record the same file content."""
    return f"/crash_pipeline/{topic}"


def _msgtype(cls) -> str:
    return f"crash_pipeline_msgs/msg/{cls.__name__}"


PARAMETERS = (
    Param("output_dir", Parameter.Type.STRING,
          "folder results.mcap (+ metadata.yaml) is written to"),
    TEST_ID,
)


class RecorderNode(PipelineNode):
    NAME = "recorder"
    PARAMETERS = PARAMETERS

    def __init__(self) -> None:
        super().__init__()
        self.writer = ResultsWriter(Path(self.value("output_dir")),
                                    custom={"crash_pipeline.results": "node pipeline run of "
                                            + self.value("test_id")})
        self.checks = {t: SequenceChecker(t) for t in BATCH_TOPICS}
        self.have: dict[int, int] = {}
        # DDS orders messages per topic, not across topics: the summary may overtake the last
        # batches of other topics, so the file closes only when it has both.
        self.finals: set[str] = set()
        self.summary_seen = False
        for topic, cls in TOPICS.items():
            self.writer.add_topic(recorded_name(topic), _msgtype(cls))
            self.subscribe(cls, topic, lambda raw, t=topic, c=cls: self.on_raw(t, c, raw),
                           raw=True)

    def on_raw(self, topic: str, cls, raw: bytes) -> None:
        if topic == "summary":
            msg = deserialize_message(raw, cls)
            self.writer.write(recorded_name(topic), msg.header.stamp.sec * 1_000_000_000
                              + msg.header.stamp.nanosec, raw)
            self.summary_seen = True
            self._maybe_close()
            return
        msg = cdr.decode(cls.__name__, raw)  # views: no copy of the arrays
        sec, nanosec, _ = msg.header
        self.writer.write(recorded_name(topic), sec * 1_000_000_000 + nanosec, raw)
        if (gap := self.checks[topic].check(msg.seq)) is not None:
            self.fail(gap)
            return
        if msg.final:
            self.finals.add(topic)
            if self.finals == set(BATCH_TOPICS):
                self.begin_finish()  # the summary follows the diagnosis' end-of-run work
        self.have[msg.seq] = self.have.get(msg.seq, 0) + 1
        if self.have[msg.seq] == len(BATCH_TOPICS):
            del self.have[msg.seq]
            self.ack(msg.seq)  # flow control: batch seq has passed the whole pipeline
        self._maybe_close()

    def _last_seqs(self) -> str:
        return ", ".join(f"{t} {c.expected - 1}" for t, c in self.checks.items())

    def _maybe_close(self) -> None:
        if self.summary_seen and self.finals == set(BATCH_TOPICS) and not self.done:
            self.writer.close()
            self.get_logger().info("results.mcap closed")
            self.done = True

    def destroy_node(self) -> None:
        if not self.done:
            missing = sorted(set(BATCH_TOPICS) - self.finals) + ([] if self.summary_seen
                                                                 else ["summary"])
            self.get_logger().error(
                f"stopped before the end of the run, results.mcap removed; still waiting for: "
                f"{', '.join(missing) or 'nothing'} (last batch per topic: {self._last_seqs()})")
            self.writer.abort()
        super().destroy_node()


#: what ``main`` runs in a process of its own, and ``replay --composed`` builds in its own
NODE_CLASS = RecorderNode


def main() -> int:
    return run_node(NODE_CLASS)


if __name__ == "__main__":
    sys.exit(main())
