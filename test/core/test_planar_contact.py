"""Planar contact baseline: conservation laws, the 1D Kelvin closed form, friction impulse,
identification on a noisy simulated record, and the mass-based geometry estimates."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crash_pipeline.core.identification.planar_contact import fit_planar_contact
from crash_pipeline.core.models.planar_contact import (
    PlanarVehicle,
    kelvin_force_law,
    simulate_planar_contact,
)
from crash_pipeline.core.vehicle_geometry import estimate_vehicle_geometry

VEH = PlanarVehicle(mass_kg=893.0, yaw_inertia_kgm2=1200.0, length_m=3.64, width_m=1.56,
                    cg_to_front_m=1.54)
V0, ANGLE = 28.89, 20.0


def _kinetic_energy(veh: PlanarVehicle, res, i: int) -> float:
    v2 = res.vx_global_mps[i] ** 2 + res.vy_global_mps[i] ** 2
    return 0.5 * veh.mass_kg * v2 + 0.5 * veh.yaw_inertia_kgm2 * res.yaw_rate_radps[i] ** 2


def test_elastic_frictionless_impact_conserves_kinetic_energy_and_tangential_velocity() -> None:
    t = np.arange(0.0, 0.4, 1e-4)
    res = simulate_planar_contact(VEH, V0, ANGLE, 1e6, 0.0, t)
    assert math.isfinite(res.separation_time_s) and res.separation_time_s < 0.35
    e0 = 0.5 * VEH.mass_kg * V0**2
    e1 = _kinetic_energy(VEH, res, -1)
    assert abs(e1 - e0) / e0 < 1e-6
    # no friction: the barrier pushes only along Y, so the impulse along X is zero
    assert np.max(np.abs(res.vx_global_mps - V0 * math.cos(math.radians(ANGLE)))) < 1e-9
    assert np.all(res.friction_force_front_n == 0.0)
    # the car leaves the barrier (normal velocity reversed)
    assert res.vy_global_mps[-1] < 0.0 and res.exit_angle_deg < 0.0


def test_angular_momentum_about_a_point_of_the_barrier_line_follows_the_contact_moments() -> None:
    # H_O = I r + m (X v_Y - Y v_X) about the origin (on Y = 0); dH_O/dt = sum(-X_c,i N_i),
    # X_c,i the global X of corner i. Checked with the output forces and positions.
    dt = 1e-5
    t = np.arange(0.0, 0.25, dt)
    res = simulate_planar_contact(VEH, V0, ANGLE, 8e5, 4000.0, t)
    m, iz = VEH.mass_kg, VEH.yaw_inertia_kgm2
    h = iz * res.yaw_rate_radps + m * (res.x_global_m * res.vy_global_mps
                                       - res.y_global_m * res.vx_global_mps)
    c, s = np.cos(res.yaw_rad), np.sin(res.yaw_rad)
    torque = np.zeros_like(t)
    for (x, y), n in ((VEH.front_corner_m, res.normal_force_front_n),
                      (VEH.rear_corner_m, res.normal_force_rear_n)):
        torque -= (res.x_global_m + x * c - y * s) * n
    both = res.normal_force_rear_n.max() > 0.0 and res.normal_force_front_n.max() > 0.0
    assert both  # the tail slap is part of the check
    dh = np.concatenate(([0.0], np.cumsum(0.5 * (torque[1:] + torque[:-1]) * dt)))
    scale = np.max(np.abs(h - h[0]))
    assert np.max(np.abs((h - h[0]) - dh)) < 2e-3 * scale


def test_head_on_with_a_point_contact_is_the_1d_kelvin_closed_form() -> None:
    m, k, c = 900.0, 1.0e6, 6000.0
    veh = PlanarVehicle(mass_kg=m, yaw_inertia_kgm2=1500.0, length_m=3.6, width_m=0.0,
                        cg_to_front_m=1.5)
    t = np.arange(0.0, 0.15, 1e-4)
    res = simulate_planar_contact(veh, 15.0, 90.0, k, c, t)
    # m x'' + c x' + k x = 0, x(0) = 0, x'(0) = v0 (underdamped):
    w = math.sqrt(k / m)
    zeta = c / (2.0 * m * w)
    wd = w * math.sqrt(1.0 - zeta**2)
    x = 15.0 / wd * np.exp(-zeta * w * t) * np.sin(wd * t)
    xd = 15.0 * np.exp(-zeta * w * t) * (np.cos(wd * t) - zeta * w / wd * np.sin(wd * t))
    f = k * x + c * xd
    contact = (t < 0.9 * math.pi / wd) & (f > 0.0)
    assert np.max(np.abs(res.penetration_front_m[contact] - x[contact])) < 1e-7
    # heading +Y: the body-x accelerometer reads the barrier force -F/m, no lateral, no yaw
    assert np.allclose(res.ax_cg_mps2[contact], -f[contact] / m, rtol=0, atol=1e-3)
    assert np.max(np.abs(res.ay_cg_mps2)) < 1e-6 and np.max(np.abs(res.yaw_rate_radps)) < 1e-9
    # separation where k x + c x' = 0 (first zero after the start)
    t_sep = t[np.flatnonzero((f[1:] <= 0.0) & (f[:-1] > 0.0))[0] + 1]
    assert abs(res.separation_time_s - t_sep) <= 3e-4
    assert abs(res.max_penetration_m - np.max(x[contact])) < 1e-6


def test_sliding_friction_makes_the_tangential_impulse_mu_times_the_normal_impulse() -> None:
    mu = 0.3
    t = np.arange(0.0, 0.4, 1e-4)
    res = simulate_planar_contact(VEH, V0, ANGLE, 1e6, 5000.0, t, friction_mu=mu)
    # the contact points slide forward along the face all the time they push (tanh ~ 1)
    for (x, y), n in ((VEH.front_corner_m, res.normal_force_front_n),
                      (VEH.rear_corner_m, res.normal_force_rear_n)):
        r_y = x * np.sin(res.yaw_rad) + y * np.cos(res.yaw_rad)
        v_slide = res.vx_global_mps - res.yaw_rate_radps * r_y
        assert np.all(v_slide[n > 0.0] > 0.5)
    j_x = VEH.mass_kg * (res.vx_global_mps[-1] - res.vx_global_mps[0])
    j_y = VEH.mass_kg * (res.vy_global_mps[-1] - res.vy_global_mps[0])
    # on the car: J_Y = -sum int N dt, J_X = -mu sum int N dt
    assert j_y < 0.0
    assert abs(j_x - mu * j_y) < 1e-4 * abs(j_y)


def test_sensor_acceleration_is_the_rigid_body_transfer_of_the_cg_acceleration() -> None:
    t = np.arange(0.0, 0.2, 1e-4)
    xs, ys = 0.4, -0.3
    res = simulate_planar_contact(VEH, V0, ANGLE, 1e6, 5000.0, t, sensor_position_m=(xs, ys))
    r, rd = res.yaw_rate_radps, res.yaw_acc_radps2
    # a_P = a_C + alpha x r_s + omega x (omega x r_s), omega = (0, 0, r)
    assert np.allclose(res.ax_sensor_mps2, res.ax_cg_mps2 - rd * ys - r**2 * xs, atol=1e-9)
    assert np.allclose(res.ay_sensor_mps2, res.ay_cg_mps2 + rd * xs - r**2 * ys, atol=1e-9)
    # the yaw acceleration output integrates to the yaw-rate output
    dr = np.concatenate(([0.0], np.cumsum(0.5 * (rd[1:] + rd[:-1]) * np.diff(t))))
    assert np.max(np.abs(r - r[0] - dr)) < 2e-3 * np.max(np.abs(r))


def test_pluggable_force_law_sees_its_running_maximum_penetration() -> None:
    seen: list[tuple[float, float]] = []

    def factory(k: float, c: float):
        base = kelvin_force_law(k, c)

        def law(d: float, dd: float, d_max: float) -> float:
            seen.append((d, d_max))
            return base(d, dd, d_max)

        return law

    t = np.arange(0.0, 0.3, 1e-4)
    res = simulate_planar_contact(VEH, V0, ANGLE, 1e6, 5000.0, t, force_law_factory=factory)
    ref = simulate_planar_contact(VEH, V0, ANGLE, 1e6, 5000.0, t)
    assert np.allclose(res.ay_cg_mps2, ref.ay_cg_mps2, atol=1e-9)  # same law, general path
    d, dmax = np.array(seen).T
    assert np.all(dmax >= d)
    assert abs(dmax.max() - max(res.max_penetration_m, res.penetration_rear_m.max())) < 1e-3


def test_identification_recovers_known_k_and_c_from_a_noisy_record() -> None:
    k_true, c_true = 8.0e5, 6000.0
    t = np.arange(-0.01, 0.3, 5e-4)
    clean = simulate_planar_contact(VEH, V0, ANGLE, k_true, c_true, t)
    rng = np.random.default_rng(20240)
    sig_a, sig_r = 5.0, 0.05
    ax = clean.ax_cg_mps2 + rng.normal(0.0, sig_a, t.size)
    ay = clean.ay_cg_mps2 + rng.normal(0.0, sig_a, t.size)
    r = clean.yaw_rate_radps + rng.normal(0.0, sig_r, t.size)
    fit = fit_planar_contact(VEH, V0, ANGLE, t, ax, ay, r, window_s=(0.0, 0.3),
                             noise={"ax": sig_a, "ay": sig_a, "yaw_rate": sig_r})
    assert fit.success
    assert 0.0 < fit.k_se_n_per_m < 0.05 * k_true and 0.0 < fit.c_se_ns_per_m < 0.2 * c_true
    assert abs(fit.k_n_per_m - k_true) < 3.0 * fit.k_se_n_per_m
    assert abs(fit.c_ns_per_m - c_true) < 3.0 * fit.c_se_ns_per_m
    # the residual is the noise: RMSE close to the noise level
    assert fit.rmse["ay"] == pytest.approx(sig_a, rel=0.15)
    assert fit.rmse_start["ay"] > fit.rmse["ay"]


def test_geometry_estimates_from_mass() -> None:
    # seed report Table 3.1 (1987 Ford Fiesta, 873 kg test mass): 3.64 m x 1.58 m
    g = estimate_vehicle_geometry(873.0)
    assert set(g.estimated) == {"yaw_inertia_kgm2", "vehicle_length_m", "vehicle_width_m",
                                "cg_to_front_m"}
    assert "SAE 1999-01-1336" in g.source
    assert abs(g.vehicle_length_m / 3.64 - 1.0) < 0.15
    assert abs(g.vehicle_width_m / 1.58 - 1.0) < 0.15
    # measured yaw inertia of small cars near that mass (NHTSA database entries, 857-903 kg:
    # 1289, 1102, 1216, 1390 kg m^2) and the generator's 893 kg oblique car (1200 kg m^2,
    # corners 1.54 m ahead of and 2.10 m behind the CG, half width 0.78 m)
    assert abs(g.yaw_inertia_kgm2 / np.mean([1289.0, 1102.0, 1216.0, 1390.0]) - 1.0) < 0.15
    g893 = estimate_vehicle_geometry(893.0)
    assert abs(g893.yaw_inertia_kgm2 / 1200.0 - 1.0) < 0.15
    assert abs(g893.vehicle_length_m / 3.64 - 1.0) < 0.15
    assert abs(g893.cg_to_front_m / 1.54 - 1.0) < 0.15
    assert abs(g893.vehicle_width_m / 1.56 - 1.0) < 0.15
    # given values are kept and not reported as estimated
    g2 = estimate_vehicle_geometry(1500.0, yaw_inertia_kgm2=2500.0, vehicle_width_m=1.8)
    assert g2.yaw_inertia_kgm2 == 2500.0 and g2.vehicle_width_m == 1.8
    assert "yaw_inertia_kgm2" not in g2.estimated and "vehicle_length_m" in g2.estimated
    assert estimate_vehicle_geometry(1000.0, yaw_inertia_kgm2=1.0, vehicle_length_m=4.0,
                                     vehicle_width_m=1.7, cg_to_front_m=1.8).estimated == ()


def test_identification_recovers_a_softer_tail_and_the_yaw_inertia() -> None:
    # the record's car: its tail element 0.55 x the front's, yaw inertia 1.3 x what is stated
    true = PlanarVehicle(893.0, 1.3 * VEH.yaw_inertia_kgm2, VEH.length_m, VEH.width_m,
                         VEH.cg_to_front_m, rear_stiffness_ratio=0.55)
    t = np.arange(-0.01, 0.3, 5e-4)
    clean = simulate_planar_contact(true, V0, ANGLE, 8.0e5, 6000.0, t)
    assert np.max(clean.normal_force_rear_n) > 0.0          # there is a tail slap
    rng = np.random.default_rng(7)
    ax = clean.ax_cg_mps2 + rng.normal(0.0, 5.0, t.size)
    ay = clean.ay_cg_mps2 + rng.normal(0.0, 5.0, t.size)
    r = clean.yaw_rate_radps + rng.normal(0.0, 0.05, t.size)
    same = fit_planar_contact(VEH, V0, ANGLE, t, ax, ay, r, window_s=(0.0, 0.3))
    fit = fit_planar_contact(VEH, V0, ANGLE, t, ax, ay, r, window_s=(0.0, 0.3),
                             fit_rear_ratio=True, fit_yaw_inertia=True)
    assert fit.rear_stiffness_ratio == pytest.approx(0.55, rel=0.05)
    assert fit.yaw_inertia_kgm2 == pytest.approx(true.yaw_inertia_kgm2, rel=0.05)
    assert fit.k_n_per_m == pytest.approx(8.0e5, rel=0.05)
    # the stated car with one element at both corners cannot follow the tail slap
    assert fit.rmse["ay"] < 0.5 * same.rmse["ay"]
    assert same.rear_stiffness_ratio == 1.0 and same.yaw_inertia_kgm2 == VEH.yaw_inertia_kgm2


def test_rear_ratio_scales_the_tail_element_only() -> None:
    t = np.arange(0.0, 0.3, 1e-4)
    one = simulate_planar_contact(VEH, V0, ANGLE, 8.0e5, 6000.0, t)
    half = simulate_planar_contact(
        PlanarVehicle(893.0, 1200.0, 3.64, 1.56, 1.54, rear_stiffness_ratio=0.5),
        V0, ANGLE, 8.0e5, 6000.0, t)
    front = one.normal_force_rear_n == 0.0
    first = t < 0.6 * one.separation_time_s
    # the front contact is the same until the tail touches; the tail slap is softer
    assert np.array_equal(one.normal_force_front_n[first & front],
                          half.normal_force_front_n[first & front])
    assert np.max(half.normal_force_rear_n) < 0.85 * np.max(one.normal_force_rear_n)
    with pytest.raises(Exception, match="rear_stiffness_ratio"):
        PlanarVehicle(893.0, 1200.0, 3.64, 1.56, 1.54, rear_stiffness_ratio=0.0)


def test_yaw_damping_decays_the_free_yaw_rate_as_the_closed_form() -> None:
    yd = 2.5
    veh = PlanarVehicle(893.0, 1200.0, 3.64, 1.56, 1.54, yaw_damping_per_s=yd)
    t = np.arange(0.0, 0.4, 1e-4)
    res = simulate_planar_contact(veh, V0, ANGLE, 8.0e5, 6000.0, t)
    free = t > res.separation_time_s + 1e-3
    i0 = int(np.argmax(free))
    r0, t0 = res.yaw_rate_radps[i0], t[i0]
    # I_z r' = -I_z r / tau with no contact: r = r0 exp(-(t - t0) / tau), psi its integral
    assert np.allclose(res.yaw_rate_radps[free], r0 * np.exp(-yd * (t[free] - t0)),
                       rtol=1e-8, atol=1e-9)
    psi = res.yaw_rad[i0] + r0 / yd * (1.0 - np.exp(-yd * (t[free] - t0)))
    assert np.allclose(res.yaw_rad[free], psi, atol=1e-8)
    assert np.allclose(res.yaw_acc_radps2[free], -yd * res.yaw_rate_radps[free], atol=1e-9)
    # no force: the CG moves on uniformly
    assert np.max(np.abs(res.ax_cg_mps2[free])) < 1e-9
    undamped = simulate_planar_contact(VEH, V0, ANGLE, 8.0e5, 6000.0, t)
    assert np.ptp(undamped.yaw_rate_radps[t > undamped.separation_time_s + 1e-3]) < 1e-9


def test_a_yaw_inertia_fitted_with_friction_beside_it_is_not_the_friction() -> None:
    true = PlanarVehicle(893.0, 1.25 * VEH.yaw_inertia_kgm2, VEH.length_m, VEH.width_m,
                         VEH.cg_to_front_m)
    t = np.arange(-0.01, 0.3, 5e-4)
    clean = simulate_planar_contact(true, V0, ANGLE, 8.0e5, 6000.0, t, friction_mu=0.3)
    rng = np.random.default_rng(11)
    noisy = [clean.ax_cg_mps2 + rng.normal(0.0, 3.0, t.size),
             clean.ay_cg_mps2 + rng.normal(0.0, 3.0, t.size),
             clean.yaw_rate_radps + rng.normal(0.0, 0.03, t.size)]
    both = fit_planar_contact(VEH, V0, ANGLE, t, *noisy, window_s=(0.0, 0.3),
                              fit_yaw_inertia=True, fit_friction=True)
    assert both.friction_mu == pytest.approx(0.3, rel=0.05)
    assert both.yaw_inertia_kgm2 == pytest.approx(true.yaw_inertia_kgm2, rel=0.05)
    # without the friction beside it, the inertia takes up part of the friction's moment
    alone = fit_planar_contact(VEH, V0, ANGLE, t, *noisy, window_s=(0.0, 0.3),
                               fit_yaw_inertia=True)
    assert abs(alone.yaw_inertia_kgm2 / true.yaw_inertia_kgm2 - 1.0) > 0.05


def test_identification_recovers_the_tyres_yaw_damping() -> None:
    true = PlanarVehicle(893.0, 1200.0, 3.64, 1.56, 1.54, yaw_damping_per_s=2.0)
    t = np.arange(-0.01, 0.3, 5e-4)
    clean = simulate_planar_contact(true, V0, ANGLE, 8.0e5, 6000.0, t)
    rng = np.random.default_rng(5)
    fit = fit_planar_contact(VEH, V0, ANGLE, t, clean.ax_cg_mps2 + rng.normal(0.0, 3.0, t.size),
                             clean.ay_cg_mps2 + rng.normal(0.0, 3.0, t.size),
                             clean.yaw_rate_radps + rng.normal(0.0, 0.02, t.size),
                             window_s=(0.0, 0.3), fit_yaw_damping=True)
    assert fit.yaw_damping_per_s == pytest.approx(2.0, rel=0.05)
    assert fit.k_n_per_m == pytest.approx(8.0e5, rel=0.03)


def test_identification_recovers_the_corner_positions_of_an_estimated_geometry() -> None:
    # the record's car is 8 % longer than the estimate and its CG 6 % further back; the tail
    # is softer: only the corners' positions time the tail slap and set the lever arms
    true = PlanarVehicle(893.0, VEH.yaw_inertia_kgm2, 1.08 * VEH.length_m, VEH.width_m,
                         1.06 * VEH.cg_to_front_m, rear_stiffness_ratio=0.6)
    t = np.arange(-0.01, 0.3, 5e-4)
    clean = simulate_planar_contact(true, V0, ANGLE, 8.0e5, 6000.0, t)
    rng = np.random.default_rng(5)
    noisy = [clean.ax_cg_mps2 + rng.normal(0.0, 3.0, t.size),
             clean.ay_cg_mps2 + rng.normal(0.0, 3.0, t.size),
             clean.yaw_rate_radps + rng.normal(0.0, 0.03, t.size)]
    fixed = fit_planar_contact(VEH, V0, ANGLE, t, *noisy, window_s=(0.0, 0.3),
                               fit_rear_ratio=True)
    fit = fit_planar_contact(VEH, V0, ANGLE, t, *noisy, window_s=(0.0, 0.3),
                             fit_rear_ratio=True, fit_geometry=True)
    assert fit.vehicle.length_m == pytest.approx(true.length_m, rel=0.02)
    assert fit.vehicle.cg_to_front_m == pytest.approx(true.cg_to_front_m, rel=0.02)
    assert fit.rear_stiffness_ratio == pytest.approx(0.6, rel=0.05)
    assert fit.rmse["ay"] < 0.5 * fixed.rmse["ay"]
    # without the option the geometry stays the stated one
    assert fixed.vehicle.length_m == VEH.length_m


def test_an_identified_geometry_does_not_take_up_a_sensor_off_its_place() -> None:
    # the record's accelerometer sits 25 cm behind and 10 cm left of the stated CG, and the
    # car is longer than estimated: with a sensor offset beside them, the corners come out
    # right and so does the offset
    true = PlanarVehicle(893.0, VEH.yaw_inertia_kgm2, 1.08 * VEH.length_m, VEH.width_m,
                         1.06 * VEH.cg_to_front_m, rear_stiffness_ratio=0.6)
    t = np.arange(-0.01, 0.3, 5e-4)
    clean = simulate_planar_contact(true, V0, ANGLE, 8.0e5, 6000.0, t,
                                    sensor_position_m=(-0.25, 0.10))
    rng = np.random.default_rng(9)
    noisy = [clean.ax_sensor_mps2 + rng.normal(0.0, 3.0, t.size),
             clean.ay_sensor_mps2 + rng.normal(0.0, 3.0, t.size),
             clean.yaw_rate_radps + rng.normal(0.0, 0.03, t.size)]
    both = fit_planar_contact(VEH, V0, ANGLE, t, *noisy, window_s=(0.0, 0.3),
                              fit_rear_ratio=True, fit_geometry=True, fit_sensor_offset=True)
    assert both.vehicle.length_m == pytest.approx(true.length_m, rel=0.04)
    assert both.vehicle.cg_to_front_m == pytest.approx(true.cg_to_front_m, rel=0.03)
    # without the offset the corners take it up (the length went to its 15 % bound)
    geometry_only = fit_planar_contact(VEH, V0, ANGLE, t, *noisy, window_s=(0.0, 0.3),
                                       fit_rear_ratio=True, fit_geometry=True)
    assert abs(geometry_only.vehicle.length_m / true.length_m - 1.0) > 0.08
    assert both.rmse["ax"] < 0.7 * geometry_only.rmse["ax"]
    with pytest.raises(Exception, match="fit_sensor_offset"):
        fit_planar_contact(VEH, V0, ANGLE, t, noisy[0], noisy[1], window_s=(0.0, 0.3),
                           fit_sensor_offset=True)
