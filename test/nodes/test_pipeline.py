"""The whole node pipeline over real DDS on the pole sample: same numbers as analyze,
deterministic recordings, the timings and the figures (faults: test_pipeline_faults.py,
other records: test_pipeline_records.py)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from crash_pipeline.io.results_mcap import canonical_payloads, read_results
from crash_pipeline.workflow.analyze import analyze_bag
from crash_pipeline.workflow.replay import run_replay

ROOT = Path(__file__).resolve().parents[2]
POLE = ROOT / "bags" / "pole_35kmh"
EXE = Path(sys.executable).with_name("crash-pipeline")


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("runs")
    a_dir, analyzed = analyze_bag(POLE, out=tmp / "analyze", plots=False)
    # with the plots, and the run's private folder kept (the diagnosis figures' data)
    r1_dir, _ = run_replay(POLE, out=tmp / "replay1", run_dir=tmp / "run1")
    # the second one paced at real time: the recording must not change
    r2_dir, _ = run_replay(POLE, out=tmp / "replay2", plots=False, batch_size=2000, rate=1.0)
    return a_dir, r1_dir, r2_dir


def test_replay_report_equals_analyze(runs, json_numbers):
    a_dir, r_dir, _ = runs
    a = json.loads((a_dir / "report.json").read_text())
    r = json.loads((r_dir / "report.json").read_text())
    an, rn = dict(json_numbers(a)), dict(json_numbers(r))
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


def test_replay_honours_the_analysis_config(runs, tmp_path, json_numbers):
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
    an, rn = dict(json_numbers(a)), dict(json_numbers(r))
    assert max(abs(an[k] - rn[k]) / max(abs(an[k]), 1e-300) for k in an) <= 1e-9
    # the node-computed figures follow the config: peak of the CFC 180 comparison signal...
    assert r["kinematics"]["peak_decel_cfc60_g"] == pytest.approx(
        r["kinematics"]["peak_decel_cfc180_g"], rel=1e-12)
    assert r["kinematics"]["peak_decel_cfc60_g"] != pytest.approx(
        default["kinematics"]["peak_decel_cfc60_g"], rel=1e-3)
    # ... and scores over the shorter window
    assert r["models"]["kelvin"]["rmse"] != default["models"]["kelvin"]["rmse"]
