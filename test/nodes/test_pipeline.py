"""The whole node pipeline over real DDS: same numbers as analyze, deterministic recordings,
flow control that waits instead of dropping, and clean failure."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from crash_pipeline.io.results_mcap import canonical_payloads, read_results
from crash_pipeline.workflow.analyze import analyze_bag
from crash_pipeline.workflow.replay import run_replay

ROOT = Path(__file__).resolve().parents[2]
POLE = ROOT / "bags" / "pole_35kmh"
EXE = Path(sys.executable).with_name("crash-pipeline")


def numbers(doc, path=""):
    """Every number in a JSON document, by its path."""
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from numbers(v, f"{path}.{k}")
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            yield from numbers(v, f"{path}[{i}]")
    elif isinstance(doc, int | float) and not isinstance(doc, bool):
        yield path, float(doc)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("runs")
    a_dir, analyzed = analyze_bag(POLE, out=tmp / "analyze", plots=False)
    # with the plots, and the run's private folder kept (the diagnosis figures' data)
    r1_dir, _ = run_replay(POLE, out=tmp / "replay1", run_dir=tmp / "run1")
    # the second one paced at real time: the recording must not change
    r2_dir, _ = run_replay(POLE, out=tmp / "replay2", plots=False, batch_size=2000, rate=1.0)
    return a_dir, r1_dir, r2_dir


def test_replay_report_equals_analyze(runs):
    a_dir, r_dir, _ = runs
    a = json.loads((a_dir / "report.json").read_text())
    r = json.loads((r_dir / "report.json").read_text())
    an, rn = dict(numbers(a)), dict(numbers(r))
    assert set(an) <= set(rn)
    worst = max(abs(an[k] - rn[k]) / max(abs(an[k]), 1e-300) for k in an)
    assert worst <= 1e-9, worst
    # and the node-computed figures really are in the report (not copied from analyze)
    assert "kinematics.max_crush_m" in r["pipeline"]["computed_by_nodes"]
    assert math.isclose(r["kinematics"]["max_crush_m"], 0.4996, abs_tol=2e-3)


def test_two_replays_record_identical_payloads(runs):
    _, r1, r2 = runs
    p1, p2 = canonical_payloads(r1), canonical_payloads(r2)
    assert sorted(p1) == sorted(p2) == [f"/crash_pipeline/{t}" for t in
                                        ("filtered", "kinematics", "model", "residuals",
                                         "summary")]
    for topic in p1:
        assert p1[topic] == p2[topic], topic
    got = read_results(r1)
    n = sum(len(m.t_s) for m in got["/crash_pipeline/kinematics"])
    assert n == 33008  # every sample came through, none lost
    assert (r1 / "metadata.yaml").is_file()


def test_report_holds_the_pipeline_timings(runs):
    _, r1, r2 = runs
    phases = ("startup_s", "streaming_s", "summary_s", "shutdown_s")
    for r_dir, paced in ((r1, False), (r2, True)):
        t = json.loads((r_dir / "report.json").read_text())["pipeline"]["timings"]
        assert all(t[k] > 0.0 for k in ("startup_s", "streaming_s", "shutdown_s", "total_s")), t
        assert t["summary_s"] >= 0.0  # 0 if the recorder acknowledged after the summary
        assert t["total_s"] >= sum(t[k] for k in phases)
        # every sample of every channel passed in the streaming phase
        assert t["samples_per_s_per_channel"] == pytest.approx(33008 / t["streaming_s"],
                                                               rel=1e-3)
        assert ("batch_latency_ms_p50" in t) == paced
        if paced:
            assert 0.0 < t["batch_latency_ms_p50"] <= t["batch_latency_ms_p99"]
            # 17 batches of 2000 samples; a latency can not exceed the streaming phase
            assert 0 <= t["late_batches"] <= 17
            assert t["batch_latency_ms_p99"] <= 1e3 * t["streaming_s"]
            # paced at real time: the last batch (t = 3.2 s) is not sent before its time
            assert t["streaming_s"] >= 3.2


def test_replay_draws_the_diagnosis_from_the_nodes_data(runs, tmp_path):
    """The replay diagnoses nothing itself: its diagnosis figures are drawn from the data the
    diagnosis node wrote into the run's folder, and those are analyze's (so are the figures)."""
    import numpy as np

    from crash_pipeline.report.figure_data import read_figure_data
    from crash_pipeline.report.plots import (
        diagnosis_figure_data,
        plot_diagnosis_fit,
        plot_diagnosis_residual,
    )
    from crash_pipeline.workflow.analyze import analyze_test
    from crash_pipeline.workflow.replay import FIGURE_DATA

    _, r1, _ = runs
    got, label = read_figure_data(r1.parent / "run1" / FIGURE_DATA)
    want, want_label = diagnosis_figure_data(analyze_test(POLE).diagnosis)
    assert label == want_label
    assert sorted(got) == sorted(want)
    for section, values in want.items():
        assert sorted(got[section]) == sorted(values), section
        for key, value in values.items():
            if isinstance(value, np.ndarray):
                np.testing.assert_allclose(got[section][key], value, rtol=0.0, atol=1e-12,
                                           err_msg=f"{section}.{key}")
            elif key == "windows":
                assert got[section][key] == [list(w) for w in value]
            else:
                assert got[section][key] == value, (section, key)
    for plot in (plot_diagnosis_residual, plot_diagnosis_fit):
        name = f"{plot.__name__.removeprefix('plot_')}.png"
        assert plot(want, want_label, tmp_path / name).read_bytes() == (r1 / name).read_bytes()
    assert (r1 / "report.html").is_file() and (r1 / "models.png").is_file()


def test_missing_diagnosis_figure_data_are_a_pipeline_error(tmp_path):
    """No silent second diagnosis: without the node's data the replay fails, naming them."""
    from crash_pipeline.workflow.replay import PipelineError, diagnosis_figures

    with pytest.raises(PipelineError, match="node diagnosis wrote no figure data"):
        diagnosis_figures(tmp_path / "absent.npz", tmp_path)
    (tmp_path / "torn.npz").write_bytes(b"PK\x03\x04 not a whole zip")
    with pytest.raises(PipelineError, match="unreadable figure data"):
        diagnosis_figures(tmp_path / "torn.npz", tmp_path)
    assert not list(tmp_path.glob("*.png"))


def test_replay_honours_the_analysis_config(runs, tmp_path):
    """``replay --config``: another comparison class and evaluation window reach the nodes
    (the report equals analyze with that config, and differs from the default one)."""
    import yaml

    cfg = yaml.safe_load((ROOT / "config" / "analysis.yaml").read_text())
    cfg["channel_class"]["total_vehicle"] = 180
    cfg["event_window_s"] = 0.15
    config = tmp_path / "analysis.yaml"
    config.write_text(yaml.safe_dump(cfg))
    a_dir, _ = analyze_bag(POLE, out=tmp_path / "analyze", config=config, plots=False)
    proc = subprocess.run([str(EXE), "replay", str(POLE), "--out", str(tmp_path / "replay"),
                           "--config", str(config), "--no-plots"], capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    a = json.loads((a_dir / "report.json").read_text())
    r = json.loads((tmp_path / "replay" / "report.json").read_text())
    default = json.loads((runs[1] / "report.json").read_text())
    an, rn = dict(numbers(a)), dict(numbers(r))
    assert max(abs(an[k] - rn[k]) / max(abs(an[k]), 1e-300) for k in an) <= 1e-9
    # the node-computed figures follow the config: peak of the CFC 180 comparison signal...
    assert r["kinematics"]["peak_decel_cfc60_g"] == pytest.approx(
        r["kinematics"]["peak_decel_cfc180_g"], rel=1e-12)
    assert r["kinematics"]["peak_decel_cfc60_g"] != pytest.approx(
        default["kinematics"]["peak_decel_cfc60_g"], rel=1e-3)
    # ... and scores over the shorter window
    assert r["models"]["kelvin"]["rmse"] != default["models"]["kelvin"]["rmse"]


def test_replay_waits_for_a_slow_consumer(harness, tmp_path):
    """Real cfc node, the test as a slow last stage: the replay never runs more than its window
    ahead and nothing is dropped."""
    import rclpy
    from crash_pipeline_msgs.msg import Ack, SampleBatch

    from crash_pipeline import read_test
    from crash_pipeline.nodes.common import READY
    from crash_pipeline.nodes.qos import LOSSLESS
    from crash_pipeline.nodes.replay_node import ReplayNode

    h = harness
    test = read_test(POLE)
    h.start("crash_pipeline.nodes.cfc_node", {"sample_rate_hz": test.sample_rate_hz})
    window = 3
    replay = ReplayNode(test, nodes=["cfc_filter", "recorder"], batch_size=2000, window=window,
                        namespace=h.ns)
    seen: list[int] = []
    ack_pub = h.node.create_publisher(Ack, "acks", LOSSLESS)

    def slow(msg: SampleBatch) -> None:
        time.sleep(0.05)  # a consumer much slower than the replay
        seen.append(msg.seq)
        ack_pub.publish(Ack(node="recorder", seq=msg.seq))

    h.node.create_subscription(SampleBatch, "filtered", slow, LOSSLESS)
    executor = rclpy.executors.SingleThreadedExecutor()
    executor.add_node(h.node)
    executor.add_node(replay)
    ack_pub.publish(Ack(node="recorder", seq=READY))
    deadline = time.monotonic() + 60
    max_ahead = 0
    while len(seen) < replay.n_batches:
        if replay.all_ready:
            replay.try_publish()
            max_ahead = max(max_ahead, replay.next_seq - replay.recorded())
        else:
            ack_pub.publish(Ack(node="recorder", seq=READY))
        executor.spin_once(timeout_sec=0.01)
        assert time.monotonic() < deadline, "pipeline did not complete"
    assert seen == list(range(replay.n_batches))
    assert max_ahead <= window
    executor.remove_node(replay)
    replay.destroy_node()


def _children(pid: int) -> list[int]:
    out = subprocess.run(["ps", "-o", "pid=", "--ppid", str(pid)], capture_output=True,
                         text=True).stdout
    return [int(x) for x in out.split()]


def _start_replay(out: Path) -> subprocess.Popen:
    return subprocess.Popen([str(EXE), "replay", str(POLE), "--out", str(out), "--rate", "1",
                             "--no-plots"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)


def _wait_for_nodes(proc: subprocess.Popen, n: int = 5, timeout_s: float = 60) -> list[int]:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        kids = _children(proc.pid)
        if len(kids) >= n:
            return kids
        time.sleep(0.1)
    raise AssertionError("replay never started its nodes")


def _wait_until_streaming(out: Path, timeout_s: float = 60) -> None:
    """The recorder has opened its file: the nodes are configured and the replay is on."""
    deadline = time.monotonic() + timeout_s
    while not list(out.glob(".staging-*/.results-*")):
        assert time.monotonic() < deadline, "the replay never started streaming"
        time.sleep(0.05)


def _node_of(pid: int) -> str:
    return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()


@pytest.mark.parametrize("name, module", [("cfc_filter", "cfc_node"),
                                          ("kinematics", "kinematics_node"),
                                          ("kelvin_model", "model_node"),
                                          ("diagnosis", "diagnosis_node"),
                                          ("recorder", "recorder_node")])
def test_killing_a_node_stops_the_run_naming_it(tmp_path, name, module):
    out = tmp_path / "killed"
    proc = _start_replay(out)
    kids = _wait_for_nodes(proc)
    _wait_until_streaming(out)
    time.sleep(1.0)  # mid-replay: the record takes 3.3 s at --rate 1
    victim = next(k for k in kids if module in _node_of(k))
    os.kill(victim, signal.SIGKILL)
    t0 = time.monotonic()
    rc = proc.wait(timeout=30)
    assert time.monotonic() - t0 < 5.0
    err = proc.stderr.read()
    assert rc == 3 and f"node {name} failed" in err and "Traceback" not in err
    assert not any(Path(f"/proc/{k}").exists() and "Z" not in _stat(k) for k in kids)
    assert not (out / "report.json").exists() and not (out / "results.mcap").exists()


def _stat(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/stat").read_text().split()[2]
    except OSError:
        return "Z"


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_interrupting_replay_stops_everything(tmp_path, sig):
    out = tmp_path / "stopped"
    proc = _start_replay(out)
    kids = _wait_for_nodes(proc)
    time.sleep(1.0)
    proc.send_signal(sig)
    t0 = time.monotonic()
    rc = proc.wait(timeout=30)
    assert time.monotonic() - t0 < 5.0
    assert rc == 130, proc.stderr.read()
    time.sleep(0.2)
    assert not any(Path(f"/proc/{k}").exists() and _stat(k) != "Z" for k in kids)
    assert not (out / "report.json").exists() and not (out / "results.mcap").exists()


def test_two_replays_at_once_do_not_see_each_other(tmp_path):
    """Each run has its own domain and namespace: run two on one machine at the same time."""
    outs = [tmp_path / "a", tmp_path / "b"]
    procs = [subprocess.Popen([str(EXE), "replay", str(POLE), "--out", str(o), "--no-plots"],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for o in outs]
    for p in procs:
        assert p.wait(timeout=300) == 0, p.stderr.read()
    pa, pb = (canonical_payloads(o) for o in outs)
    assert pa == pb  # neither picked up the other's messages (and both are complete)
    assert sum(1 for _ in pa["/crash_pipeline/kinematics"]) == len(
        read_results(outs[0])["/crash_pipeline/filtered"])


NHTSA_BAG = ROOT / "bags" / "nhtsa_7292"


def test_replay_equals_analyze_on_the_real_nhtsa_test(tmp_path):
    """One accelerometer, no gyro, 12.5 kHz, a vehicle that does not stop: still equal."""
    bag = NHTSA_BAG
    analyze_bag(bag, out=tmp_path / "a", plots=False)
    run_replay(bag, out=tmp_path / "r", plots=False)
    a = json.loads((tmp_path / "a" / "report.json").read_text())
    r = json.loads((tmp_path / "r" / "report.json").read_text())
    an, rn = dict(numbers(a)), dict(numbers(r))
    assert set(an) <= set(rn)
    assert max(abs(an[k] - rn[k]) / max(abs(an[k]), 1e-300) for k in an) <= 1e-9


def test_long_record_replays_whole_and_equals_analyze(tmp_path):
    """8 s record, crash at 3 s: every sample streams through the nodes (from the bag, chunk
    by chunk), the summaries use the event window like analyze, and the numbers agree."""
    from crash_pipeline.bench import scenarios
    from crash_pipeline.bench.export import write_synthetic

    sc = scenarios.pole_35kmh()
    sc.n_samples, sc.contact_time_s = 80_000, 3.0
    bag = write_synthetic(sc, tmp_path / "long")
    a_dir, _ = analyze_bag(bag, out=tmp_path / "analyze", plots=False)
    r_dir, _ = run_replay(bag, out=tmp_path / "replay", plots=False)
    a = json.loads((a_dir / "report.json").read_text())
    r = json.loads((r_dir / "report.json").read_text())
    assert r["record_n_samples"] == 80_000 and r["n_samples"] == 50_001
    assert r["analysis_window_s"] == pytest.approx([2.0, 7.0])
    an, rn = dict(numbers(a)), dict(numbers(r))
    worst = max(abs(an[k] - rn[k]) / max(abs(an[k]), 1e-300) for k in an)
    assert worst <= 1e-9, worst
    batches = read_results(r_dir)["/crash_pipeline/kinematics"]
    assert [m.seq for m in batches] == list(range(len(batches)))
    assert sum(len(m.t_s) for m in batches) == 80_000
    assert math.isclose(r["kinematics"]["max_crush_m"], 0.4996, abs_tol=2e-3)


def test_replay_corrects_a_lever_arm_like_analyze(tmp_path):
    """One accelerometer off the CG in a yawing test: the kinematics node removes
    alpha x r + omega x (omega x r) with the streamed yaw rate, to the same numbers."""
    from crash_pipeline.bench import scenarios
    from crash_pipeline.bench.export import write_synthetic

    sc = scenarios.oblique_104kmh_20deg()
    sc.sensor1_position_m, sc.sensor2_position_m = (0.4, 0.2, 0.0), (-0.3, 0.1, 0.0)
    bag = write_synthetic(sc, tmp_path / "lever")
    a_dir, _ = analyze_bag(bag, out=tmp_path / "analyze", plots=False)
    r_dir, _ = run_replay(bag, out=tmp_path / "replay", plots=False, batch_size=700)
    a = json.loads((a_dir / "report.json").read_text())
    r = json.loads((r_dir / "report.json").read_text())
    assert "lever arm r = [0.4, 0.2, 0.0] m corrected" in a["kinematics"]["accel_source"]
    an, rn = dict(numbers(a)), dict(numbers(r))
    worst = max(abs(an[k] - rn[k]) / max(abs(an[k]), 1e-300) for k in an)
    assert worst <= 1e-9, worst
    assert "kinematics.max_crush_m" in r["pipeline"]["computed_by_nodes"]
