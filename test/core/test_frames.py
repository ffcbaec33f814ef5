"""Tests for crash_pipeline.core.frames: rotations, planar integration, lever arm.

Independent truth: SciPy's Rotation, elementary rotation matrices written out here,
closed-form circular motion, and a rigid body whose global point trajectories are
differentiated numerically (no use of the rigid-body formula).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from crash_pipeline.core import frames, models
from crash_pipeline.core.frames import (
    angular_acceleration_from_two_accels,
    body_to_global_2d,
    body_to_global_3d,
    integrate_planar,
    lever_arm_acceleration,
    lever_arm_correction,
    rotate_2d_scalar,
    rotation_matrix_2d,
    rotation_matrix_rpy,
    rpy_from_rotation_matrix,
    rpy_matrix_scalar,
    yaw_only,
)

FS_HZ = 10_000.0
angle = st.floats(-math.pi, math.pi, allow_nan=False)
pitch_angle = st.floats(-1.5, 1.5, allow_nan=False)


# ---------------------------------------------------------------- rotations


@settings(max_examples=60, deadline=None)
@given(roll=angle, pitch=pitch_angle, yaw=angle)
def test_rotation_matrix_orthonormal_and_matches_scipy(roll, pitch, yaw):
    r = rotation_matrix_rpy(roll, pitch, yaw)
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0, abs=1e-12)
    ref = Rotation.from_euler("ZYX", [yaw, pitch, roll]).as_matrix()
    np.testing.assert_allclose(r, ref, atol=1e-12)
    # roll and yaw are angles: +pi and -pi are the same attitude, so compare them wrapped
    wrapped = np.angle(np.exp(1j * (rpy_from_rotation_matrix(r) - [roll, pitch, yaw])))
    np.testing.assert_allclose(wrapped, 0.0, atol=1e-9)


def _elementary(roll, pitch, yaw):
    """R_z(yaw) R_y(pitch) R_x(roll) from the three elementary matrices (seed Eq. 5.35)."""
    cf, sf, ct, st, cp, sp = (f(a) for a in (roll, pitch, yaw) for f in (math.cos, math.sin))
    rx = np.array([[1, 0, 0], [0, cf, -sf], [0, sf, cf]])
    ry = np.array([[ct, 0, st], [0, 1, 0], [-st, 0, ct]])
    rz = np.array([[cp, -sp, 0], [sp, cp, 0], [0, 0, 1]])
    return rz @ ry @ rx


@settings(max_examples=60, deadline=None)
@given(roll=angle, pitch=pitch_angle, yaw=angle)
def test_scalar_kernel_matches_scipy_and_the_elementary_product(roll, pitch, yaw):
    ref = Rotation.from_euler("ZYX", [yaw, pitch, roll]).as_matrix()
    np.testing.assert_allclose(rpy_matrix_scalar(roll, pitch, yaw), ref, atol=1e-14)
    np.testing.assert_allclose(_elementary(roll, pitch, yaw), ref, atol=1e-14)
    np.testing.assert_allclose(rotation_matrix_rpy(roll, pitch, yaw), _elementary(roll, pitch, yaw),
                               atol=1e-14)


def test_matrix_corrects_the_seed_typo_and_inverts_to_rounding():
    rng = np.random.default_rng(3)
    ang = rng.uniform(-1.2, 1.2, (20, 3))
    r = rotation_matrix_rpy(ang[:, 0], ang[:, 1], ang[:, 2])
    np.testing.assert_allclose(r, Rotation.from_euler("ZYX", ang[:, ::-1]).as_matrix(),
                               atol=1e-14)
    np.testing.assert_allclose(rpy_from_rotation_matrix(r), ang, atol=1e-12)
    # the seed's Eq. 5.49 has +sin(theta) in row 3, column 1; the product has -sin(theta)
    assert r[0, 2, 0] == pytest.approx(-math.sin(ang[0, 1]))
    # (2,2) entry: cos psi cos phi + sin psi sin theta sin phi (seed Eq. 5.39 misprints it)
    phi, th, psi = ang[0]
    assert r[0, 1, 1] == pytest.approx(math.cos(psi) * math.cos(phi)
                                       + math.sin(psi) * math.sin(th) * math.sin(phi))


@pytest.mark.parametrize("pitch", [math.pi / 2, -math.pi / 2])
def test_gimbal_lock_gives_roll_zero_and_the_same_rotation(pitch):
    r = _elementary(0.4, pitch, -0.7)
    rpy = rpy_from_rotation_matrix(r)
    assert rpy[0] == 0.0 and rpy[1] == pytest.approx(pitch)
    np.testing.assert_allclose(_elementary(*rpy), r, atol=1e-12)


def test_planar_rotation_matches_scipy_yaw():
    psi = np.linspace(-3.0, 3.0, 13)
    ref = Rotation.from_euler("z", psi[:, None]).as_matrix()[:, :2, :2]
    np.testing.assert_allclose(rotation_matrix_2d(psi), ref, atol=1e-15)
    for p, m in zip(psi, ref, strict=True):
        np.testing.assert_allclose(rotate_2d_scalar(float(p), 0.7, -0.2), m @ [0.7, -0.2],
                                   atol=1e-15)


def test_models_use_the_frames_geometry():
    # one implementation: the models' geometry names are the frames functions
    assert models.rotation_z is frames.rotation_matrix_2d
    assert models.euler_zyx_to_matrix is frames.rotation_matrix_rpy
    assert models.matrix_to_euler_zyx is frames.rpy_from_rotation_matrix
    assert models.integrate_attitude is frames.integrate_attitude


def test_rotation_matrix_known_rotations():
    half = math.pi / 2
    x, y, z = np.eye(3)
    np.testing.assert_allclose(rotation_matrix_rpy(0, 0, half) @ x, y, atol=1e-15)  # yaw left
    np.testing.assert_allclose(rotation_matrix_rpy(0, half, 0) @ x, -z, atol=1e-15)  # nose down
    np.testing.assert_allclose(rotation_matrix_rpy(half, 0, 0) @ y, z, atol=1e-15)  # left up
    # Composition order: yaw applied last (outermost), i.e. R = Rz Ry Rx.
    r = rotation_matrix_rpy(half, 0, half)
    np.testing.assert_allclose(r @ y, z, atol=1e-15)  # roll lifts y to z; yaw keeps z
    np.testing.assert_allclose(r @ x, y, atol=1e-15)


def test_rotation_matrix_vectorised_and_3d_transform():
    rng = np.random.default_rng(1)
    n = 50
    rpy = rng.uniform(-1, 1, size=(n, 3))
    a_b = rng.normal(size=(n, 3))
    r = rotation_matrix_rpy(rpy[:, 0], rpy[:, 1], rpy[:, 2])
    assert r.shape == (n, 3, 3)
    ref = Rotation.from_euler("ZYX", rpy[:, ::-1]).apply(a_b)
    np.testing.assert_allclose(body_to_global_3d(a_b, rpy[:, 0], rpy[:, 1], rpy[:, 2]), ref)


def test_body_to_global_2d_matches_3d_yaw():
    rng = np.random.default_rng(2)
    ax, ay, psi = rng.normal(size=(3, 20))
    gx, gy = body_to_global_2d(ax, ay, psi)
    g3 = body_to_global_3d(np.column_stack([ax, ay, np.zeros(20)]), 0.0 * psi, 0.0 * psi, psi)
    np.testing.assert_allclose(np.column_stack([gx, gy]), g3[:, :2], atol=1e-14)


# ---------------------------------------------------------------- planar integration


@pytest.mark.parametrize("impact_angle_deg", [0.0, 20.0])
def test_constant_rate_turn_is_a_circle(impact_angle_deg):
    # Steady turn: speed V, yaw rate r. The accelerometer sees only the centripetal V·r (+y).
    v_mps, r_radps = 10.0, 2.0
    t = np.arange(int(round(1.5 * FS_HZ))) / FS_HZ  # 1.4 s after contact: 2.8 rad of arc
    tc = 0.1
    ax = np.zeros_like(t)
    ay = np.full_like(t, v_mps * r_radps)
    rate = np.full_like(t, r_radps)
    pk = integrate_planar(t, ax, ay, rate, v_mps, impact_angle_deg, tc)
    psi0 = math.radians(impact_angle_deg)
    radius = v_mps / r_radps
    after = t >= tc
    tau = t[after] - tc
    # Centre is a radius to the left of the initial heading.
    cx, cy = -radius * math.sin(psi0), radius * math.cos(psi0)
    x_true = cx + radius * np.sin(psi0 + r_radps * tau)
    y_true = cy - radius * np.cos(psi0 + r_radps * tau)
    np.testing.assert_allclose(pk.x_global_m[after], x_true, atol=1e-5)
    np.testing.assert_allclose(pk.y_global_m[after], y_true, atol=1e-5)
    np.testing.assert_allclose(np.hypot(pk.x_global_m - cx, pk.y_global_m - cy)[after], radius,
                               atol=1e-5)
    np.testing.assert_allclose(pk.yaw_rad[after], psi0 + r_radps * tau, atol=1e-9)
    # Body-frame velocity stays (V, 0): no side slip in a steady turn.
    np.testing.assert_allclose(pk.vx_body_mps[after], v_mps, atol=1e-5)
    np.testing.assert_allclose(pk.vy_body_mps[after], 0.0, atol=1e-5)
    # Before contact: uniform approach along the initial heading.
    before = ~after
    np.testing.assert_allclose(pk.x_global_m[before], v_mps * math.cos(psi0) * (t[before] - tc))


def test_planar_straight_frontal_equals_1d():
    t = np.arange(2000) / FS_HZ
    a = np.where(t > 0.02, -100.0 * np.sin(np.pi * np.clip(t - 0.02, 0, 0.08) / 0.08), 0.0)
    a[t > 0.1] = 0.0
    pk = integrate_planar(t, a, np.zeros_like(t), np.zeros_like(t), 10.0, 0.0, 0.02)
    v_true = 10.0 - 100.0 * 0.08 / np.pi * (1 - np.cos(np.pi * np.clip(t - 0.02, 0, 0.08) / 0.08))
    np.testing.assert_allclose(pk.vx_global_mps, v_true, atol=1e-3)
    np.testing.assert_allclose(pk.y_global_m, 0.0)


# ---------------------------------------------------------------- rigid-body motion


def _angles(t):
    """A known attitude history (rad) for the rigid-body tests."""
    roll = 0.2 * np.sin(2 * np.pi * 3.0 * t)
    pitch = 0.15 * np.sin(2 * np.pi * 2.0 * t + 0.4)
    yaw = 0.6 * t + 0.1 * np.cos(2 * np.pi * 1.5 * t)
    return roll, pitch, yaw


def _body_rates(t, h=1e-5):
    """ω_B from R^T Ṙ (central difference), independent of the Euler-rate equations."""
    r0 = rotation_matrix_rpy(*_angles(t))
    rdot = (rotation_matrix_rpy(*_angles(t + h)) - rotation_matrix_rpy(*_angles(t - h))) / (2 * h)
    s = np.einsum("nji,njk->nik", r0, rdot)  # R^T Ṙ = [ω]×
    return np.column_stack([s[:, 2, 1], s[:, 0, 2], s[:, 1, 0]])


# ---------------------------------------------------------------- lever arm


def _cg_position(t):
    return np.column_stack([10.0 * t - 30.0 * t**2, 0.5 * np.sin(8.0 * t), 0.02 * t**2])


def _rigid_body_sample(t, r_body, h=1e-4):
    """Body-axis acceleration of a body point by differentiating its global trajectory."""

    def point(tt):
        return _cg_position(tt) + np.einsum("nij,j->ni", rotation_matrix_rpy(*_angles(tt)), r_body)

    acc_g = (point(t + h) - 2 * point(t) + point(t - h)) / h**2
    r = rotation_matrix_rpy(*_angles(t))
    return np.einsum("nji,nj->ni", r, acc_g)  # R^T a_G


def test_lever_arm_correction_recovers_cg_acceleration():
    t = np.linspace(0.0, 0.5, 101)
    r_sensor = np.array([0.8, -0.3, 0.25])
    a_sensor = _rigid_body_sample(t, r_sensor)
    a_cg_true = _rigid_body_sample(t, np.zeros(3))
    w = _body_rates(t)
    hd = 1e-5
    alpha = (_body_rates(t + hd) - _body_rates(t - hd)) / (2 * hd)
    got = lever_arm_correction(a_sensor, w, alpha, r_sensor)
    np.testing.assert_allclose(got, a_cg_true, atol=2e-4)
    # And the correction matters here (it is not a no-op on this motion).
    assert np.max(np.abs(a_sensor - a_cg_true)) > 0.1


def test_lever_arm_yaw_only_is_the_planar_formula_bit_for_bit():
    # Planar rigid body with only a yaw rate r: a_P - a_C = (-r' r_y - r^2 r_x, r' r_x - r^2 r_y, 0)
    rng = np.random.default_rng(5)
    rate, rate_dot = rng.normal(0, 3, 200), rng.normal(0, 80, 200)
    r_m = np.array([0.9, -0.35, 0.2])
    a_s = rng.normal(0, 50, (200, 3))
    term = lever_arm_acceleration(yaw_only(rate), yaw_only(rate_dot), r_m)
    planar_x = -rate_dot * r_m[1] - rate * rate * r_m[0]
    planar_y = rate_dot * r_m[0] - rate * rate * r_m[1]
    np.testing.assert_array_equal(term[:, 0], planar_x)
    np.testing.assert_array_equal(term[:, 1], planar_y)
    np.testing.assert_array_equal(term[:, 2], 0.0)
    got = lever_arm_correction(a_s, yaw_only(rate), yaw_only(rate_dot), r_m)
    np.testing.assert_array_equal(got[:, 0], a_s[:, 0] - planar_x)
    np.testing.assert_array_equal(got[:, 1], a_s[:, 1] - planar_y)


def test_lever_arm_acceleration_maps_cg_to_sensor():
    t = np.linspace(0.0, 0.5, 101)
    r_sensor = np.array([-0.4, 0.6, 0.1])
    a_cg = _rigid_body_sample(t, np.zeros(3))
    hd = 1e-5
    alpha = (_body_rates(t + hd) - _body_rates(t - hd)) / (2 * hd)
    got = a_cg + lever_arm_acceleration(_body_rates(t), alpha, r_sensor)
    np.testing.assert_allclose(got, _rigid_body_sample(t, r_sensor), atol=2e-4)
    # also the textbook cross products
    w = _body_rates(t)
    np.testing.assert_allclose(lever_arm_acceleration(w, alpha, r_sensor),
                               np.cross(alpha, r_sensor) + np.cross(w, np.cross(w, r_sensor)),
                               atol=1e-12)


def test_angular_acceleration_from_two_accels_perpendicular_part():
    t = np.linspace(0.0, 0.5, 101)
    r1, r2 = np.array([0.5, 0.2, 0.0]), np.array([-0.7, 0.2, 0.1])
    a1, a2 = _rigid_body_sample(t, r1), _rigid_body_sample(t, r2)
    w = _body_rates(t)
    hd = 1e-5
    alpha = (_body_rates(t + hd) - _body_rates(t - hd)) / (2 * hd)
    d_hat = (r2 - r1) / np.linalg.norm(r2 - r1)
    alpha_perp = alpha - np.outer(alpha @ d_hat, d_hat)
    got = angular_acceleration_from_two_accels(a1, a2, r1, r2, w)
    np.testing.assert_allclose(got, alpha_perp, atol=2e-3)
    np.testing.assert_allclose(got @ d_hat, 0.0, atol=1e-9)
    with pytest.raises(ValueError):
        angular_acceleration_from_two_accels(a1, a2, r1, r1, w)
