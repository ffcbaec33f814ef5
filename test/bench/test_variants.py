"""The input variants of the bench (``crash_pipeline.bench.variants``) change what the record
looks like, not the physics: rate, approach and length as asked, the same truth."""

from __future__ import annotations

import numpy as np
import pytest

from crash_pipeline.bench import suites
from crash_pipeline.bench.generate import generate
from crash_pipeline.bench.variants import VARIANTS, mirrored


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
