"""Diagnosis node: model minus recording, batch by batch, and the run's summary at the end.

Pairs the kinematics and model batches of each ``seq``, publishes ``residuals`` (model - data:
acceleration against the CFC 60 CG signal, velocity and crush against the CFC 180
integration), and on the final batch scores the model over the event window with the same
core function as ``analyze`` (``core.metrics.compare``: RMSE and ISO/TS 18571) and publishes the
``summary`` (kinematics and model figures as JSON), with the model-vs-recording diagnosis of
missing physics (parameter ``diagnose``); the diagnosis figures' data go to a file
(parameter ``figure_data_path``) for the replay to draw. That end-of-run work runs on worker
threads, each started as soon as its inputs are complete: the diagnosis (seconds of model fits
on the raw channels) when the last raw batch is in, while the other stages still stream; the
scores when the last kinematics and model batches are in. The callbacks only store the batches.
"""

from __future__ import annotations

import json
import sys
import threading

import numpy as np
from crash_pipeline_msgs.msg import Kinematics, ModelState, Residuals, SampleBatch, Summary
from rclpy.parameter import Parameter

from crash_pipeline.core.metrics import compare
from crash_pipeline.nodes import cdr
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
    KELVIN,
    SAMPLE_RATE,
    TEST_ID,
    TOTAL_VEHICLE_CFC,
)

FIELDS = ("t_s", "accel", "velocity", "crush")
_POSITION = "position of accelerometer {} relative to the CG [x, y, z] in m (REP-103)"

#: what the residuals and scores need, and (``diagnose``) what the diagnosis of the whole
#: record needs: the model, the test's geometry; those have no defaults
PARAMETERS = (
    CONTACT_TIME, SAMPLE_RATE, EVENT_WINDOW, ANALYSIS_WINDOW, TEST_ID, INTEGRATION_CFC,
    TOTAL_VEHICLE_CFC,
    Param("diagnose", Parameter.Type.BOOL,
          "also diagnose the missing physics of the raw record (subscribes raw)", True),
    *KELVIN, IMPACT_SPEED,
    Param("impact_angle_deg", Parameter.Type.DOUBLE,
          "impact angle, 0 = frontal [deg] (needed with diagnose)", range=(-180.0, 180.0)),
    Param("sensor1_position_m", Parameter.Type.DOUBLE_ARRAY, _POSITION.format(1)),
    Param("sensor2_position_m", Parameter.Type.DOUBLE_ARRAY, _POSITION.format(2)),
    Param("vehicle_geometry", Parameter.Type.DOUBLE_ARRAY,
          "[yaw_inertia_kgm2, vehicle_length_m, vehicle_width_m, cg_to_front_m] for the planar "
          "diagnosis of an oblique test; 0 = not given (estimated from the mass)",
          [0.0, 0.0, 0.0, 0.0]),
    Param("figure_data_path", Parameter.Type.STRING,
          "file (.npz) that receives the diagnosis figures' data (report/figure_data.py), "
          "written before the summary is published; empty: none", ""),
)


#: what the diagnosis of the record imports (DiagnosisNode.diagnosis); the figures' data only
#: when they are asked for
DIAGNOSIS_STACK = ("crash_pipeline.workflow.diagnose",)
FIGURE_DATA_STACK = ("crash_pipeline.report.figure_data", "crash_pipeline.report.plots")


def _import_diagnosis_stack(figures: bool) -> None:
    import importlib

    for module in DIAGNOSIS_STACK + (FIGURE_DATA_STACK if figures else ()):
        importlib.import_module(module)


class DiagnosisNode(PipelineNode):
    NAME = "diagnosis"
    PARAMETERS = PARAMETERS

    @classmethod
    def prepare(cls) -> None:
        # while the replay still analyses the bag: then the node's start (the READY every
        # first batch waits for) no longer includes these imports
        _import_diagnosis_stack(figures=False)

    def __init__(self) -> None:
        super().__init__()
        self.contact_s = self.value("contact_time_s")
        self.rate_hz = self.value("sample_rate_hz")
        self.span_s = list(self.value("analysis_window_s"))
        self.event_window_s = self.value("event_window_s")
        self.test_id = self.value("test_id")
        self.diagnose = self.value("diagnose")
        self.comparison_cfc = self.value("total_vehicle_cfc")
        self.integration_cfc = self.value("integration_cfc")
        if self.diagnose:  # read now: a missing one stops the node before the run starts
            self.mass_kg = self.value("kelvin.mass_kg")
            self.k = self.value("kelvin.k_n_per_m")
            self.c = self.value("kelvin.c_ns_per_m")
            self.v0 = self.value("impact_speed_mps")
            self.impact_angle_deg = self.value("impact_angle_deg")
            self.sensor_positions_m = [self._position(n) for n in (1, 2)]
            geometry = [float(v) for v in self.value("vehicle_geometry")]
            if len(geometry) != 4 or any(v < 0.0 for v in geometry):
                raise ParameterError("parameter 'vehicle_geometry' must be 4 values >= 0, got "
                                     f"{geometry}")
            self.geometry = [v if v > 0.0 else None for v in geometry]
            self.figure_data_path = self.value("figure_data_path")
        self.raw_t: list[np.ndarray] = []
        self.raw_data: list[np.ndarray] = []
        self.raw_names: list[str] = []
        self.pending: dict[str, dict[int, object]] = {"kinematics": {}, "model": {}}
        self.checks = {name: SequenceChecker(name)
                       for name in [*self.pending, *(["raw"] if self.diagnose else [])]}
        self._diagnosis_started = threading.Event()
        self._diagnosis_thread: threading.Thread | None = None
        self._diagnosis_result: list = []  # [report section] or [exception]
        self.next_seq = 0
        self.data = {f: [] for f in FIELDS}
        self.model = {f: [] for f in FIELDS[1:]}
        self.res_pub = self.output(Residuals, "residuals")
        self.sum_pub = self.output(Summary, "summary")
        if self.diagnose:
            self.subscribe_batches(SampleBatch, "raw", self.on_raw)
            # the diagnosis stack loads before the node is ready (in a node process already in
            # prepare): after the last batch it would lengthen the summary, and on a thread
            # while the batches stream it held the interpreter lock against them
            _import_diagnosis_stack(bool(self.figure_data_path))
        self.subscribe_batches(Kinematics, "kinematics", lambda m: self.on_msg("kinematics", m))
        self.subscribe_batches(ModelState, "model", lambda m: self.on_msg("model", m))

    def _position(self, n: int) -> tuple[float, float, float]:
        name = f"sensor{n}_position_m"
        r = tuple(float(v) for v in self.value(name))
        if len(r) != 3:
            raise ParameterError(f"parameter '{name}' must be [x, y, z], got {list(r)}")
        return r

    def on_msg(self, topic: str, msg) -> None:
        if (gap := self.checks[topic].check(msg.seq)) is not None:
            self.fail(gap)
            return
        self.pending[topic][msg.seq] = msg
        while all(self.next_seq in p for p in self.pending.values()):
            k = self.pending["kinematics"].pop(self.next_seq)
            m = self.pending["model"].pop(self.next_seq)
            self.step(k, m)
            self.next_seq += 1

    def on_raw(self, msg) -> None:
        """Raw batches are only stored; the last one starts the diagnosis of the record."""
        if (gap := self.checks["raw"].check(msg.seq)) is not None:
            self.fail(gap)
            return
        self.keep_raw(msg)
        if msg.final:
            self._diagnosis_thread = threading.Thread(
                target=self._diagnose_in_background, name="diagnosis-of-record", daemon=True)
            self._diagnosis_thread.start()
            self._diagnosis_started.set()

    def _diagnose_in_background(self) -> None:
        try:
            self._diagnosis_result.append(self.diagnosis())
        except Exception as err:  # noqa: BLE001 - raised again where the summary needs it
            self._diagnosis_result.append(err)

    def _diagnosis_section(self) -> dict:
        # DDS orders messages per topic only: the last raw batch may come after the last
        # kinematics batch (the finish timeout applies while this waits)
        self._diagnosis_started.wait()
        self._diagnosis_thread.join()
        (result,) = self._diagnosis_result
        if isinstance(result, Exception):
            raise result
        return result

    def keep_raw(self, raw) -> None:
        # The diagnosis fits the analysed span (the whole record unless it is long), so it
        # keeps those raw channels (see diagnosis()).
        self.raw_names = list(raw.channels)
        t = raw.t_s
        keep = in_analysis_window(t, self.span_s, self.rate_hz)
        self.raw_t.append(t[keep])  # copies: the received bytes are not kept
        self.raw_data.append(raw.data.reshape(-1, len(self.raw_names))[keep])

    def step(self, k, m) -> None:
        t = k.t_s
        if not np.array_equal(t, m.t_s):
            self.fail(f"batch {k.seq}: kinematics and model time bases differ")
            return
        data = {"accel": k.accel_cfc60_mps2, "velocity": k.velocity_mps, "crush": k.crush_m}
        model = {"accel": m.accel_mps2, "velocity": m.velocity_mps, "crush": m.crush_m}
        self.publish_batch(self.res_pub, header=k.header, seq=k.seq, first_index=k.first_index,
                           final=k.final, t_s=t, accel_mps2=model["accel"] - data["accel"],
                           velocity_mps=model["velocity"] - data["velocity"],
                           crush_m=model["crush"] - data["crush"])
        t_rel = t - self.contact_s
        window = (t_rel >= 0.0) & (t_rel <= self.event_window_s)
        self.data["t_s"].append(t[window])
        for f in FIELDS[1:]:
            self.data[f].append(data[f][window])
            self.model[f].append(model[f][window])
        if k.final:
            kin, mod, header = json.loads(k.summary_json), json.loads(m.summary_json), k.header
            # the diagnosis refits the model: seconds of work, done off the callback
            self.run_at_end(lambda: self.report(kin, mod),
                            lambda report: self.send_summary(report, header))

    def send_summary(self, report: dict, header: cdr.Header) -> None:
        msg = Summary(test_id=self.test_id, report_json=json.dumps(report, sort_keys=True))
        msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id = header
        self.sum_pub.publish(msg)
        self.get_logger().info("summary published")
        self.done = True

    def report(self, kin_summary: dict, model_summary: dict) -> dict:
        """The run's summary: the scores over the event window (+ the diagnosis)."""
        d = {f: np.concatenate(v) for f, v in self.data.items()}
        mo = {f: np.concatenate(v) for f, v in self.model.items()}
        c = compare(self.rate_hz, model_accel_mps2=mo["accel"], data_accel_mps2=d["accel"],
                    model_vel_mps=mo["velocity"], data_vel_mps=d["velocity"],
                    model_disp_m=mo["crush"], data_disp_m=d["crush"])
        model_summary.update({"rmse": c.rmse(), "iso18571": c.iso18571,
                              "iso18571_scores": c.iso()})
        report = {"test_id": self.test_id, "kinematics": kin_summary,
                  "models": {"kelvin": model_summary}}
        if self.diagnose:
            report["diagnosis"] = self._diagnosis_section()
        return report

    def diagnosis(self) -> dict:
        """The model-vs-recording diagnosis of the record received, as analyze does.

        Its inputs are rebuilt from the raw channels by the analysis' own functions
        (``workflow.diagnose.diagnose_record``, what analyze runs), so they equal analyze's to
        the bit.
        """
        from pathlib import Path

        from crash_pipeline.core.record import CrashTest
        from crash_pipeline.io.params import CrashParams
        from crash_pipeline.report.output import report_json_text
        from crash_pipeline.workflow.config import AnalysisConfig
        from crash_pipeline.workflow.diagnose import diagnose_record, diagnosis_report

        t = np.concatenate(self.raw_t)
        data = np.concatenate(self.raw_data)
        col = {name: data[:, j] for j, name in enumerate(self.raw_names)}

        def triple(prefix: str):
            if not any(n.startswith(prefix) for n in col):
                return None
            unit = "radps" if prefix == "gyro_" else "mps2"
            return np.column_stack([col.get(f"{prefix}{a}_{unit}", np.full(t.size, np.nan))
                                    for a in "xyz"])

        axes = tuple(a for a in "xyz" if f"accel1_{a}_mps2" in col)
        gyro_axes = tuple(a for a in "xyz" if f"gyro_{a}_radps" in col)
        params = CrashParams(test_id=self.test_id, vehicle_mass_kg=self.mass_kg,
                             impact_speed_mps=self.v0, impact_angle_deg=self.impact_angle_deg,
                             accel_axes=axes, gyro_axes=gyro_axes,
                             sensor1_position_m=self.sensor_positions_m[0],
                             sensor2_position_m=self.sensor_positions_m[1],
                             yaw_inertia_kgm2=self.geometry[0], vehicle_length_m=self.geometry[1],
                             vehicle_width_m=self.geometry[2], cg_to_front_m=self.geometry[3])
        gyro = triple("gyro_")
        test = CrashTest(source=Path(self.test_id), params=params, sample_rate_hz=self.rate_hz,
                         t_s=t, start_stamp_ns=0, accel1_mps2=triple("accel1_"),
                         accel2_mps2=triple("accel2_"),
                         gyro_radps=gyro if gyro is not None else np.full((t.size, 3), np.nan))
        cfg = AnalysisConfig(integration_cfc=self.integration_cfc,
                             total_vehicle_cfc=self.comparison_cfc,
                             event_window_s=self.event_window_s)
        d = diagnose_record(test, cfg, self.contact_s, self.v0, self.k, self.c)
        if self.figure_data_path:
            # the replay draws the figures from these instead of diagnosing a second time
            from crash_pipeline.report.figure_data import write_figure_data
            from crash_pipeline.report.plots import diagnosis_figure_data

            write_figure_data(Path(self.figure_data_path), *diagnosis_figure_data(d))
        # through the report's own cleaning: no NaN, no wall times
        return json.loads(report_json_text({"d": diagnosis_report(d)}))["d"]


#: what ``main`` runs in a process of its own, and ``replay --composed`` builds in its own
NODE_CLASS = DiagnosisNode


def main() -> int:
    return run_node(NODE_CLASS)


if __name__ == "__main__":
    sys.exit(main())
