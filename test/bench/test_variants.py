"""The input variants of the bench (``crash_pipeline.bench.variants``) change what the record
looks like, not the physics: rate, approach and length as asked, the same truth. The physics
variants change the crash as they say, and nothing of the record's form."""

from __future__ import annotations

import numpy as np
import pytest

from crash_pipeline.bench import suites
from crash_pipeline.bench.generate import generate
from crash_pipeline.bench.variants import PHYSICS_VARIANTS, VARIANTS, mirrored


@pytest.fixture(scope="module")
def case():
    sc = suites.oblique_case(7100, 6)
    return sc, generate(sc)


@pytest.mark.parametrize("name, rate, duration, contact", [
    ("rate_20khz", 20_000.0, None, None), ("rate_5khz", 5_000.0, None, None),
    ("short_approach", None, None, 0.004), ("long_record", None, 6.0, None)])
def test_a_variant_changes_the_record_not_the_physics(case, name, rate, duration, contact):
    sc, base = case
    t = VARIANTS[name](sc)
    assert t.sample_rate_hz == (rate or sc.sample_rate_hz)
    n = t.t_s.size
    assert n / t.sample_rate_hz == pytest.approx(duration or sc.n_samples / sc.sample_rate_hz,
                                                 rel=1e-6)
    assert t.params["contact_time_s"] == pytest.approx(contact or sc.contact_time_s)
    # the same car in the same crash: exit speed and angle as the case's own
    assert t.truth["exit_speed_mps"] == pytest.approx(base.truth["exit_speed_mps"], rel=2e-3)
    assert t.truth["exit_angle_deg"] == pytest.approx(base.truth["exit_angle_deg"], abs=0.05)


def test_the_mirror_image_flips_y_and_the_yaw_rate(case):
    _, t = case
    before = np.array(t.accel1_mps2)
    m = mirrored(t)
    assert m.params["impact_angle_deg"] == -t.params["impact_angle_deg"]
    assert np.array_equal(m.accel1_mps2[:, 0], t.accel1_mps2[:, 0])
    assert np.array_equal(m.accel1_mps2[:, 1], -t.accel1_mps2[:, 1])
    assert np.array_equal(m.accel2_mps2[:, 2], t.accel2_mps2[:, 2])
    g, gm = np.reshape(t.gyro_radps, (t.t_s.size, 3)), np.reshape(m.gyro_radps, (t.t_s.size, 3))
    assert np.array_equal(gm[:, 2], -g[:, 2]) and np.array_equal(gm[:, 1], g[:, 1])
    assert m.params["sensor1_position_m"][1] == -t.params["sensor1_position_m"][1]
    assert np.array_equal(t.accel1_mps2, before)                 # the original is untouched


@pytest.mark.parametrize("name, speed, angle, mass", [
    ("slow_13mps", 13.0, None, None), ("fast_36mps", 36.0, None, None),
    ("shallow_11deg", None, 11.0, None), ("steep_32deg", None, 32.0, None),
    ("heavy_x1.6", None, None, 1.6)])
def test_a_physics_variant_changes_the_crash_as_it_says(case, name, speed, angle, mass):
    sc, base = case
    t = PHYSICS_VARIANTS[name](sc)
    assert t.params["impact_speed_mps"] == pytest.approx(speed or sc.speed_mps)
    assert t.params["impact_angle_deg"] == pytest.approx(angle or sc.angle_deg)
    assert t.params["vehicle_mass_kg"] == pytest.approx((mass or 1.0) * sc.mass_kg)
    if "yaw_inertia_kgm2" in sc.stated_geometry:
        assert t.params["yaw_inertia_kgm2"] == pytest.approx(
            (mass or 1.0) * sc.stated_geometry["yaw_inertia_kgm2"], abs=5.0)
    assert t.truth["impact_speed_mps"] == pytest.approx(speed or sc.speed_mps)
    # the record's form stays the case's own
    assert t.sample_rate_hz == sc.sample_rate_hz and t.t_s.size == base.t_s.size
    assert t.params["contact_time_s"] == pytest.approx(sc.contact_time_s)
    # and the crash changed: a slower car leaves slower, a heavier one takes longer to redirect
    if speed is not None:
        assert (t.truth["exit_speed_mps"] - base.truth["exit_speed_mps"]) * (
            speed - sc.speed_mps) > 0.0
    else:
        assert t.truth["exit_angle_deg"] != pytest.approx(base.truth["exit_angle_deg"],
                                                          abs=1e-3)
