"""The node pipeline on other records than the pole sample: the real NHTSA test, a long
record and a lever arm, each to the same numbers as analyze."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import pytest

from crash_pipeline.io.results_mcap import read_results
from crash_pipeline.workflow.analyze import analyze_bag
from crash_pipeline.workflow.replay import run_replay

ROOT = Path(__file__).resolve().parents[2]
POLE = ROOT / "bags" / "pole_35kmh"
EXE = Path(sys.executable).with_name("crash-pipeline")



NHTSA_BAG = ROOT / "bags" / "nhtsa_7292"


def test_replay_equals_analyze_on_the_real_nhtsa_test(tmp_path, json_numbers):
    """One accelerometer, no gyro, 12.5 kHz, a vehicle that does not stop: still equal."""
    bag = NHTSA_BAG
    analyze_bag(bag, out=tmp_path / "a", plots=False)
    run_replay(bag, out=tmp_path / "r", plots=False)
    a = json.loads((tmp_path / "a" / "report.json").read_text())
    r = json.loads((tmp_path / "r" / "report.json").read_text())
    an, rn = dict(json_numbers(a)), dict(json_numbers(r))
    assert set(an) <= set(rn)
    assert max(abs(an[k] - rn[k]) / max(abs(an[k]), 1e-300) for k in an) <= 1e-9


def test_long_record_replays_whole_and_equals_analyze(tmp_path, json_numbers):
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
    an, rn = dict(json_numbers(a)), dict(json_numbers(r))
    worst = max(abs(an[k] - rn[k]) / max(abs(an[k]), 1e-300) for k in an)
    assert worst <= 1e-9, worst
    batches = read_results(r_dir)["/crash_pipeline/kinematics"]
    assert [m.seq for m in batches] == list(range(len(batches)))
    assert sum(len(m.t_s) for m in batches) == 80_000
    assert math.isclose(r["kinematics"]["max_crush_m"], 0.4996, abs_tol=2e-3)


def test_replay_corrects_a_lever_arm_like_analyze(tmp_path, json_numbers):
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
    an, rn = dict(json_numbers(a)), dict(json_numbers(r))
    worst = max(abs(an[k] - rn[k]) / max(abs(an[k]), 1e-300) for k in an)
    assert worst <= 1e-9, worst
    assert "kinematics.max_crush_m" in r["pipeline"]["computed_by_nodes"]
