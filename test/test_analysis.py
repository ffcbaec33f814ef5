"""`analyze` end to end on bags, against independent truth: the Kelvin closed form, the bench's
ground truth, and the real NHTSA test."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from crash_pipeline import read_test
from crash_pipeline.bench import scenarios
from crash_pipeline.bench.export import truth_path, write_synthetic
from crash_pipeline.cli import main
from crash_pipeline.report.document import report_dict
from crash_pipeline.workflow.analysis import analyze_signals

ROOT = Path(__file__).resolve().parents[1]
BAGS = ROOT / "bags"
NHTSA_BAG = ROOT / "bags" / "nhtsa_7292"


def kelvin_truth(k: float, c: float, m: float, v0: float) -> tuple[float, float]:
    """Maximum crush and its time of m x'' + c x' + k x = 0, x(0) = 0, x'(0) = v0 (underdamped):
    omega = sqrt(k/m), zeta = c / (2 m omega), omega_d = omega sqrt(1 - zeta^2),
    t_m = arccos(zeta) / omega_d, C_m = (v0 / omega) exp(-zeta arccos(zeta) / sqrt(1 - zeta^2))."""
    w = math.sqrt(k / m)
    z = c / (2 * m * w)
    wd = w * math.sqrt(1 - z * z)
    t_m = math.acos(z) / wd
    c_m = v0 / w * math.exp(-z * math.acos(z) / math.sqrt(1 - z * z))
    return c_m, t_m


@pytest.fixture(scope="module")
def kelvin_bag(tmp_path_factory) -> Path:
    return write_synthetic(scenarios.kelvin_clean(), tmp_path_factory.mktemp("k") / "kelvin")


def test_kelvin_max_crush_matches_closed_form(kelvin_bag):
    sc = scenarios.kelvin_clean()
    c_m, t_m = kelvin_truth(sc.k_n_per_m, sc.c_ns_per_m, sc.mass_kg, sc.speed_mps)
    report = report_dict(analyze_signals(read_test(kelvin_bag)))
    k = report["kinematics"]
    assert k["max_crush_m"] == pytest.approx(c_m, rel=0.005)
    assert abs(k["t_max_crush_s"] - t_m) < 0.3e-3
    # the speed monitor (not the parameter) gives v0 here
    assert k["impact_speed_mps"] == pytest.approx(sc.speed_mps, rel=2e-3)


def test_pole_sample_matches_bench_truth():
    truth = json.loads(truth_path(BAGS / "pole_35kmh").read_text())
    report = report_dict(analyze_signals(read_test(BAGS / "pole_35kmh")))
    k = report["kinematics"]
    assert k["max_crush_m"] == pytest.approx(truth["max_crush_m"], rel=0.005)
    assert abs(k["t_max_crush_s"] - truth["t_max_crush_s"]) < 0.5e-3
    assert k["rebound_speed_mps"] == pytest.approx(truth["rebound_speed_mps"], rel=0.05)
    assert k["delta_v_mps"] == pytest.approx(truth["delta_v_mps"], rel=0.01)
    assert 0.49 < k["max_crush_m"] < 0.51 and 0.073 < k["t_max_crush_s"] < 0.077  # seed-like
    assert report["synthetic"], "sample bags must say they are synthetic"


def test_contact_detected_when_not_given(tmp_path):
    doc = yaml.safe_load((BAGS / "pole_35kmh.params.yaml").read_text())
    doc["/**"]["ros__parameters"].pop("contact_time_s")
    p = tmp_path / "p.yaml"
    p.write_text(yaml.safe_dump(doc))
    truth = json.loads(truth_path(BAGS / "pole_35kmh").read_text())
    a = analyze_signals(read_test(BAGS / "pole_35kmh", params=p))
    assert a.contact_source.startswith("detected")
    # The pole pulse starts tangentially (its stiffness ramps in over 8 cm), which the hinge fit
    # places late: measured 0.78 ms. The crush counted from a late contact misses v0 x 0.78 ms
    # = 7.6 mm (1.5 %): this is why a stated contact_time_s is preferred when known.
    late_s = a.contact_time_s - truth["contact_time_s"]
    assert 0.0 <= late_s < 1.0e-3
    assert a.kinematics.max_crush_m == pytest.approx(truth["max_crush_m"] - 9.833 * late_s,
                                                     rel=0.003)


def test_oblique_planar_exit_matches_truth():
    truth = json.loads(truth_path(BAGS / "oblique_104kmh_20deg").read_text())
    report = report_dict(analyze_signals(read_test(BAGS / "oblique_104kmh_20deg")))
    planar = report["kinematics"]["planar"]
    assert planar["exit_speed_mps"] == pytest.approx(truth["exit_speed_mps"], rel=0.02)
    assert abs(planar["exit_angle_deg"] - truth["exit_angle_deg"]) < 0.5
    assert -planar["delta_v_y_mps"] == pytest.approx(truth["delta_v_normal_mps"], rel=0.02)
    assert report["kinematics"]["vehicle_stops"] is False
    assert any("never reaches zero" in n for n in report["notes"])


def test_exit_taken_where_a_sliding_car_leaves_the_barrier(tmp_path):
    """A car that slides along the face past the event window (randomised oblique case 6 of
    seed 7100: barrier friction, the bench's last contact at 0.54 s): the exit speed and
    angle are the truth's at the loss of contact, not those half-way along the face."""
    from crash_pipeline.bench import suites

    bag = write_synthetic(suites.oblique_case(7100, 6), tmp_path / "slide")
    truth = json.loads(truth_path(bag).read_text())
    a = analyze_signals(read_test(bag), pulse_fits=False)
    planar = report_dict(a)["kinematics"]["planar"]
    assert truth["t_separation_s"] > 2.0 * a.config.event_window_s  # the case is what it says
    assert planar["exit_time_s"] == pytest.approx(truth["t_separation_s"], abs=0.03)
    assert abs(planar["exit_angle_deg"] - truth["exit_angle_deg"]) < 0.5
    assert planar["exit_speed_mps"] == pytest.approx(truth["exit_speed_mps"], rel=0.01)
    assert -planar["delta_v_y_mps"] == pytest.approx(truth["delta_v_normal_mps"], rel=0.02)


def test_unmeasured_axes_are_never_analysed(tmp_path):
    doc = yaml.safe_load((BAGS / "pole_35kmh.params.yaml").read_text())
    doc["/**"]["ros__parameters"]["accel_axes"] = ["x"]
    doc["/**"]["ros__parameters"]["gyro_axes"] = []
    p = tmp_path / "p.yaml"
    p.write_text(yaml.safe_dump(doc))
    a = analyze_signals(read_test(BAGS / "pole_35kmh", params=p))
    names = set(a.filtered[180])
    assert names == {"accel1_x_mps2", "accel2_x_mps2"}
    assert a.yaw_rad is None and a.planar is None
    report = report_dict(a)
    assert set(report["unmeasured_channels"]) == {"accel y", "accel z", "gyro x", "gyro y",
                                                  "gyro z"}


def test_analyze_command_writes_report_and_page(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["analyze", str(BAGS / "pole_35kmh"), "--out", str(out)]) == 0
    report = json.loads((out / "report.json").read_text())
    for key in ("impact_speed_mps", "max_crush_m", "t_max_crush_s", "rebound_speed_mps",
                "contact_time_s"):
        assert isinstance(report["kinematics"][key], float), key
    assert report["test_id"] == "pole_35kmh"
    page = (out / "report.html").read_text()
    assert page.count("data:image/png;base64,") >= 5 and "Synthetic data" in page
    assert "http://" not in page and "https://" not in page  # self-contained
    assert not list(out.glob(".staging-*"))


def test_failed_analyze_leaves_no_report(tmp_path, monkeypatch):
    from crash_pipeline.report import plots

    out = tmp_path / "out"
    out.mkdir()
    (out / "report.json").write_text("{}")  # a stale report must not pass for this run

    def boom(*_a, **_k):
        raise RuntimeError("plotting failed")

    monkeypatch.setattr(plots, "write_plots", boom)
    with pytest.raises(RuntimeError):
        main(["analyze", str(BAGS / "pole_35kmh"), "--out", str(out)])
    assert not (out / "report.json").exists()
    assert not list(out.glob(".staging-*"))


def test_real_nhtsa_test_analyses():
    report = report_dict(analyze_signals(read_test(NHTSA_BAG)))
    k = report["kinematics"]
    assert k["impact_speed_mps"] == pytest.approx(31.5)
    assert k["vehicle_stops"] is False  # vehicle-to-vehicle: the pair moves on together
    assert 8.0 < k["delta_v_mps"] < 15.0
    assert all(math.isfinite(v) for v in (k["max_crush_m"], k["peak_decel_cfc60_g"]))
    assert "gyro z" in report["unmeasured_channels"]
    assert np.isfinite(report["pulse_approximation"]["gaussian8"]["rmse_vs_raw_g"])
