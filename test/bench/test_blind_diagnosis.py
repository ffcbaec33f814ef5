"""A small part of the blind suites (benchmarks/bench_diagnosis_suites.py), in CI.

Each case is a randomised bench test written as a bag whose truth sidecar is deleted before
the analysis, so the diagnosis sees only what a user's bag holds; the assertions compare with
the scenario that built it. The cases are the ones that decide the honesty rules of the planar
diagnosis: a clean test whose geometry is not stated (its misfit must not pass for a lever arm
or a friction), a drag that must not pass for a sensor bias, and found physics that must stay
found.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from crash_pipeline.bench import suites
from crash_pipeline.bench.export import truth_path
from crash_pipeline.core import effects as fx
from crash_pipeline.workflow.analyze import analyze_test

#: (suite, seed, index): the label is the scenario's
CASES = {
    "clean, no geometry stated": ("oblique", 7600, 5),
    "clean, no geometry stated, 2": ("oblique", 7609, 2),
    "clean with a drag, no geometry stated": ("oblique", 7500, 4),
    "rolling resistance": ("oblique", 7100, 2),
    "barrier friction": ("oblique", 7100, 6),
    "frontal bias": ("frontal", 7100, 6),
    "frontal clean": ("frontal", 7100, 15),
    # the suite's clock case without the generator's soft onset: the pulse starts 2.8 ms
    # before the stated contact, which no vehicle physics does
    "early clock, no soft onset": ("oblique", 7300, 2, {"onset_m": 0.0}),
    # a clean test (drag, geometry estimated) without the soft onset: its misfit reads as a
    # 1.2 +- 0.3 cm lever arm, not clearly beyond the 1 cm a position is stated to
    "clean, no soft onset, no geometry stated": ("oblique", 7700, 36, {"onset_m": 0.0}),
    # the drag case in a 6 s record: its drag after the crash was taken for a 0.91 m/s^2
    # bias, with a drag before contact of 0.96 m/s^2 cancelling the bias in the approach
    "rolling resistance, 6 s record": ("oblique", 7100, 2, {"n_samples": 60_000}),
    # the drag case sampled at 20 kHz: a 7.3 cm lever arm fitted with the drag bent the drag
    # (after the crash 1.35 instead of 1.61 m/s^2); against the drag alone it fits the free
    # phases worse
    "rolling resistance, 20 kHz": ("oblique", 7100, 2, {"sample_rate_hz": 20_000.0,
                                                        "n_samples": 66_016}),
    # a clean test whose record starts 4 ms before contact: no rest in which an offset could
    # be told from the drag, which a -0.21 m/s^2 bias had replaced
    "clean, 4 ms before contact": ("oblique", 7100, 1, {"contact_time_s": 0.004}),
    # a clean test whose soft onset is over half the crush (4.9 of 9 cm): with the onset
    # bounded at 60 % of the crush and started short of a ridge in the objective, the late
    # clock had taken its place (1.2 ms, 80 ahead)
    "clean, long soft onset": ("oblique", 7600, 72),
    # the same hardening case at 5 kHz as generated: a 2.5 ms late clock (58 over the drag)
    # had been blamed where an undetermined hysteresis explains more (80)
    "hardening, 5 kHz": ("oblique", 7100, 4, {"sample_rate_hz": 5_000.0, "n_samples": 16_504}),
    # a hardening case at 5 kHz without the soft onset: the planar model's own discrepancy
    # read as a 1.8 cm lever arm, first
    "hardening, 5 kHz, no soft onset": ("oblique", 7100, 4, {"onset_m": 0.0,
                                                             "sample_rate_hz": 5_000.0,
                                                             "n_samples": 16_504}),
    # the drag case at 13 m/s, below the suites' 20-30: the car yaws half as fast, and the
    # planar model's own discrepancy read as a 4.4 cm lever arm that moved the model by only
    # 1.6 m/s^2; without it, a 5 ms late clock was next, where a soft onset past its bound
    # explains more
    "rolling resistance, 13 m/s": ("oblique", 7100, 2, {"speed_mps": 13.0}),
    # a hardening case at 11 deg, below the suites' 15-25, whose hardening starts past the
    # crush it reaches there: a 1.72 ms late clock, which fitted with the hysteresis falls
    # into its 1 ms tolerance, had been blamed
    "hardening never reached, 11 deg": ("oblique", 7500, 3, {"angle_deg": 11.0}),
    # the other drag case at 13 m/s: a rate damping (significant on the drag) came first
    # though it fitted the crash worse than the drag's fit it extends (0.451 against
    # 0.438 g); a soft onset fits it better
    "rolling resistance 7300/7, 13 m/s": ("oblique", 7300, 7, {"speed_mps": 13.0}),
    # a hysteresis case whose every significant extension (a hardening of Delta IC 203 first)
    # fits the crash worse than the baseline: the report had said nothing paid for itself
    "hysteresis, extensions fit the crash worse": ("oblique", 7100, 5),
}


#: the truth sidecars, read before they are deleted
truths: dict[str, dict] = {}


@pytest.fixture(scope="module")
def diagnosed(tmp_path_factory) -> dict[str, tuple]:
    out = {}
    for name, (suite, seed, index, *changes) in CASES.items():
        make = suites.oblique_case if suite == "oblique" else suites.frontal_case
        sc = make(seed, index)
        if changes:
            sc = dataclasses.replace(sc, **changes[0])
        bag = suites.write_suite([sc], Path(tmp_path_factory.mktemp("blind")))[0]
        truths[name] = json.loads(truth_path(bag).read_text())
        truth_path(bag).unlink()                 # the diagnosis must never need the truth
        out[name] = (sc, analyze_test(bag).report)
    return out


def _crash_phase(report: dict) -> list[str]:
    """Selected effects other than the background physics every suite case may carry."""
    return [e for e in report["diagnosis"]["selected"]
            if e not in ("rolling_resistance", "soft_onset")]


def _candidate(d: dict, name: str) -> dict:
    """The single-effect fit ``name`` in a report's diagnosis section."""
    return next(c for c in d["effects"] if c["name"] == name)


@pytest.mark.parametrize("name", list(CASES))
def test_no_selection_fits_worse_and_no_sensor_is_blamed_for_the_car(diagnosed, name):
    sc, rep = diagnosed[name]
    d = rep["diagnosis"]
    assert d["after"]["rmse_accel_g"] <= d["before"]["rmse_accel_g"] + 1e-12
    label = sc.case["label"]
    if label == "clean" or not fx.effect(label).is_sensor_effect:
        assert not any(fx.effect(e).is_sensor_effect for e in d["selected"]), d["selected"]


@pytest.mark.parametrize("name", ["clean, no geometry stated", "clean, no geometry stated, 2",
                                  "clean with a drag, no geometry stated", "frontal clean",
                                  "clean, no soft onset, no geometry stated",
                                  "clean, 4 ms before contact", "clean, long soft onset"])
def test_a_clean_test_selects_no_crash_phase_or_sensor_effect(diagnosed, name):
    sc, rep = diagnosed[name]
    assert sc.case["label"] == "clean"
    assert _crash_phase(rep) == []
    if sc.onset_m == 0.0:                    # then a soft onset found is an error too
        assert "soft_onset" not in rep["diagnosis"]["selected"]
    assert rep["diagnosis"]["baseline"] == ("planar_contact" if sc.model == "planar"
                                            else "kelvin")


def test_a_drag_after_the_crash_is_named_as_a_drag(diagnosed):
    _, rep = diagnosed["rolling resistance"]
    assert "rolling_resistance" in rep["diagnosis"]["selected"]
    assert _crash_phase(rep) == []
    assert "corrected_kinematics" not in rep["diagnosis"]


def test_a_slow_test_s_misfit_is_not_read_as_a_lever_arm_or_a_clock(diagnosed):
    _, rep = diagnosed["rolling resistance, 13 m/s"]
    d = rep["diagnosis"]
    assert "rolling_resistance" in d["selected"]
    assert _crash_phase(rep) == []
    lever = _candidate(d, "sensor_lever_arm")
    assert not lever["plausible"]
    assert any("moves the acceleration by" in m for m in lever["checks"]), lever["checks"]


def test_a_first_choice_that_fits_the_crash_worse_is_passed_over(diagnosed):
    _, rep = diagnosed["rolling resistance 7300/7, 13 m/s"]
    d = rep["diagnosis"]
    assert "rolling_resistance" in d["selected"]
    assert _crash_phase(rep) == []
    damping = _candidate(d, "rate_damping")
    drag = _candidate(d, "rolling_resistance")
    # it is significant and plausible: only its fit of the crash keeps it out
    assert damping["plausible"] and damping["delta_ic"] > drag["delta_ic"] + 5.0
    assert damping["rms_accel_cfc60_g"] > drag["rms_accel_cfc60_g"]


def test_what_fits_the_crash_worse_is_not_chosen_and_the_report_says_why(diagnosed):
    _, rep = diagnosed["hysteresis, extensions fit the crash worse"]
    d = rep["diagnosis"]
    assert d["selected"] == [] and d["after"] == d["before"]
    best = d["effects"][0]
    assert best["plausible"] and best["delta_ic"] > d["settings"]["ic_threshold"]
    assert best["rms_accel_cfc60_g"] > d["before"]["rmse_accel_g"]
    assert any(m.endswith("not chosen first") for m in best["checks"]), best["checks"]
    assert f"{best['name']} scores" in d["explanation"]
    assert "worse than the baseline" in d["explanation"]
    assert "pays for its parameters" not in d["explanation"]


def test_a_drag_in_a_long_record_is_not_taken_for_a_bias(diagnosed):
    _, rep = diagnosed["rolling resistance, 6 s record"]
    d = rep["diagnosis"]
    assert "rolling_resistance" in d["selected"]
    assert "accel_bias" not in d["selected"]
    bias = _candidate(d, "accel_bias")
    assert any("rest before contact does not show it" in m for m in bias["checks"])


def test_barrier_friction_is_found_first_near_its_truth(diagnosed):
    sc, rep = diagnosed["barrier friction"]
    d = rep["diagnosis"]
    assert _crash_phase(rep)[0] == "barrier_friction"
    mu = d["final_model"]["params"]["barrier_friction.mu"]
    assert mu == pytest.approx(sc.effects["barrier_friction"]["mu"], rel=0.25)
    assert d["after"]["rmse_accel_g"] < 0.5 * d["before"]["rmse_accel_g"]


def test_a_frontal_bias_is_found_and_its_kinematics_corrected(diagnosed):
    sc, rep = diagnosed["frontal bias"]
    d = rep["diagnosis"]
    assert _crash_phase(rep)[0] == "accel_bias"
    assert "rolling_resistance" in d["selected"]          # the drag stays beside it
    assert d["corrected_kinematics"]["corrected_for"] == ["accel_bias"]
    # the corrected impact speed is the scenario's (the bias drifts the record's)
    assert d["corrected_kinematics"]["impact_speed_mps"] == pytest.approx(sc.speed_mps,
                                                                          abs=0.05)


def test_an_early_clock_is_found_and_its_kinematics_corrected(diagnosed):
    """The baseline element, fitted from the stated contact, is distorted by a clock that
    is early: the clock's early starts are screened with the element following them (at
    the reference element they fit worse than none), and their fit stays early."""
    sc, rep = diagnosed["early clock, no soft onset"]
    d = rep["diagnosis"]
    true_s = sc.effects["time_offset"]["offset_s"]
    assert true_s < -0.002
    assert _crash_phase(rep)[:1] == ["time_offset"]
    assert d["final_model"]["params"]["time_offset.offset_s"] == pytest.approx(true_s,
                                                                                abs=0.5e-3)
    assert d["after"]["rmse_accel_g"] < 0.8 * d["before"]["rmse_accel_g"]
    # the clock moves the stated contact, and with it where the exit is read: corrected, the
    # exit angle is the generator's (the record's own is 0.3 degrees off)
    true_angle = truths["early clock, no soft onset"]["exit_angle_deg"]
    corrected = d["corrected_kinematics"]["planar"]["exit_angle_deg"]
    measured = rep["kinematics"]["planar"]["exit_angle_deg"]
    assert abs(corrected - true_angle) < 0.1 < abs(measured - true_angle)
