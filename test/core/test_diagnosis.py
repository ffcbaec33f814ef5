"""Diagnosis through the real path: bench bag -> read_test -> analysis -> Kelvin fit ->
diagnose_analysis. CI part of the seeded suite (the whole suite: benchmarks/bench_diagnosis.py).

Each synthetic test is a kelvin_clean-like base with one catalogue effect at a concealed
magnitude; the truth sidecar is deleted before reading, so the diagnosis cannot see it; the
test compares against the scenario it built.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

from crash_pipeline import read_test
from crash_pipeline.bench import scenarios
from crash_pipeline.bench.export import truth_path, write_synthetic
from crash_pipeline.core import diagnosis as dx
from crash_pipeline.core import effects as fx
from crash_pipeline.workflow.analysis import analyze_signals
from crash_pipeline.workflow.diagnose import (
    diagnose_analysis,
    diagnosis_data,
    diagnosis_plot_data,
    diagnosis_report,
)
from crash_pipeline.workflow.identify import fit_kelvin

ROOT = Path(__file__).resolve().parents[2]
K, C, MASS = 4.2e5, 9000.0, 1050.0


def _base(seed: int) -> scenarios.Scenario:
    sc = scenarios.kelvin_clean(k_n_per_m=K, c_ns_per_m=C, mass_kg=MASS, speed_mps=11.0,
                                seed=seed)
    return dataclasses.replace(sc, contact_lateral_offset_m=0.06)   # a little yaw everywhere


CASES = {
    "clean": (None, {}),
    "hysteresis": ("hysteresis", {"unload_stiffness_n_per_m": 6.0 * K, "exponent": 1.3}),
    "stiffness_hardening": ("stiffness_hardening", {"crush_m": 0.25, "k2_n_per_m": 0.6 * K}),
    "accel_bias": ("accel_bias", {"sensor1_mps2": [0.3, 0.0, 0.0],
                                  "sensor2_mps2": [0.3, 0.0, 0.0]}),
    # the clock late by 2.5 ms: force before the stated contact, which no vehicle physics gives
    "time_offset": ("time_offset", {"offset_s": -0.0025}),
    # a soft start of the crush (bumper, foam): vehicle physics that a late clock imitates
    "soft_onset": (None, {}),
}
ONSET_M = 0.03


@pytest.fixture(scope="module")
def diagnosed(tmp_path_factory):
    out = {}
    for i, (label, (effect, params)) in enumerate(CASES.items()):
        sc = _base(seed=60 + i)
        if effect:
            sc = scenarios.with_effect(sc, effect, **params)
        if label == "soft_onset":
            sc = dataclasses.replace(sc, onset_m=ONSET_M)
        bag = write_synthetic(sc, tmp_path_factory.mktemp(label) / label)
        truth_path(bag).unlink()                 # the diagnosis must never need the truth
        a = analyze_signals(read_test(bag))
        d = diagnose_analysis(a, fit_kelvin(a, "output_error"))
        out[label] = (sc, a, d)
    return out


def test_clean_test_selects_nothing_and_keeps_the_baseline(diagnosed):
    _, _, d = diagnosed["clean"]
    assert d.result.selected == ()
    assert d.after.rmse_accel_g == pytest.approx(d.before.rmse_accel_g)
    thr = d.result.settings["ic_threshold"]
    assert all(f.delta_ic < thr or not f.plausible for f in d.result.candidates)
    assert "baseline is kept" in d.explanation


@pytest.mark.parametrize("label", ["hysteresis", "stiffness_hardening", "accel_bias",
                                   "time_offset"])
def test_concealed_effect_is_found_first_and_improves_the_fit(diagnosed, label):
    sc, _, d = diagnosed[label]
    assert d.result.selected[:1] == (CASES[label][0],)
    assert d.result.candidates[0].name == label
    assert d.after.rmse_accel_g < d.before.rmse_accel_g
    assert d.after.iso18571 >= d.before.iso18571 - 1e-6
    assert d.result.final.holdout["heldout_improvement"] > 0.0


def test_a_soft_onset_is_vehicle_physics_not_a_late_clock(diagnosed):
    _, _, d = diagnosed["soft_onset"]
    assert d.result.selected[:1] == ("soft_onset",)
    assert not any(fx.effect(e).is_sensor_effect for e in d.result.selected)
    assert d.after.rmse_accel_g < d.before.rmse_accel_g
    # the generator's onset is the same smoothstep: the fitted length is its own
    onset = d.result.final.params["soft_onset"]["onset_m"]
    assert onset == pytest.approx(ONSET_M, rel=0.3)


@pytest.mark.parametrize("seed, onset_m", [(70, 0.015), (71, 0.0)])
def test_a_late_clock_is_named_when_the_onset_it_imitates_drops_out(tmp_path, seed, onset_m):
    """A clock 3 ms late, with a small soft onset of the crush or none. Alone, a soft onset
    also explains such a record; fitted together with the clock it is not determined, or
    adds less than the noise, so the clock goes first (docs/method.md, Select). The case
    of a soft onset alone (above) selects the onset and no sensor."""
    sc = scenarios.with_effect(_base(seed), "time_offset", offset_s=0.003)
    sc = dataclasses.replace(sc, onset_m=onset_m)
    bag = write_synthetic(sc, tmp_path / "late_clock")
    truth_path(bag).unlink()
    a = analyze_signals(read_test(bag))
    d = diagnose_analysis(a, fit_kelvin(a, "output_error"))
    assert d.result.selected[:1] == ("time_offset",)
    assert d.result.final.params["time_offset"]["offset_s"] == pytest.approx(0.003, abs=1e-3)
    assert d.after.rmse_accel_g < d.before.rmse_accel_g


def test_a_negative_bias_is_not_also_reported_as_a_drag(tmp_path):
    """A bias of -0.25 m/s^2 reads as a deceleration before contact, like a drag there. The
    drag is decided first; on top of it the bias is left undetermined by the trade-off, so
    it is also judged without the drag: the bias alone, no drag (the truth has none)."""
    sc = scenarios.with_effect(_base(80), "accel_bias", sensor1_mps2=[-0.25, 0.0, 0.0],
                               sensor2_mps2=[-0.25, 0.0, 0.0])
    bag = write_synthetic(sc, tmp_path / "negative_bias")
    truth_path(bag).unlink()
    a = analyze_signals(read_test(bag))
    d = diagnose_analysis(a, fit_kelvin(a, "output_error"))
    assert d.result.selected == ("accel_bias",)
    assert d.result.final.params["accel_bias"]["bias_x_mps2"] == pytest.approx(-0.25, abs=0.03)


def test_fitted_effect_parameters_are_near_the_truth(diagnosed):
    p = diagnosed["accel_bias"][2].result.final.params["accel_bias"]
    assert p["bias_x_mps2"] == pytest.approx(0.3, abs=0.05)
    p = diagnosed["time_offset"][2].result.final.params["time_offset"]
    assert p["offset_s"] == pytest.approx(-0.0025, abs=5e-4)
    p = diagnosed["stiffness_hardening"][2].result.final.params["stiffness_hardening"]
    assert p["crush_m"] == pytest.approx(0.25, abs=0.05)
    sc, a, d = diagnosed["hysteresis"]
    p = d.result.final.params["hysteresis"]
    # truth: x_m - x_p = n F_m / k_u with F_m = k x_m (linear loading)
    phi_true = 1.0 - 1.3 * K / (6.0 * K)
    assert p["permanent_set_ratio"] == pytest.approx(phi_true, abs=0.1)


def test_mismatch_windows_name_where_and_what(diagnosed):
    kinds = {m.kind for m in diagnosed["accel_bias"][2].result.mismatch}
    assert kinds & {"pre-impact", "post-crash drift"}
    hyst = diagnosed["hysteresis"][2].result.mismatch
    assert any(m.kind == "rebound" for m in hyst)
    for m in hyst:
        assert m.kind in dx.MISMATCH_KINDS and m.t_end_s >= m.t_start_s and m.note


def test_report_has_exactly_the_interface_keys_and_is_json(diagnosed):
    rep = diagnosis_report(diagnosed["hysteresis"][2])
    assert rep["baseline"] == "kelvin"
    assert set(rep["before"]) == set(rep["after"]) == {"rmse_accel_g", "rmse_vel_mps",
                                                         "rmse_disp_m", "iso18571"}
    for m in rep["mismatch"]:
        assert {"channel", "t_start_s", "t_end_s", "note"} <= set(m)
    assert rep["effects"] and all({"name", "evidence"} <= set(e) for e in rep["effects"])
    deltas = [e["delta_ic"] for e in rep["effects"] if e["plausible"] and e["delta_ic"] > 0]
    assert deltas == sorted(deltas, reverse=True)          # best first
    assert rep["selected"] == ["hysteresis"]
    assert isinstance(rep["explanation"], str) and "hysteresis" in rep["explanation"]
    json.dumps(rep, allow_nan=False)
    # the raw-model variant is models.kelvin's own comparison
    a, d = diagnosed["hysteresis"][1], diagnosed["hysteresis"][2]
    kelvin = fit_kelvin(a, "output_error").comparison
    assert rep["before_unfiltered_model"]["rmse_accel_g"] == pytest.approx(
        kelvin.rmse_accel_g, rel=0.01)
    assert d.before.rmse_accel_g <= d.before_unfiltered.rmse_accel_g


def test_plot_arrays_line_up(diagnosed):
    pd = diagnosis_plot_data(diagnosed["time_offset"][2])
    res, ev = pd["residual"], pd["event"]
    n = res["t_s"].size
    assert res["baseline_g"].shape == res["final_g"].shape == res["noise_sigma_g"].shape == (n,)
    m = ev["t_s"].size
    for key in ("data_accel_g", "baseline_accel_g", "final_accel_g", "final_accel_cfc60_g",
                "data_velocity_mps",
                "final_velocity_mps", "final_crush_m"):
        assert ev[key].shape == (m,)
    assert np.sum(res["final_g"] ** 2) < np.sum(res["baseline_g"] ** 2)


def test_without_a_yaw_gyro_the_lever_arm_is_no_candidate(diagnosed):
    _, a, d = diagnosed["clean"]
    data = dataclasses.replace(diagnosis_data(a), yaw_rate_radps=None)
    k = d.result.baseline_k_n_per_m
    c = d.result.baseline_c_ns_per_m
    res = dx.diagnose(data, k, c, candidates=("sensor_lever_arm", "accel_bias"),
                      holdout=False)
    assert "sensor_lever_arm" in res.not_candidates
    assert "yaw" in res.not_candidates["sensor_lever_arm"]
    assert [f.name for f in res.candidates] == ["accel_bias"]


def test_pole_sample_shows_hysteresis_and_stiffening():
    """bags/pole_35kmh is built with plastic unloading and stiffening past 0.30 m."""
    a = analyze_signals(read_test(ROOT / "bags" / "pole_35kmh"))
    d = diagnose_analysis(a)
    assert set(d.result.selected) == {"hysteresis", "stiffness_hardening"}
    p = d.result.final.params
    assert p["stiffness_hardening"]["crush_m"] == pytest.approx(0.30, abs=0.03)
    assert p["hysteresis"]["permanent_set_ratio"] > 0.8        # truth 0.97
    assert d.after.rmse_accel_g < 0.2 * d.before.rmse_accel_g
    assert d.after.iso18571 > 0.9
    assert any(m.kind == "rebound" for m in d.result.mismatch)
    assert math.isfinite(d.result.final.delta_ic)


def test_singles_fitted_in_any_order_give_the_same_diagnosis(diagnosed):
    """``diagnose(map_fn=...)`` may fit the single effects anywhere (analyze spreads them over
    its workers): fitted in reverse order, the report is the same to the last digit, the
    simulations counted included. A fit that leaned on state left by the one before would
    differ here."""
    sc, a, _ = diagnosed["hysteresis"]
    calls = []

    def reversed_map(fn, tasks):
        tasks = list(tasks)
        calls.append(len(tasks))
        return list(reversed([fn(t) for t in reversed(tasks)]))

    baseline = fit_kelvin(a, "output_error")
    serial = diagnose_analysis(a, baseline)
    shuffled = diagnose_analysis(a, baseline, map_fn=reversed_map)
    assert calls and calls[0] >= 5                        # the singles went through it
    one, two = (_without_wall_times(json.loads(json.dumps(diagnosis_report(d), default=float)))
                for d in (serial, shuffled))
    assert one == two


def _without_wall_times(value):
    if isinstance(value, dict):
        return {k: _without_wall_times(v) for k, v in value.items()
                if not k.endswith("wall_time_s")}
    if isinstance(value, list):
        return [_without_wall_times(v) for v in value]
    return value
