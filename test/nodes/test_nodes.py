"""Each pipeline node alone, as a real process on real topics, checked against the core."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from crash_pipeline_msgs.msg import Ack, Kinematics, ModelState, Residuals, SampleBatch, Summary

from crash_pipeline import read_test
from crash_pipeline.core.cfc import cfc_filter
from crash_pipeline.core.kinematics import integrate_kinematics
from crash_pipeline.core.metrics import compare
from crash_pipeline.core.models import Kelvin1D
from crash_pipeline.nodes.common import READY, from_array, to_array
from crash_pipeline.nodes.qos import LOSSLESS
from crash_pipeline.nodes.replay_node import raw_channels
from crash_pipeline.workflow.analysis import kinematics_summary

ROOT = Path(__file__).resolve().parents[2]
BATCH = 700
K, C, M = 3.0e5, 5000.0, 873.0


@pytest.fixture(scope="module")
def pole():
    return read_test(ROOT / "bags" / "pole_35kmh")


def _listen(h, msg_type, topic):
    got = []
    h.node.create_subscription(msg_type, topic, got.append, LOSSLESS)
    return got


def _wait_ready(h, pubs, name):
    acks = []
    h.node.create_subscription(Ack, "acks", acks.append, LOSSLESS)
    h.spin_until(lambda: any(a.node == name and a.seq == READY for a in acks)
                 and all(p.get_subscription_count() > 0 for p in pubs), what=f"{name} ready")
    return acks


def _describe(h, node: str, names: list[str], *, attempts: int = 5, wait_s: float = 1.0):
    """The node's ParameterDescriptors, over its ROS parameter service.

    ``service_is_ready`` only says the request can reach the server: until the server has also
    matched the client's reply reader, Fast DDS drops the reply (seen once in CI: no answer in
    5 s, where one takes ~10 ms). So a request without an answer is sent again.
    """
    from rcl_interfaces.srv import DescribeParameters

    client = h.node.create_client(DescribeParameters, f"{h.ns}/{node}/describe_parameters")
    h.spin_until(client.service_is_ready, what="parameter service")
    for _ in range(attempts):
        future = client.call_async(DescribeParameters.Request(names=names))
        try:
            h.spin_until(future.done, timeout_s=wait_s, what="describe_parameters answer")
        except AssertionError:
            client.remove_pending_request(future)
            continue
        return future.result().descriptors
    raise AssertionError(f"no describe_parameters answer from {node} in {attempts} requests")


def _batches(n: int):
    for seq, i0 in enumerate(range(0, n, BATCH)):
        yield seq, i0, min(i0 + BATCH, n), i0 + BATCH >= n


def test_cfc_node_matches_whole_record_filter(harness, pole):
    h = harness
    names, samples = raw_channels(pole)
    h.start("crash_pipeline.nodes.cfc_node", {"sample_rate_hz": pole.sample_rate_hz,
                                              "cfc_classes": [180, 60]})
    out = _listen(h, SampleBatch, "filtered")
    pub = h.node.create_publisher(SampleBatch, "raw", LOSSLESS)
    _wait_ready(h, [pub], "cfc_filter")
    n_sent = 0
    for seq, i0, i1, final in _batches(pole.n_samples):
        pub.publish(SampleBatch(seq=seq, first_index=i0, channels=names,
                                t_s=to_array(pole.t_s[i0:i1]),
                                data=to_array(samples[i0:i1].reshape(-1)), final=final,
                                sample_rate_hz=pole.sample_rate_hz))
        n_sent += 1
    h.spin_until(lambda: len(out) == n_sent and out[-1].final, what="filtered batches")
    assert [m.seq for m in out] == list(range(n_sent))
    chans = list(out[0].channels)
    data = np.concatenate([from_array(m.data).reshape(-1, len(chans)) for m in out])
    t = np.concatenate([from_array(m.t_s) for m in out])
    assert data.shape[0] == pole.n_samples
    np.testing.assert_array_equal(t, pole.t_s)
    for cfc in (180, 60):
        for j, name in enumerate(names):
            ref = cfc_filter(samples[:, j], pole.sample_rate_hz, cfc)
            got = data[:, chans.index(f"cfc{cfc}/{name}")]
            assert np.max(np.abs(got - ref)) <= 1e-12 * np.max(np.abs(samples[:, j]))
    assert h.procs[0].wait(timeout=20) == 0


def test_kinematics_node_matches_core(harness, pole):
    h = harness
    contact, v0 = 0.02, 9.833
    a1 = cfc_filter(pole.accel("x", 1), pole.sample_rate_hz, 180)
    a2 = cfc_filter(pole.accel("x", 2), pole.sample_rate_hz, 180)
    b1 = cfc_filter(pole.accel("x", 1), pole.sample_rate_hz, 60)
    b2 = cfc_filter(pole.accel("x", 2), pole.sample_rate_hz, 60)
    names = ["cfc180/accel1_x_mps2", "cfc180/accel2_x_mps2", "cfc60/accel1_x_mps2",
             "cfc60/accel2_x_mps2"]
    cols = np.column_stack([a1, a2, b1, b2])
    h.start("crash_pipeline.nodes.kinematics_node", {
        "contact_time_s": contact, "impact_speed_mps": v0, "sample_rate_hz": pole.sample_rate_hz,
        "cg_channels": ["accel1_x_mps2", "accel2_x_mps2"]})
    out = _listen(h, Kinematics, "kinematics")
    pub = h.node.create_publisher(SampleBatch, "filtered", LOSSLESS)
    _wait_ready(h, [pub], "kinematics")
    sent = 0
    for seq, i0, i1, final in _batches(pole.n_samples):
        pub.publish(SampleBatch(seq=seq, first_index=i0, channels=names,
                                t_s=to_array(pole.t_s[i0:i1]),
                                data=to_array(cols[i0:i1].reshape(-1)), final=final))
        sent += 1
    h.spin_until(lambda: len(out) == sent, what="kinematics batches")
    k = integrate_kinematics(pole.t_s, 0.5 * (a1 + a2), v0, contact)
    vel = np.concatenate([from_array(m.velocity_mps) for m in out])
    crush = np.concatenate([from_array(m.crush_m) for m in out])
    np.testing.assert_allclose(vel, k.velocity_mps, rtol=0, atol=1e-12 * v0)
    np.testing.assert_allclose(crush, k.crush_m, rtol=0, atol=1e-12)
    summary = json.loads(out[-1].summary_json)
    expected = kinematics_summary(k, v0, contact)
    for key, value in expected.items():
        assert summary[key] == pytest.approx(value, rel=1e-12, abs=1e-15), key


def test_model_node_steps_exactly_like_simulate(harness, pole):
    h = harness
    contact, v0 = 0.02, 9.833
    h.start("crash_pipeline.nodes.model_node", {
        "contact_time_s": contact, "impact_speed_mps": v0,
        "kelvin": {"k_n_per_m": K, "c_ns_per_m": C, "mass_kg": M}})
    out = _listen(h, ModelState, "model")
    pub = h.node.create_publisher(Kinematics, "kinematics", LOSSLESS)
    _wait_ready(h, [pub], "kelvin_model")
    sent = 0
    for seq, i0, i1, final in _batches(pole.n_samples):
        pub.publish(Kinematics(seq=seq, first_index=i0, t_s=to_array(pole.t_s[i0:i1]),
                               final=final))
        sent += 1
    h.spin_until(lambda: len(out) == sent, what="model batches")
    ref = Kelvin1D(K, C, M).simulate(pole.t_s - contact, v0)
    np.testing.assert_array_equal(np.concatenate([from_array(m.crush_m) for m in out]),
                                  ref.crush_m)
    np.testing.assert_array_equal(np.concatenate([from_array(m.accel_mps2) for m in out]),
                                  ref.accel_mps2)
    s = json.loads(out[-1].summary_json)
    assert s["max_crush_m"] == ref.max_crush_m and s["t_max_crush_s"] == ref.t_max_crush_s


def test_diagnosis_node_residuals_and_scores(harness, pole):
    h = harness
    contact, v0, rate = 0.02, 9.833, pole.sample_rate_hz
    t = pole.t_s
    a60 = cfc_filter(pole.accel("x", 1), rate, 60)
    k = integrate_kinematics(t, cfc_filter(pole.accel("x", 1), rate, 180), v0, contact)
    model = Kelvin1D(K, C, M).simulate(t - contact, v0)
    h.start("crash_pipeline.nodes.diagnosis_node", {"contact_time_s": contact,
                                                    "sample_rate_hz": rate, "diagnose": False,
                                                    "subscribers": {"summary": 1}})
    res = _listen(h, Residuals, "residuals")
    summ = _listen(h, Summary, "summary")
    kp = h.node.create_publisher(Kinematics, "kinematics", LOSSLESS)
    mp = h.node.create_publisher(ModelState, "model", LOSSLESS)
    _wait_ready(h, [kp, mp], "diagnosis")
    sent = 0
    for seq, i0, i1, final in _batches(t.size):
        km = Kinematics(seq=seq, first_index=i0, t_s=to_array(t[i0:i1]),
                        accel_cfc60_mps2=to_array(a60[i0:i1]),
                        velocity_mps=to_array(k.velocity_mps[i0:i1]),
                        crush_m=to_array(k.crush_m[i0:i1]), final=final,
                        summary_json=json.dumps({"max_crush_m": 0.5}) if final else "")
        mm = ModelState(seq=seq, first_index=i0, t_s=to_array(t[i0:i1]),
                        accel_mps2=to_array(model.accel_mps2[i0:i1]),
                        velocity_mps=to_array(model.velocity_mps[i0:i1]),
                        crush_m=to_array(model.crush_m[i0:i1]), final=final,
                        summary_json=json.dumps({"params": {}}) if final else "")
        # model first for odd batches: the node pairs by seq, not by arrival
        for p, m in ((mp, mm), (kp, km)) if seq % 2 else ((kp, km), (mp, mm)):
            p.publish(m)
        sent += 1
    # topics are ordered each on its own: this side may take the summary before the last
    # residuals it has queued
    h.spin_until(lambda: len(summ) == 1 and len(res) >= sent, what="summary and residuals")
    assert len(res) == sent
    r_acc = np.concatenate([from_array(m.accel_mps2) for m in res])
    np.testing.assert_array_equal(r_acc, model.accel_mps2 - a60)
    w = (t - contact >= 0) & (t - contact <= 0.25)
    c = compare(rate, model_accel_mps2=model.accel_mps2[w], data_accel_mps2=a60[w],
                model_vel_mps=model.velocity_mps[w], data_vel_mps=k.velocity_mps[w],
                model_disp_m=model.crush_m[w], data_disp_m=k.crush_m[w])
    report = json.loads(summ[0].report_json)
    assert report["models"]["kelvin"]["rmse"] == c.rmse()
    assert report["models"]["kelvin"]["iso18571"] == c.iso18571
    assert report["kinematics"] == {"max_crush_m": 0.5}


def test_diagnosis_node_diagnoses_like_analyze(harness, pole):
    """With the raw record as well, the node's diagnosis equals diagnose_analysis exactly."""
    from crash_pipeline.report.output import report_json_text
    from crash_pipeline.workflow.analysis import analyze_signals
    from crash_pipeline.workflow.diagnose import diagnose_analysis, diagnosis_report
    from crash_pipeline.workflow.identify import fit_kelvin

    h = harness
    a = analyze_signals(pole)
    base = fit_kelvin(a, "output_error")
    k_, c_ = (base.identification.params[n] for n in ("k_n_per_m", "c_ns_per_m"))
    expected = json.loads(report_json_text(
        {"d": diagnosis_report(diagnose_analysis(a, baseline=base))}))["d"]
    kin = integrate_kinematics(pole.t_s, a.accel_x_cg_mps2, a.impact_speed_mps,
                               a.contact_time_s)
    p = pole.params
    h.start("crash_pipeline.nodes.diagnosis_node", {
        "contact_time_s": a.contact_time_s, "sample_rate_hz": pole.sample_rate_hz,
        "impact_speed_mps": a.impact_speed_mps, "subscribers": {"summary": 1},
        "impact_angle_deg": p.impact_angle_deg,
        "sensor1_position_m": [float(v) for v in p.sensor1_position_m],
        "sensor2_position_m": [float(v) for v in p.sensor2_position_m],
        "kelvin": {"k_n_per_m": k_, "c_ns_per_m": c_, "mass_kg": p.vehicle_mass_kg}})
    summ = _listen(h, Summary, "summary")
    _listen(h, Residuals, "residuals")
    rp = h.node.create_publisher(SampleBatch, "raw", LOSSLESS)
    kp = h.node.create_publisher(Kinematics, "kinematics", LOSSLESS)
    mp = h.node.create_publisher(ModelState, "model", LOSSLESS)
    acks = _wait_ready(h, [rp, kp, mp], "diagnosis")
    # once before the run, so the timed request below does not wait on service discovery
    assert _describe(h, "diagnosis", ["diagnose"])[0].read_only
    names, samples = raw_channels(pole)
    summary = kinematics_summary(kin, a.impact_speed_mps, a.contact_time_s)
    from crash_pipeline.workflow.analysis import cg_acceleration

    a60 = cg_acceleration(pole, 60)[0]
    model = Kelvin1D(k_, c_, M).simulate(pole.t_s - a.contact_time_s, a.impact_speed_mps)
    for seq, i0, i1, final in _batches(pole.n_samples):
        t = to_array(pole.t_s[i0:i1])
        rp.publish(SampleBatch(seq=seq, channels=names, t_s=t, final=final,
                               data=to_array(samples[i0:i1].reshape(-1))))
        kp.publish(Kinematics(seq=seq, t_s=t, accel_cfc60_mps2=to_array(a60[i0:i1]),
                              velocity_mps=to_array(kin.velocity_mps[i0:i1]),
                              crush_m=to_array(kin.crush_m[i0:i1]), final=final,
                              summary_json=json.dumps(summary) if final else ""))
        mp.publish(ModelState(seq=seq, t_s=t, accel_mps2=to_array(model.accel_mps2[i0:i1]),
                              velocity_mps=to_array(model.velocity_mps[i0:i1]),
                              crush_m=to_array(model.crush_m[i0:i1]), final=final,
                              summary_json=json.dumps({}) if final else ""))
    # The diagnosis (a model refit: seconds) runs off the subscription callback: once the last
    # batch is acknowledged the node's executor still serves requests before the summary.
    last = (pole.n_samples - 1) // BATCH
    h.spin_until(lambda: any(x.node == "diagnosis" and x.seq == last for x in acks),
                 what="last batch acknowledged")
    assert not summ
    # one request, answered within 1 s (~10 ms is usual; the diagnosis takes about 1 s)
    assert _describe(h, "diagnosis", ["diagnose"], attempts=1, wait_s=1.0)[0].read_only
    assert not summ, "the end-of-run work blocked the node's executor"
    h.spin_until(lambda: len(summ) == 1, timeout_s=180, what="summary")
    got = json.loads(summ[0].report_json)["diagnosis"]
    assert got == expected
    # the pole's built-in physics (the order is the diagnosis' own ranking, checked above)
    assert set(got["selected"]) == {"stiffness_hardening", "hysteresis"}


def test_recorder_writes_what_it_receives(harness, tmp_path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    from crash_pipeline.io.results_mcap import read_results

    h = harness
    out_dir = tmp_path / "rec"
    h.start("crash_pipeline.nodes.recorder_node", {"output_dir": str(out_dir)})
    pubs = {name: h.node.create_publisher(cls, name, LOSSLESS) for name, cls in (
        ("filtered", SampleBatch), ("kinematics", Kinematics), ("model", ModelState),
        ("residuals", Residuals), ("summary", Summary))}
    acks = _wait_ready(h, list(pubs.values()), "recorder")
    for seq in range(3):
        for name, cls in (("filtered", SampleBatch), ("kinematics", Kinematics),
                          ("model", ModelState), ("residuals", Residuals)):
            msg = cls(seq=seq, first_index=10 * seq, t_s=to_array(np.arange(3) + seq),
                      final=seq == 2)
            msg.header.stamp.sec = 100 + seq
            pubs[name].publish(msg)
    h.spin_until(lambda: any(a.node == "recorder" and a.seq == 2 for a in acks), what="acks")
    pubs["summary"].publish(Summary(test_id="x", report_json="{}"))
    assert h.procs[0].wait(timeout=20) == 0
    got = read_results(out_dir)
    assert [m.seq for m in got["/crash_pipeline/kinematics"]] == [0, 1, 2]
    assert list(got["/crash_pipeline/model"][2].t_s) == [2.0, 3.0, 4.0]
    assert got["/crash_pipeline/summary"][0].test_id == "x"
    with (out_dir / "results.mcap").open("rb") as f:  # the mcap tools decode it too
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        topics = {ch.topic for _, ch, _, _ in reader.iter_decoded_messages()}
    assert "/crash_pipeline/residuals" in topics
    assert not list(out_dir.glob(".results-*"))


def test_gap_in_sequence_fails_loudly(harness, pole):
    h = harness
    proc = h.start("crash_pipeline.nodes.cfc_node", {"sample_rate_hz": pole.sample_rate_hz})
    pub = h.node.create_publisher(SampleBatch, "raw", LOSSLESS)
    _listen(h, SampleBatch, "filtered")
    _wait_ready(h, [pub], "cfc_filter")
    names, samples = raw_channels(pole)
    for seq in (0, 2):
        pub.publish(SampleBatch(seq=seq, channels=names, t_s=to_array(pole.t_s[:10]),
                                data=to_array(samples[:10].reshape(-1))))
    assert proc.wait(timeout=20) == 3
    assert "sequence gap on raw: expected batch 1, got 2" in proc.stdout.read()


def test_node_without_peers_times_out_clearly(harness):
    proc = harness.start("crash_pipeline.nodes.model_node", {
        "contact_time_s": 0.0, "impact_speed_mps": 1.0, "discovery_timeout_s": 2.0,
        "kelvin": {"k_n_per_m": K, "c_ns_per_m": C, "mass_kg": M}})
    assert proc.wait(timeout=30) == 3
    text = proc.stdout.read()
    assert "no publisher on" in text and "kinematics" in text and "Traceback" not in text


MODEL_PARAMS = {"contact_time_s": 0.02, "impact_speed_mps": 9.833,
                "kelvin": {"k_n_per_m": K, "c_ns_per_m": C, "mass_kg": M}}


@pytest.mark.parametrize("change, expected", [
    # a required physical parameter without a value: no silent default
    ({"kelvin": {"k_n_per_m": K, "c_ns_per_m": C}},
     "missing required parameter 'kelvin.mass_kg' (vehicle mass of the model [kg])"),
    # a typo is refused, not ignored
    ({"impact_sped_mps": 9.833}, "unknown parameter(s) impact_sped_mps"),
    # the descriptor's range
    ({"impact_speed_mps": -3.0}, "parameter 'impact_speed_mps' (impact speed v0 [m/s])"),
    # typed: a mass given as a string
    ({"kelvin": {"k_n_per_m": K, "c_ns_per_m": C, "mass_kg": "heavy"}},
     "parameter 'kelvin.mass_kg'"),
])
def test_bad_parameter_is_one_line_naming_it(harness, change, expected):
    params = {k: v for k, v in MODEL_PARAMS.items() if k not in change or k == "kelvin"}
    params.update(change)
    proc = harness.start("crash_pipeline.nodes.model_node", params)
    assert proc.wait(timeout=30) == 3
    text = proc.stdout.read()
    fatal = [ln for ln in text.splitlines() if ln.startswith("kelvin_model: error: ")]
    assert len(fatal) == 1 and expected in fatal[0], text
    assert "Traceback" not in text


def test_parameters_are_typed_read_only_and_ranged(harness):
    from rcl_interfaces.msg import ParameterType

    h = harness
    h.start("crash_pipeline.nodes.kinematics_node", {
        "contact_time_s": 0.02, "impact_speed_mps": 9.833, "sample_rate_hz": 10_000.0})
    names = ["sample_rate_hz", "contact_time_s", "integration_cfc", "cg_channels"]
    rate, contact, cfc, channels = _describe(h, "kinematics", names)
    assert all(d.read_only and d.description for d in (rate, contact, cfc, channels))
    assert rate.type == ParameterType.PARAMETER_DOUBLE
    assert rate.floating_point_range[0].from_value == 1.0
    assert "required" in rate.additional_constraints
    assert cfc.type == ParameterType.PARAMETER_INTEGER and cfc.integer_range[0].to_value == 1000
    assert channels.type == ParameterType.PARAMETER_STRING_ARRAY
    assert not channels.additional_constraints  # it has a default
