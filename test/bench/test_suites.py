"""Randomised suites: reproducible from the seed, labelled, every case a valid recorded test;
the bundled samples regenerate byte for byte."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import pytest

from crash_pipeline import read_test
from crash_pipeline.bench import suites
from crash_pipeline.bench.export import SCENARIOS, build_scenario, truth_path, write_synthetic
from crash_pipeline.bench.generate import generate

REPO = Path(__file__).resolve().parents[2]
GEOMETRY = {"yaw_inertia_kgm2", "vehicle_length_m", "vehicle_width_m", "cg_to_front_m"}


def test_suites_reproducible_and_prefix_stable() -> None:
    a, b = suites.oblique_suite(5, seed=11), suites.oblique_suite(5, seed=11)
    assert a == b
    assert suites.oblique_suite(3, seed=11) == a[:3]
    assert suites.oblique_suite(5, seed=12) != a
    assert suites.frontal_suite(4, seed=3) == suites.frontal_suite(4, seed=3)
    # the noise too: the same case generates the same channels
    x, y = generate(a[0]), generate(suites.oblique_case(11, 0))
    assert (x.accel1_mps2 == y.accel1_mps2).all() and json.dumps(x.truth) == json.dumps(y.truth)


@pytest.mark.parametrize("make, labels", [(suites.oblique_suite, suites.OBLIQUE_LABELS),
                                          (suites.frontal_suite, suites.FRONTAL_LABELS)])
def test_labels_balanced_and_ranges(make, labels) -> None:
    cases = make(2 * len(labels), seed=5)
    got = [sc.case["label"] for sc in cases]
    assert sorted(got[: len(labels)]) == sorted(labels)  # each label once per block
    assert sorted(got[len(labels):]) == sorted(labels)
    for sc in cases:
        label = sc.case["label"]
        assert label == "clean" or label in sc.effects
        # only the label and the stated background are present
        assert set(sc.effects) <= {label, *sc.case["background"]}
        if sc.model == "planar":
            assert 20.0 <= sc.speed_mps <= 30.0 and 15.0 <= sc.angle_deg <= 25.0
            assert 900.0 <= sc.mass_kg <= 1800.0
            if label != "barrier_friction":
                assert sc.planar.friction == 0.0  # clean means frictionless
        else:
            assert 6.0 <= sc.speed_mps <= 16.0 and 800.0 <= sc.mass_kg <= 2000.0
            assert "rolling_resistance" in sc.effects  # every frontal case rolls to rest
    geometry = [bool(sc.stated_geometry) for sc in cases]
    if make is suites.oblique_suite:
        assert any(geometry) and not all(geometry)


def test_oblique_geometry_scales_with_mass() -> None:
    cases = suites.oblique_suite(18, seed=1)
    light = [sc for sc in cases if sc.mass_kg < 1100]
    heavy = [sc for sc in cases if sc.mass_kg > 1600]
    assert light and heavy

    def mean_iz(group):
        return sum(s.yaw_inertia_kgm2 for s in group) / len(group)
    assert mean_iz(heavy) > 1.5 * mean_iz(light)
    span = [s.planar.points[0].x_m - s.planar.points[2].x_m for s in cases]  # ~ the length
    assert all(3.3 < x < 5.2 for x in span)
    for sc in cases:
        if sc.stated_geometry:  # stated = simulated, and a consistent body
            assert sc.stated_geometry["yaw_inertia_kgm2"] == sc.yaw_inertia_kgm2
            assert sc.stated_geometry["cg_to_front_m"] < sc.stated_geometry["vehicle_length_m"]


@pytest.mark.parametrize("make, n", [(suites.oblique_suite, len(suites.OBLIQUE_LABELS)),
                                     (suites.frontal_suite, len(suites.FRONTAL_LABELS))])
def test_every_case_is_a_valid_recorded_test(tmp_path: Path, make, n) -> None:
    cases = make(n, seed=2)
    bags = suites.write_suite(cases, tmp_path)
    for sc, bag in zip(cases, bags, strict=True):
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # no unknown key, nothing odd
            test = read_test(bag)
        p = test.params
        assert p.vehicle_mass_kg == sc.mass_kg and p.impact_speed_mps == sc.speed_mps
        assert p.contact_time_s == sc.contact_time_s
        truth = json.loads(truth_path(bag).read_text())
        assert truth["case"]["label"] == sc.case["label"]
        assert set(truth["effects"]) == set(sc.effects)
        params_text = bag.with_name(bag.name + ".params.yaml").read_text()
        assert all((k in params_text) == bool(sc.stated_geometry) for k in GEOMETRY)
        full_scale = sc.sensors.accel_full_scale_mps2
        assert abs(test.accel1_mps2).max() < full_scale - 1.0  # the range fits: no clipping


def test_suite_cases_by_name() -> None:
    assert "oblique_random:4" in SCENARIOS and "frontal_random:4:2" in SCENARIOS
    assert "oblique_random:x" not in SCENARIOS and "frontal_random:1:2:3" not in SCENARIOS
    assert "pole_35kmh" in SCENARIOS and "nothing" not in SCENARIOS
    assert build_scenario("frontal_random:4:2") == suites.frontal_case(4, 2)
    assert build_scenario("oblique_random:4") == suites.oblique_case(4, 0)
    assert "oblique_random:4" not in list(SCENARIOS)  # listing shows the fixed names


@pytest.mark.parametrize("name", ["pole_35kmh", "oblique_104kmh_20deg"])
def test_sample_bags_regenerate_identically(tmp_path: Path, name: str) -> None:
    bag = write_synthetic(name, tmp_path / name)
    committed = REPO / "bags" / name
    for rel in (f"{name}.mcap", "metadata.yaml"):
        assert (bag / rel).read_bytes() == (committed / rel).read_bytes()
    params = f"{name}.params.yaml"
    assert (tmp_path / params).read_bytes() == (REPO / "bags" / params).read_bytes()
    # the physics of the truth too (its labels may have grown)
    new, old = (json.loads(p.read_text()) for p in (truth_path(bag), truth_path(committed)))
    for key in ("max_crush_m", "t_max_crush_s", "delta_v_mps", "rebound_speed_mps",
                "kinematics"):
        assert new[key] == old[key]


def test_the_clean_oblique_suite_is_clean_cases_of_the_suite() -> None:
    cases = suites.oblique_clean_suite(3, 11)
    assert [c.case["label"] for c in cases] == ["clean"] * 3
    assert len({c.test_id for c in cases}) == 3
    for c in cases:     # each is the suite's own case of that index
        assert c == suites.oblique_case(11, c.case["index"])
