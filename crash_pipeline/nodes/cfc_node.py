"""CFC filter node: raw batches in, CFC-filtered batches out (ISO 6487, streaming form).

Subscribes ``raw`` (SampleBatch), publishes ``filtered`` (SampleBatch) with the channels
``cfc<class>/<name>`` for every configured class. Batch k out is computed from batch k in; the
filter's look-ahead (``core.streaming.CFCBank.latency_samples``) means early output batches are
short or empty and the final one carries the rest.
"""

from __future__ import annotations

import sys

import numpy as np
from crash_pipeline_msgs.msg import SampleBatch
from rclpy.parameter import Parameter

# CFCBank imports the filter (scipy.signal: seconds on a busy machine) when it is made, at the
# first batch; imported with the node, that happens while the replay still analyses the bag
from crash_pipeline.core.cfc import StreamingCFC  # noqa: F401
from crash_pipeline.core.streaming import CFCBank
from crash_pipeline.nodes.common import Param, PipelineNode, SequenceChecker, run_node
from crash_pipeline.nodes.parameters import SAMPLE_RATE

#: the filter's parameters (the replay passes them from the analysis config and the bag)
PARAMETERS = (
    SAMPLE_RATE,
    Param("cfc_classes", Parameter.Type.INTEGER_ARRAY,
          "CFC classes (SAE J211) every channel is filtered with, e.g. [180, 60]", [180, 60]),
)


class CFCFilterNode(PipelineNode):
    NAME = "cfc_filter"
    PARAMETERS = PARAMETERS

    def __init__(self) -> None:
        super().__init__()
        self.classes = tuple(int(c) for c in self.value("cfc_classes"))
        self.rate_hz = self.value("sample_rate_hz")
        # the bank for the batches' channels is made at the first batch; one made now does the
        # filters' design and checks (tens of ms, cached) before the first batch is waited for
        CFCBank(self.rate_hz, self.classes, 1)
        self.bank: CFCBank | None = None
        self.channels: list[str] = []
        self.t_pending = np.empty(0)
        self.next_index = 0
        self.seq = SequenceChecker("raw")
        self.pub = self.output(SampleBatch, "filtered")
        self.subscribe_batches(SampleBatch, "raw", self.on_batch)

    def on_batch(self, msg) -> None:
        if (gap := self.seq.check(msg.seq)) is not None:
            self.fail(gap)
            return
        names = msg.channels
        data = msg.data.reshape(-1, len(names)).T  # (channels, n)
        if self.bank is None:
            self.channels = names
            # the replay's batches have one size (the last may be shorter): small ones get a
            # filter hop of one batch, so that each batch out carries samples (paced runs)
            self.bank = CFCBank(self.rate_hz, self.classes, len(names),
                                block_samples=data.shape[1] if not msg.final else None)
        self.t_pending = np.concatenate([self.t_pending, msg.t_s])
        out = self.bank.push(data)
        if msg.final:
            tail = self.bank.flush()
            out = {c: np.concatenate([out[c], tail[c]], axis=1) for c in self.classes}
        n = out[self.classes[0]].shape[1]
        rows = np.vstack([out[c] for c in self.classes])  # (classes x channels, n)
        self.publish_batch(
            self.pub, header=msg.header, seq=msg.seq, first_index=self.next_index,
            sample_rate_hz=self.rate_hz, final=msg.final, last=msg.final,
            channels=[f"cfc{c}/{name}" for c in self.classes for name in self.channels],
            t_s=self.t_pending[:n], data=rows.T)  # row-major: sample by sample
        self.t_pending = self.t_pending[n:]
        self.next_index += n


#: what ``main`` runs in a process of its own, and ``replay --composed`` builds in its own
NODE_CLASS = CFCFilterNode


def main() -> int:
    return run_node(NODE_CLASS)


if __name__ == "__main__":
    sys.exit(main())
