"""Kinematics node: filtered batches in, CG acceleration, velocity and dynamic crush out.

Per batch it forms the CG acceleration like ``analysis.cg_acceleration`` (mean of the
accelerometers, or accelerometer 1 corrected for its lever arm with the yaw rate, parameter
``cg_lever_arm_m``) and integrates from contact batch by batch
(``core.running_kinematics.RunningKinematics``, the per-sample loop's floats without the loop);
on the final batch it computes the summary (maximum crush and its time, rebound, ...) with the
same core function ``analyze`` uses, ``core.kinematics.integrate_kinematics``, on the streamed
acceleration, and sends it as JSON with that batch. The contact instant and the impact speed
are determined before the replay (like the model's parameters) and arrive as parameters.
"""

from __future__ import annotations

import json
import sys

import numpy as np
import scipy.integrate  # noqa: F401 - integrate_kinematics needs it on the final batch: now
import scipy.ndimage  # noqa: F401 - rather than while the last batch waits
from crash_pipeline_msgs.msg import Kinematics, SampleBatch
from rclpy.parameter import Parameter

from crash_pipeline.core.frames import lever_arm_acceleration, yaw_only
from crash_pipeline.core.kinematics import integrate_kinematics, kinematics_summary
from crash_pipeline.core.running_kinematics import RunningKinematics
from crash_pipeline.core.units import STANDARD_GRAVITY_MPS2 as G
from crash_pipeline.nodes.common import (
    Param,
    ParameterError,
    PipelineNode,
    SequenceChecker,
    in_analysis_window,
    run_node,
)
from crash_pipeline.nodes.parameters import (
    ANALYSIS_WINDOW,
    CONTACT_TIME,
    EVENT_WINDOW,
    IMPACT_SPEED,
    INTEGRATION_CFC,
    SAMPLE_RATE,
    TOTAL_VEHICLE_CFC,
)

#: where the contact is, how to form the CG acceleration, what the summary covers
PARAMETERS = (
    CONTACT_TIME, IMPACT_SPEED, SAMPLE_RATE, INTEGRATION_CFC, TOTAL_VEHICLE_CFC, EVENT_WINDOW,
    ANALYSIS_WINDOW,
    Param("cg_channels", Parameter.Type.STRING_ARRAY,
          "accelerometer channel(s) averaged into the CG acceleration (one, or two placed "
          "symmetrically about the CG)", ["accel1_x_mps2"]),
    Param("cg_lever_arm_m", Parameter.Type.DOUBLE_ARRAY,
          "position of the one accelerometer relative to the CG [x, y, z] in m (REP-103); "
          "[0, 0, 0]: no lever-arm correction", [0.0, 0.0, 0.0]),
)


class KinematicsNode(PipelineNode):
    NAME = "kinematics"
    PARAMETERS = PARAMETERS

    def __init__(self) -> None:
        super().__init__()
        self.contact_s = self.value("contact_time_s")
        self.v0 = self.value("impact_speed_mps")
        self.cfc_int = self.value("integration_cfc")
        self.cfc_cmp = self.value("total_vehicle_cfc")
        self.event_window_s = self.value("event_window_s")
        self.sources = list(self.value("cg_channels"))
        if not 1 <= len(self.sources) <= 2:
            raise ParameterError(f"parameter 'cg_channels' must name one or two channels, "
                                 f"got {self.sources}")
        self.rate_hz = self.value("sample_rate_hz")
        self.span_s = list(self.value("analysis_window_s"))
        r = [float(v) for v in self.value("cg_lever_arm_m")]
        if len(r) != 3:
            raise ParameterError(f"parameter 'cg_lever_arm_m' must be [x, y, z], got {r}")
        self.lever_m = r if any(r[:2]) else None
        self.running = RunningKinematics(self.v0, self.contact_s)
        self.seq = SequenceChecker("filtered")
        self.t_all: list[np.ndarray] = []
        self.a_all: list[np.ndarray] = []
        self.a60_all: list[np.ndarray] = []
        # with a lever arm, d(omega)/dt at a batch's last sample needs the next batch's first
        # sample, so each batch is held until the next one arrives
        self._held: tuple | None = None
        self._before: tuple[float, dict[int, float]] | None = None  # last sample sent: t, omega
        self.pub = self.output(Kinematics, "kinematics")
        self.subscribe_batches(SampleBatch, "filtered", self.on_batch)

    def _cg(self, data: np.ndarray, names: list[str], cfc: int) -> np.ndarray:
        # Mean of the accelerometers that stand at one place / symmetric about the CG, as
        # analysis.cg_acceleration does (which decides which channels: parameter cg_channels).
        cols = [data[:, names.index(f"cfc{cfc}/{src}")] for src in self.sources]
        return cols[0] if len(cols) == 1 else 0.5 * (cols[0] + cols[1])

    def _yaw(self, data: np.ndarray, names: list[str], cfc: int) -> np.ndarray:
        return data[:, names.index(f"cfc{cfc}/gyro_z_radps")]

    def _lever_corrected(self, a: np.ndarray, t: np.ndarray, w: np.ndarray, cfc: int,
                         after: tuple[float, dict[int, float]] | None) -> np.ndarray:
        """a_cg = a_s - (alpha x r + omega x (omega x r))_x, as core.cg.cg_acceleration.

        np.gradient over the batch with one neighbour on each side (where the record has one)
        gives each sample the very same difference formula as over the whole record.
        """
        tt, ww = t, w
        lo = hi = 0
        if self._before is not None:
            tt, ww, lo = np.concatenate([[self._before[0]], tt]), \
                np.concatenate([[self._before[1][cfc]], ww]), 1
        if after is not None:
            tt, ww, hi = np.concatenate([tt, [after[0]]]), np.concatenate([ww, [after[1][cfc]]]), 1
        w_dot = np.gradient(ww, tt)[lo:ww.size - hi]
        return a - lever_arm_acceleration(yaw_only(w), yaw_only(w_dot), self.lever_m)[:, 0]

    def on_batch(self, msg) -> None:
        if (gap := self.seq.check(msg.seq)) is not None:
            self.fail(gap)
            return
        names = msg.channels
        t = msg.t_s
        data = msg.data.reshape(t.size, len(names)) if t.size else np.empty((0, 0))
        if self.lever_m is None or not t.size:
            self.process(msg, t, data, names, None)
            return
        if self._held is not None:
            first = (float(t[0]), {c: float(self._yaw(data, names, c)[0])
                                   for c in (self.cfc_int, self.cfc_cmp)})
            self.process(*self._held, after=first)
        self._held = (msg, t, data, names)
        if msg.final:
            self.process(*self._held, after=None)

    def process(self, msg, t: np.ndarray, data: np.ndarray, names: list[str],
                after: tuple[float, dict[int, float]] | None) -> None:
        a = self._cg(data, names, self.cfc_int) if t.size else np.empty(0)
        a60 = self._cg(data, names, self.cfc_cmp) if t.size else np.empty(0)
        if self.lever_m is not None and t.size:
            w = {c: self._yaw(data, names, c) for c in (self.cfc_int, self.cfc_cmp)}
            a = self._lever_corrected(a, t, w[self.cfc_int], self.cfc_int, after)
            a60 = self._lever_corrected(a60, t, w[self.cfc_cmp], self.cfc_cmp, after)
            self._before = (float(t[-1]), {c: float(w[c][-1]) for c in w})
        vel, crush = self.running.push(t, a)
        keep = in_analysis_window(t, self.span_s, self.rate_hz)  # the summary's span only
        self.t_all.append(t[keep])
        self.a_all.append(a[keep])
        self.a60_all.append(a60[keep])
        out = {"header": msg.header, "seq": msg.seq, "first_index": msg.first_index,
               "final": msg.final, "t_s": t, "accel_mps2": a, "accel_cfc60_mps2": a60,
               "velocity_mps": vel, "crush_m": crush}
        yaw_name = f"cfc{self.cfc_int}/gyro_z_radps"
        if t.size and yaw_name in names:
            out["yaw_rate_radps"] = data[:, names.index(yaw_name)]
        if not msg.final:
            self.publish_batch(self.pub, **out)
            return

        def send_final(summary: dict) -> None:
            self.publish_batch(self.pub, summary_json=json.dumps(summary), last=True, **out)

        self.run_at_end(self.summary, send_final)

    def summary(self) -> dict:
        t = np.concatenate(self.t_all)
        a = np.concatenate(self.a_all)
        a60 = np.concatenate(self.a60_all)
        k = integrate_kinematics(t, a, self.v0, self.contact_s)
        t_rel = t - self.contact_s
        window = (t_rel >= 0) & (t_rel <= self.event_window_s)
        out = kinematics_summary(k, self.v0, self.contact_s)
        out["peak_decel_cfc60_g"] = float(-np.min(a60[window]) / G)
        out["peak_decel_cfc180_g"] = float(-np.min(a[window]) / G)
        return out


#: what ``main`` runs in a process of its own, and ``replay --composed`` builds in its own
NODE_CLASS = KinematicsNode


def main() -> int:
    return run_node(NODE_CLASS)


if __name__ == "__main__":
    sys.exit(main())
