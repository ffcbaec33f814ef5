"""A test and its mirror image give the same diagnosis: an independent check of the planar
path for a barrier on the car's right (a negative impact angle), which the bench's oblique
generator does not make (it puts the barrier on the left).

The mirror of a recorded test in the vehicle's x-z plane (``bench.variants.mirrored``): y -> -y
for the accelerations and the sensor positions, the yaw rate (a pseudo-vector's z component)
changes sign, and so does the impact angle. The physics is the same, so every figure must
be: the selection, the fits, the exit speed and the exit angle (measured from the barrier
face, whichever side it is on); a lever arm's y changes sign with the sensor positions.
"""

from __future__ import annotations

import pytest

from crash_pipeline.bench import suites
from crash_pipeline.bench.export import truth_path, write_synthetic_test
from crash_pipeline.bench.generate import generate
from crash_pipeline.bench.variants import mirrored
from crash_pipeline.workflow.analyze import analyze_test


@pytest.fixture(scope="module")
def reports(tmp_path_factory):
    test = generate(suites.oblique_case(7100, 0))           # a lever arm, found (blind suite)
    out = {}
    for side, t in (("left", test), ("right", mirrored(test))):
        bag = write_synthetic_test(t, tmp_path_factory.mktemp(side) / "test")
        truth_path(bag).unlink()
        out[side] = analyze_test(bag).report
    assert out["left"]["impact_angle_deg"] == -out["right"]["impact_angle_deg"] > 0.0
    return out


def test_the_mirror_image_is_diagnosed_alike(reports):
    left, right = reports["left"]["diagnosis"], reports["right"]["diagnosis"]
    assert left["baseline"] == right["baseline"] == "planar_contact"
    assert left["selected"] == right["selected"] == ["sensor_lever_arm"]
    for key in ("before", "after"):
        assert right[key]["rmse_accel_g"] == pytest.approx(left[key]["rmse_accel_g"],
                                                           rel=1e-9)
    lp, rp = left["final_model"]["params"], right["final_model"]["params"]
    assert rp["k_n_per_m"] == pytest.approx(lp["k_n_per_m"], rel=1e-9)
    assert rp["sensor_lever_arm.offset_x_m"] == pytest.approx(
        lp["sensor_lever_arm.offset_x_m"], rel=1e-9)
    assert rp["sensor_lever_arm.offset_y_m"] == pytest.approx(
        -lp["sensor_lever_arm.offset_y_m"], rel=1e-9)
    assert abs(lp["sensor_lever_arm.offset_y_m"]) > 0.1


def test_the_mirror_image_has_the_same_exit(reports):
    for block in ("kinematics", "corrected"):
        def planar(rep, block=block):
            src = rep["kinematics"] if block == "kinematics" else \
                rep["diagnosis"]["corrected_kinematics"]
            return src["planar"]
        lk, rk = planar(reports["left"]), planar(reports["right"])
        assert rk["exit_speed_mps"] == pytest.approx(lk["exit_speed_mps"], rel=1e-9)
        assert rk["exit_angle_deg"] == pytest.approx(lk["exit_angle_deg"], abs=1e-9)
        assert lk["exit_angle_deg"] < 0.0               # away from the barrier face
