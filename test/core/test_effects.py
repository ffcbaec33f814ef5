"""Tests of crash_pipeline.core.effects against independent truths.

Truths: the Kelvin closed form (models.kelvin_closed_form), the bench generator's force laws
simulated with ideal sensors (its own RK4 at 20 us steps, a separate implementation), and the
defining identities of the measurement effects.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from crash_pipeline.bench import scenarios
from crash_pipeline.bench.sensors import SensorModel
from crash_pipeline.core import effects as fx
from crash_pipeline.core.models import kelvin_closed_form
from crash_pipeline.errors import CrashInputError

G = 9.80665
M, V0, K, C = 873.0, 9.833, 3.5e5, 7000.0
T = np.arange(-200, 4000) / 1e4          # 10 kHz, contact on a sample


def test_no_effect_is_the_kelvin_closed_form():
    r = fx.simulate(T, M, V0, K, C)
    cf = kelvin_closed_form(T, K, C, M, V0)
    assert np.max(np.abs(r.crush_m - cf.crush_m)) < 1e-5
    assert np.max(np.abs(r.velocity_mps - cf.velocity_mps)) < 1e-4
    near_sep = np.abs(T - cf.t_separation_s) < 1e-3           # kink: linear interpolation
    # linear interpolation between 0.5 ms RK4 steps: ~h^2/8 |a''|, a few mm/s^2
    assert np.max(np.abs(r.accel_mps2 - cf.accel_mps2)[~near_sep]) < 5e-3
    assert r.max_crush_m == pytest.approx(cf.max_crush_m, abs=1e-5)
    assert r.t_max_crush_s == pytest.approx(cf.t_max_crush_s, abs=5e-4)
    assert r.separation_velocity_mps == pytest.approx(cf.separation_velocity_mps, abs=1e-3)
    assert np.all(r.accel_mps2[T < 0] == 0.0) and np.all(r.crush_m[T < 0] == 0.0)


GEN_CASES = [
    ("hysteresis", {"unload_stiffness_n_per_m": 3.5e6, "exponent": 1.5}),
    ("stiffness_hardening", {"crush_m": 0.2, "k2_n_per_m": 3.5e5}),
    ("rate_damping", {"c2_ns2_per_m2": 300.0}),
    ("second_mass", {}),
]


@pytest.mark.parametrize(("name", "params"), GEN_CASES, ids=[c[0] for c in GEN_CASES])
def test_force_effects_match_the_bench_generator(name, params):
    base = dataclasses.replace(scenarios.kelvin_clean(), sensors=SensorModel.ideal())
    sc = scenarios.with_effect(base, name, **params)
    truth = scenarios.generate(sc).truth
    p = dict(sc.effects[name])
    if name == "second_mass":
        p.pop("barrier_unload_stiffness_n_per_m")   # fixed 10 x barrier k in the model
    if name == "stiffness_hardening":
        p = {"crush_m": p["crush_m"], "k2_n_per_m": p["k2_n_per_m"]}
    r = fx.simulate(T, M, V0, K, C, {name: p})
    tk = np.array(truth["kinematics"]["t_s"]) - truth["contact_time_s"]
    ax = np.array(truth["kinematics"]["ax_body_mps2"])
    sel = (tk >= 0.0) & (tk <= 0.39)
    err = np.abs(np.interp(tk[sel], T, r.accel_mps2) - ax[sel])
    assert np.max(err) < 0.01 * G
    assert r.max_crush_m == pytest.approx(truth["max_crush_m"], abs=2e-4)


def test_permanent_set_form_equals_unload_stiffness_form():
    ku, n = 3.5e6, 1.5
    r1 = fx.simulate(T, M, V0, K, C, {"hysteresis": {"unload_stiffness_n_per_m": ku,
                                                     "exponent": n}})
    xm = r1.max_crush_m
    phi = 1.0 - n * K * xm / (ku * xm)       # x_m - x_p = n F_m / k_u, F_m = k x_m
    r2 = fx.simulate(T, M, V0, K, C, {"hysteresis": {"permanent_set_ratio": phi,
                                                     "exponent": n}})
    assert np.max(np.abs(r1.accel_mps2 - r2.accel_mps2)) < 0.05
    # plastic unloading: far lower rebound than the elastic Kelvin spring
    r0 = fx.simulate(T, M, V0, K, C)
    assert -r2.separation_velocity_mps < 0.5 * -r0.separation_velocity_mps


@pytest.mark.parametrize("name", fx.EFFECTS)
def test_neutral_parameters_give_back_the_baseline(name):
    specs = fx.param_specs(name, k_n_per_m=K, c_ns_per_m=C, mass_kg=M, v0_mps=V0,
                           max_crush_m=0.37)
    for s in specs:
        assert s.lower <= s.start <= s.upper
    if name == "second_mass":   # neutral = no engine mass, below the identifiable range
        assert [s.neutral for s in specs if s.name == "mass_kg"] == [0.0]
        return
    for s in specs:
        assert s.lower <= s.neutral <= s.upper
    neutral = {s.name: s.neutral for s in specs}
    yaw = np.zeros_like(T) if name == "sensor_lever_arm" else None
    r = fx.simulate(T, M, V0, K, C, {name: neutral}, yaw_rate_radps=yaw)
    r0 = fx.simulate(T, M, V0, K, C)
    assert np.max(np.abs(r.accel_mps2 - r0.accel_mps2)) < 1e-9


def test_time_offset_shifts_and_is_continuous_in_tau():
    tau = 0.0023                                   # between samples
    r = fx.simulate(T, M, V0, K, C, {"time_offset": {"offset_s": tau}})
    cf = kelvin_closed_form(T - tau, K, C, M, V0)
    inside = (T > tau + 2e-4) & (T < 0.12)
    assert np.max(np.abs(r.accel_mps2 - cf.accel_mps2)[inside]) < 5e-3
    assert np.all(r.accel_mps2[T < tau - 1e-4] == 0.0)
    # the contact step is smeared over one interval: outputs move continuously with tau
    a1 = fx.simulate(T, M, V0, K, C, {"time_offset": {"offset_s": 0.00229999}}).accel_mps2
    a2 = fx.simulate(T, M, V0, K, C, {"time_offset": {"offset_s": 0.00230001}}).accel_mps2
    assert np.max(np.abs(a1 - a2)) < 0.01


def test_accel_bias_offsets_everything_and_the_velocity_drifts():
    b = 0.4
    r = fx.simulate(T, M, V0, K, C, {"accel_bias": {"bias_x_mps2": b}})
    r0 = fx.simulate(T, M, V0, K, C)
    assert np.allclose(r.accel_mps2 - r0.accel_mps2, b)
    assert np.allclose(r.accel_cg_mps2, r0.accel_cg_mps2)
    drift = r.velocity_meas_mps - r0.velocity_meas_mps
    assert drift[-1] == pytest.approx(b * T[-1], rel=1e-6)


def test_sensor_lever_arm_adds_yaw_terms_and_needs_the_yaw_rate():
    r_yaw = 0.8 * np.sin(2 * np.pi * 2.0 * np.clip(T, 0, None))
    rd = np.gradient(r_yaw, T)
    p = {"offset_x_m": 0.3, "offset_y_m": -0.2}
    r = fx.simulate(T, M, V0, K, C, {"sensor_lever_arm": p}, yaw_rate_radps=r_yaw)
    r0 = fx.simulate(T, M, V0, K, C)
    expect = -rd * p["offset_y_m"] - r_yaw ** 2 * p["offset_x_m"]
    assert np.allclose(r.accel_mps2 - r0.accel_mps2, expect)
    with pytest.raises(CrashInputError, match="yaw"):
        fx.simulate(T, M, V0, K, C, {"sensor_lever_arm": p})


def test_second_mass_rings_after_separation_at_the_mount_frequency():
    p = {"mass_kg": 120.0, "k_n_per_m": 1.0e6, "gap_m": 0.25, "barrier_k_n_per_m": 1.5e6}
    r = fx.simulate(np.arange(0, 8000) / 1e4, M, V0, K, C, {"second_mass": p})
    tail = r.accel_mps2[r.t_s > 0.3]
    zc = np.count_nonzero(np.diff(np.sign(tail)) != 0)
    m1, m2 = M - 120.0, 120.0
    f = math.sqrt(1.0e6 * (1 / m1 + 1 / m2)) / (2 * math.pi)
    assert zc / 2 / (r.t_s[-1] - 0.3) == pytest.approx(f, rel=0.1)


def test_bad_input_is_refused():
    with pytest.raises(CrashInputError):
        fx.simulate(T, M, V0, K, C, {"warp_drive": {}})
    with pytest.raises(CrashInputError):
        fx.simulate(T[::-1], M, V0, K, C)
    with pytest.raises(CrashInputError):
        fx.param_specs("nope", k_n_per_m=K, c_ns_per_m=C, mass_kg=M, v0_mps=V0,
                       max_crush_m=0.3)


def test_a_lever_arm_within_the_mounting_tolerance_is_not_a_finding():
    lever = fx.effect("sensor_lever_arm")
    sc = fx.scale(K, C, M, V0, 0.5, "kelvin")
    assert lever.physics_checks({"offset_x_m": 0.004, "offset_y_m": -0.003}, sc)[0][1] is True
    assert lever.physics_checks({"offset_x_m": 0.03, "offset_y_m": 0.0}, sc) == []


def test_a_lever_arm_at_the_planar_model_s_own_discrepancy_is_not_a_finding():
    from crash_pipeline.core.effects.sensor_lever_arm import PLANAR_DISCREPANCY_M

    lever = fx.effect("sensor_lever_arm")
    arm = {"offset_x_m": 0.0152, "offset_y_m": -0.009}          # 1.8 cm (5 kHz 7100/4)
    planar = fx.scale(K, C, M, V0, 0.5, "planar_contact")
    assert lever.physics_checks(arm, planar)[0][1] is True
    assert lever.physics_checks(arm, fx.scale(K, C, M, V0, 0.5, "kelvin")) == []
    assert lever.physics_checks({"offset_x_m": PLANAR_DISCREPANCY_M * 1.01, "offset_y_m": 0.0},
                                planar) == []


def test_a_sensor_error_must_clear_its_tolerance_by_more_than_its_standard_error():
    # the clean oblique test 7700/36 without the generator's soft onset: a lever arm of
    # 1.18 cm (x 0.89 +- 0.40, y 0.78 +- 0.15 cm) against a 1 cm mounting tolerance
    lever = fx.effect("sensor_lever_arm")
    arm = {"offset_x_m": 0.0089, "offset_y_m": 0.0078}
    why = lever.tolerance_check(arm, {"offset_x_m": 0.0040, "offset_y_m": 0.0015})
    assert why is not None and "1.2 ± 0.3 cm" in why
    assert lever.tolerance_check(arm, {"offset_x_m": 0.0005, "offset_y_m": 0.0005}) is None
    # far beyond the tolerance, a large error does not matter; within it, the physics
    # check says so (above), not this one
    assert lever.tolerance_check({"offset_x_m": 0.05, "offset_y_m": 0.0},
                                 {"offset_x_m": 0.03, "offset_y_m": 0.03}) is None
    assert lever.tolerance_check({"offset_x_m": 0.005, "offset_y_m": 0.0},
                                 {"offset_x_m": 0.01, "offset_y_m": 0.01}) is None
    clock = fx.effect("time_offset")
    assert clock.tolerance_check({"offset_s": 0.00106}, {"offset_s": 0.0002}) is not None
    assert clock.tolerance_check({"offset_s": -0.003}, {"offset_s": 0.0002}) is None
    assert clock.tolerance_check({"offset_s": 0.0012}, {}) is not None   # undetermined


def test_an_offset_too_small_to_move_the_velocity_is_not_a_finding():
    bias = fx.effect("accel_bias")
    sc = fx.scale(K, C, M, V0, 0.5, "planar_contact")
    assert bias.physics_checks({"bias_x_mps2": 0.014, "bias_y_mps2": 0.022}, sc)[0][1] is True
    assert bias.physics_checks({"bias_x_mps2": 0.15, "bias_y_mps2": 0.0}, sc) == []


def test_a_friction_below_the_planar_model_s_own_discrepancy_is_not_a_finding():
    from crash_pipeline.core.effects.barrier_friction import MIN_FRICTION_MU
    from crash_pipeline.core.models.planar_contact import (
        PlanarVehicle,
        simulate_planar_contact,
    )

    friction = fx.effect("barrier_friction")
    sc = fx.scale(K, C, M, V0, 0.5, "planar_contact")
    assert friction.physics_checks({"mu": 0.06}, sc)[0][1] is True
    assert friction.physics_checks({"mu": 0.2}, sc) == []
    # what the floor is not: a transverse sensitivity at ISO 6487's 5 % limit, with the worst
    # signs, reads as a friction far below it (least-squares projection of the cross-axis
    # error onto the response to mu, at 20 deg and 25 m/s)
    car = PlanarVehicle(1200.0, 1900.0, 4.2, 1.7, 1.8, rear_stiffness_ratio=0.6)
    t = np.arange(0, 2500) / 1e4

    def body(mu):
        r = simulate_planar_contact(car, 25.0, 20.0, 1.2e6, 8000.0, t, friction_mu=mu)
        return np.concatenate([r.ax_cg_mps2, r.ay_cg_mps2])

    a0 = body(0.0)
    d_mu = (body(0.02) - a0) / 0.02
    n = t.size
    worst = 0.0
    for sx in (-0.05, 0.05):
        for sy in (-0.05, 0.05):
            err = np.concatenate([sx * a0[n:], sy * a0[:n]])
            worst = max(worst, abs(float(err @ d_mu / (d_mu @ d_mu))))
    assert 0.002 < worst < 0.02 < MIN_FRICTION_MU
