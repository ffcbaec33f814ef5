"""The two-accelerometer check against rigid-body kinematics and against the bench's truth."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from crash_pipeline.core.sensor_agreement import AGREEMENT_TOLERANCE_M, sensor_agreement


def _rigid_body(position_error_m, rotate: bool = True):
    """Two accelerometers on a rigid body that yaws (closed form), the first stated
    ``position_error_m`` away from where it is."""
    fs = 10_000.0
    t = np.arange(-0.05, 0.3, 1.0 / fs)
    s = np.clip(t / 0.1, 0.0, None)
    amp = 4.0 if rotate else 0.0
    # yaw rate (rad/s), smooth from contact on (as a filtered record is), and its derivative
    w = amp * s * s * np.exp(2.0 * (1.0 - s))
    wd = amp * np.exp(2.0 * (1.0 - s)) * (2.0 * s - 2.0 * s * s) / 0.1
    a_cg = np.column_stack([-150.0 * np.sin(np.pi * s) * (s < 1), 60.0 * np.exp(-s) * (t > 0)])
    p1, p2 = np.array([0.4, 0.3]), np.array([-0.2, -0.35])

    def at(p):
        return a_cg + np.column_stack([-wd * p[1] - w * w * p[0], wd * p[0] - w * w * p[1]])

    a1, a2 = at(p1) + [0.3, -0.2], at(p2) + [-0.1, 0.05]   # and each its own bias
    stated1 = (*(p1 + position_error_m), 0.0)
    return t, a1, a2, w, stated1, (*p2, 0.0), fs


@pytest.mark.parametrize("error", [(0.0, 0.0), (0.12, -0.05), (-0.3, 0.2)])
def test_a_position_error_is_measured_from_the_difference(error):
    t, a1, a2, w, s1, s2, fs = _rigid_body(np.array(error))
    got = sensor_agreement(t, a1, a2, w, s1, s2, 0.0, 0.25, fs)
    # measured minus stated: the stated position is `error` off, so the reading is -error
    np.testing.assert_allclose(got.relative_offset_m, -np.array(error), atol=2e-4)
    assert got.consistent == (np.hypot(*error) < AGREEMENT_TOLERANCE_M)


def test_no_rotation_measures_nothing():
    t, a1, a2, w, s1, s2, fs = _rigid_body(np.array([0.2, 0.0]), rotate=False)
    assert sensor_agreement(t, a1, a2, w, s1, s2, 0.0, 0.25, fs) is None


@pytest.mark.parametrize("seed,index", [(7300, 0), (7300, 5)])
def test_report_reads_the_bench_sensors_true_positions(tmp_path, seed, index):
    """SYNTHETIC oblique tests: a displaced pair of sensors (7300/0) and a clean test (7300/5);
    the report's reading against the generator's true positions."""
    from crash_pipeline.bench import suites
    from crash_pipeline.bench.export import truth_path
    from crash_pipeline.workflow.analyze import analyze_test

    sc = suites.oblique_case(seed, index)
    bag = suites.write_suite([sc], tmp_path)[0]
    truth = json.loads(Path(truth_path(bag)).read_text())
    got = analyze_test(bag, diagnose=False).report["kinematics"]["sensor_agreement"]
    true = (np.subtract(truth["sensor1_position_true_m"], truth["sensor2_position_true_m"])
            - np.subtract(sc.sensor1_position_m, sc.sensor2_position_m))[:2]
    np.testing.assert_allclose(got["relative_offset_m"], true, atol=0.02)
    assert got["consistent"] == (np.hypot(*true) < AGREEMENT_TOLERANCE_M)
