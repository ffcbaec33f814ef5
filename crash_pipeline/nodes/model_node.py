"""Kelvin model node: runs the identified 1D Kelvin model in lock-step with the replay.

For each kinematics batch it advances ``core.models.KelvinStepper`` over the same sample times
(from contact) and publishes the model's acceleration, velocity and crush; the stepper gives
bit for bit what ``Kelvin1D.simulate`` gives on the whole time base. Parameters: ``kelvin.*``
(``io/model_params.py``), ``contact_time_s``, ``impact_speed_mps``.
"""

from __future__ import annotations

import json
import math
import sys

from crash_pipeline_msgs.msg import Kinematics, ModelState

from crash_pipeline.core.models import Kelvin1D, KelvinStepper
from crash_pipeline.nodes.common import PipelineNode, SequenceChecker, run_node
from crash_pipeline.nodes.parameters import CONTACT_TIME, IMPACT_SPEED, KELVIN

#: the identified model and the instant it starts from: all required
PARAMETERS = (*KELVIN, CONTACT_TIME, IMPACT_SPEED)


class KelvinModelNode(PipelineNode):
    NAME = "kelvin_model"
    PARAMETERS = PARAMETERS

    def __init__(self) -> None:
        super().__init__()
        self.k = self.value("kelvin.k_n_per_m")
        self.c = self.value("kelvin.c_ns_per_m")
        self.m = self.value("kelvin.mass_kg")
        self.contact_s = self.value("contact_time_s")
        self.v0 = self.value("impact_speed_mps")
        self.stepper = KelvinStepper(Kelvin1D(self.k, self.c, self.m), self.v0)
        self.seq = SequenceChecker("kinematics")
        self.pub = self.output(ModelState, "model")
        self.subscribe_batches(Kinematics, "kinematics", self.on_batch)

    def on_batch(self, msg) -> None:
        if (gap := self.seq.check(msg.seq)) is not None:
            self.fail(gap)
            return
        t = msg.t_s
        x, v, f, con = self.stepper.advance(t - self.contact_s)
        summary = ""
        if msg.final:
            s = self.stepper
            summary = json.dumps({
                "params": {"k_n_per_m": self.k, "c_ns_per_m": self.c},
                "max_crush_m": s.max_crush_m, "t_max_crush_s": s.t_max_crush_s,
                "rebound_speed_mps": (max(0.0, -s.separation_velocity_mps)
                                      if math.isfinite(s.separation_velocity_mps) else None)})
        self.publish_batch(self.pub, header=msg.header, seq=msg.seq,
                           first_index=msg.first_index, model="kelvin", final=msg.final,
                           in_contact=bool(con[-1]) if con.size else False, t_s=t,
                           accel_mps2=-f / self.m, velocity_mps=v, crush_m=x,
                           summary_json=summary, last=msg.final)


#: what ``main`` runs in a process of its own, and ``replay --composed`` builds in its own
NODE_CLASS = KelvinModelNode


def main() -> int:
    return run_node(NODE_CLASS)


if __name__ == "__main__":
    sys.exit(main())
