"""EN 12767:2007 classification (core.en12767) against hand-read cases of Tables 2 and 3.

The expected categories and levels are written out by hand from the standard's tables, not read
from the module's constants, so a wrong table entry in the module fails here.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from crash_pipeline.core.en12767 import en12767_report
from crash_pipeline.errors import CrashInputError

BAGS = Path(__file__).resolve().parents[2] / "bags"


def _mps(kmh: float) -> float:
    return kmh / 3.6


def _report(impact_kmh: float, exit_kmh: float, asi: float, thiv_kmh: float | None) -> dict:
    return en12767_report(_mps(impact_kmh), _mps(exit_kmh), asi, thiv_kmh)


# --------------------------------------------------------------- Table 2: energy absorption

@pytest.mark.parametrize(("speed_class", "exit_kmh", "category"), [
    # 50 km/h: HE ve = 0, LE 0 < ve <= 5, NE 5 < ve <= 50
    (50, 0.0, "HE"), (50, 0.01, "LE"), (50, 5.0, "LE"), (50, 5.01, "NE"), (50, 50.0, "NE"),
    # 70 km/h: HE 0 <= ve <= 5, LE 5 < ve <= 30, NE 30 < ve <= 70
    (70, 0.0, "HE"), (70, 5.0, "HE"), (70, 5.01, "LE"), (70, 30.0, "LE"), (70, 30.01, "NE"),
    (70, 70.0, "NE"),
    # 100 km/h: HE 0 <= ve <= 50, LE 50 < ve <= 70, NE 70 < ve <= 100
    (100, 0.0, "HE"), (100, 50.0, "HE"), (100, 50.01, "LE"), (100, 70.0, "LE"),
    (100, 70.01, "NE"), (100, 100.0, "NE"),
])
def test_energy_absorption_category_at_every_bound(speed_class, exit_kmh, category):
    r = _report(speed_class, exit_kmh, 0.5, 10.0)
    assert r["test"] == f"speed_class_{speed_class}"
    assert r["energy_absorption"] == category
    assert r["exit_speed_kmh"] == pytest.approx(exit_kmh, abs=1e-3)
    assert r["low_speed_requirement_met"] is None


def test_exit_speed_above_the_nominal_speed_is_ne_with_a_note():
    # 54 km/h is within +10 % of 50; an exit speed of 52 km/h is above NE's bound of 50
    r = _report(54.0, 52.0, 0.5, 10.0)
    assert r["test"] == "speed_class_50" and r["energy_absorption"] == "NE"
    assert any("above" in n and "NE" in n for n in r["notes"])


def test_near_stop_at_50_kmh_is_le_with_a_drift_note():
    r = _report(50.0, 0.5, 0.5, 10.0)
    assert r["energy_absorption"] == "LE"
    assert any("drift" in n for n in r["notes"])


def test_rebound_exit_speed_is_taken_by_its_magnitude():
    r = en12767_report(_mps(70.0), -1.0, 0.5, 10.0)
    assert r["exit_speed_kmh"] == pytest.approx(3.6)
    assert r["energy_absorption"] == "HE"   # 3.6 km/h <= 5 km/h at 70 km/h
    assert any("backward" in n for n in r["notes"])


# ---------------------------------------------------------- Table 3: occupant safety level

# (ASI, THIV km/h, expected level): each level's limits exactly (pass) and just above in ASI
# and in THIV (the next lower level, "none" past level 1)
HE_LE_CASES = [
    (1.0, 27.0, 3), (1.001, 27.0, 2), (1.0, 27.01, 2),
    (1.2, 33.0, 2), (1.201, 33.0, 1), (1.2, 33.01, 1),
    (1.4, 44.0, 1), (1.401, 44.0, "none"), (1.4, 44.01, "none"),
    (0.5, 40.0, 1),            # ASI of level 3, THIV of level 1 only
]
NE_CASES = [
    (0.6, 11.0, 3), (0.601, 11.0, 2), (0.6, 11.01, 2),
    (1.0, 27.0, 2), (1.001, 27.0, 1), (1.0, 27.01, 1),
    (1.2, 33.0, 1), (1.201, 33.0, "none"), (1.2, 33.01, "none"),
    (0.3, 30.0, 1),
]
# (ASI max, THIV max) of each level, by hand from Table 3
HE_LE_LIMITS = {3: (1.0, 27.0), 2: (1.2, 33.0), 1: (1.4, 44.0)}
NE_LIMITS = {3: (0.6, 11.0), 2: (1.0, 27.0), 1: (1.2, 33.0)}
# an exit speed giving each category in the 70 km/h class
EXIT_70 = {"HE": 2.0, "LE": 20.0, "NE": 50.0}


@pytest.mark.parametrize("category", ["HE", "LE", "NE"])
@pytest.mark.parametrize("speed_class", [50, 70, 100])
def test_occupant_safety_level_at_every_limit(category, speed_class):
    exit_kmh = {50: {"HE": 0.0, "LE": 3.0, "NE": 30.0}, 70: EXIT_70,
                100: {"HE": 40.0, "LE": 60.0, "NE": 90.0}}[speed_class][category]
    cases, limits = (NE_CASES, NE_LIMITS) if category == "NE" else (HE_LE_CASES, HE_LE_LIMITS)
    for asi, thiv, level in cases:
        r = _report(speed_class, exit_kmh, asi, thiv)
        assert r["energy_absorption"] == category
        assert r["occupant_safety_level"] == level, (asi, thiv)
        decided = limits[1] if level == "none" else limits[level]
        assert (r["limits"]["asi_max"], r["limits"]["thiv_max_kmh"]) == decided
        assert r["limits"]["level"] == (1 if level == "none" else level)
        if level == "none":
            assert any("level 4" in n for n in r["notes"])


def test_thiv_none_gives_no_level_unless_the_asi_alone_fails():
    r = _report(70.0, EXIT_70["HE"], 0.8, None)
    assert r["occupant_safety_level"] is None
    assert any("cannot be derived" in n for n in r["notes"])
    # ASI 1.5 > 1.4, level 1's ASI limit of HE: no THIV can make it pass
    r = _report(70.0, EXIT_70["HE"], 1.5, None)
    assert r["occupant_safety_level"] == "none"


# ------------------------------------------------------------------- low-speed test, 35 km/h

@pytest.mark.parametrize(("asi", "thiv", "met"), [
    (1.0, 27.0, True), (0.4, 10.0, True), (1.001, 27.0, False), (1.0, 27.01, False),
    (1.7, 40.0, False),
])
def test_low_speed_requirement(asi, thiv, met):
    r = _report(35.0, 3.0, asi, thiv)
    assert r["test"] == "low_speed_35"
    assert r["low_speed_requirement_met"] is met
    assert r["energy_absorption"] is None and r["occupant_safety_level"] is None
    assert (r["limits"]["asi_max"], r["limits"]["thiv_max_kmh"]) == (1.0, 27.0)


def test_low_speed_with_thiv_none():
    r = _report(35.0, 3.0, 0.9, None)
    assert r["low_speed_requirement_met"] is None
    assert any("cannot be decided" in n for n in r["notes"])
    assert _report(35.0, 3.0, 1.1, None)["low_speed_requirement_met"] is False


# ------------------------------------------------------------------ test speed and tolerance

@pytest.mark.parametrize(("impact_kmh", "test"), [
    # nominal − 3 % and nominal + 10 % are accepted, a little beyond is not
    (35.0 * 0.97, "low_speed_35"), (35.0 * 0.97 - 0.01, None),
    (35.0 * 1.10, "low_speed_35"), (35.0 * 1.10 + 0.01, None),
    (48.5, "speed_class_50"), (48.49, None), (55.0, "speed_class_50"), (55.01, None),
    (67.9, "speed_class_70"), (67.89, None), (77.0, "speed_class_70"), (77.01, None),
    (97.0, "speed_class_100"), (96.99, None), (110.0, "speed_class_100"), (110.01, None),
])
def test_impact_speed_tolerance(impact_kmh, test):
    assert _report(impact_kmh, 0.0, 0.5, 10.0)["test"] == test


def test_no_test_speed_gives_no_classification():
    r = _report(42.0, 10.0, 0.5, 10.0)
    assert r["test"] is None
    assert r["energy_absorption"] is None and r["occupant_safety_level"] is None
    assert r["low_speed_requirement_met"] is None and r["limits"] is None
    assert r["impact_speed_kmh"] == pytest.approx(42.0)
    assert any("no EN 12767 test speed" in n for n in r["notes"])


def test_every_report_says_where_the_exit_speed_differs_from_the_standard():
    assert any("12 m" in n for n in _report(70.0, 10.0, 0.5, 10.0)["notes"])


@pytest.mark.parametrize("args", [
    (0.0, 1.0, 0.5, 10.0), (float("nan"), 1.0, 0.5, 10.0), (10.0, float("inf"), 0.5, 10.0),
    (10.0, 1.0, -0.1, 10.0), (10.0, 1.0, 0.5, -1.0),
])
def test_bad_input_is_a_crash_input_error(args):
    with pytest.raises(CrashInputError, match="en12767"):
        en12767_report(*args)


# ------------------------------------------------------------------ the pole sample report

@pytest.fixture(scope="module")
def pole_report() -> dict:
    from crash_pipeline.workflow.analyze import analyze_test

    return analyze_test(BAGS / "pole_35kmh", diagnose=False).report


def test_pole_sample_report_carries_the_low_speed_result(pole_report):
    sev = pole_report["severity"]
    e = sev["en12767"]
    assert e["test"] == "low_speed_35"
    thiv = sev["thiv_kmh"]
    expected = sev["asi_2010"] <= 1.0 and thiv is not None and thiv <= 27.0
    assert e["low_speed_requirement_met"] is expected
    kin = pole_report["kinematics"]
    assert e["impact_speed_kmh"] == pytest.approx(kin["impact_speed_mps"] * 3.6, abs=1e-3)
    assert e["exit_speed_kmh"] == pytest.approx(kin["planar"]["exit_speed_mps"] * 3.6, abs=1e-3)
    assert "not computed" not in sev["definitions"]["en12767"]
