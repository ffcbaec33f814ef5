"""The ``report.json`` document of one analysed test (times from contact, SI units)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from crash_pipeline.core.cg import cg_acceleration
from crash_pipeline.core.en12767 import en12767_report
from crash_pipeline.core.frames import (
    OBLIQUE_ANGLE_DEG,
    PlanarKinematics,
    loss_of_contact_index,
)
from crash_pipeline.core.kinematics import kinematics_summary
from crash_pipeline.core.sensor_agreement import sensor_agreement
from crash_pipeline.core.severity import severity_report
from crash_pipeline.core.units import STANDARD_GRAVITY_MPS2 as G
from crash_pipeline.workflow.analysis import Analysis


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def planar_section(planar: PlanarKinematics, i_end: int, impact_speed_mps: float,
                   impact_angle_deg: float, sample_rate_hz: float) -> dict[str, Any]:
    """``kinematics.planar``: speed and direction after the impact, position at the end of
    the event window.

    Global frame: X the reference direction (the barrier face in a barrier test), heading at
    contact = the impact angle. In a barrier-face test (|impact angle| >= 5 deg) the exit
    speed and angle are taken where the car leaves the face
    (:func:`~crash_pipeline.core.frames.loss_of_contact_index`), else, and when no contact
    force is found, at the end of the event window; ``exit_time_s`` from contact. The exit
    angle is measured from the barrier face, negative when the car moves away from it (for
    a barrier on the right, a negative impact angle, the sign is mirrored so that this holds).
    """
    i_exit = (loss_of_contact_index(planar, sample_rate_hz)
              if abs(impact_angle_deg) >= OBLIQUE_ANGLE_DEG else None)
    if i_exit is None:
        i_exit = i_end
    vx, vy = planar.vx_global_mps[i_exit], planar.vy_global_mps[i_exit]
    side = -1.0 if impact_angle_deg < 0.0 else 1.0
    return {
        "position_at_window_end_m": [float(planar.x_global_m[i_end]),
                                     float(planar.y_global_m[i_end])],
        "exit_speed_mps": float(np.hypot(vx, vy)),
        "exit_angle_deg": float(side * np.degrees(np.arctan2(vy, vx))),
        "exit_time_s": float(planar.t_s[i_exit] - planar.contact_time_s),
        "delta_v_y_mps": float(vy - impact_speed_mps * np.sin(np.radians(impact_angle_deg))),
    }


def sensor_agreement_section(a: Analysis) -> dict[str, Any] | None:
    """``kinematics.sensor_agreement``: accelerometer 1's position relative to accelerometer 2
    as the record measures it, against the stated one (core/sensor_agreement.py); None without
    two accelerometers with x and y, a yaw gyro, or enough rotation."""
    test = a.test
    if test.accel2_mps2 is None or not {"x", "y"} <= set(test.accel_axes) \
            or "z" not in test.gyro_axes:
        return None
    f = a.filtered[a.config.total_vehicle_cfc]
    got = sensor_agreement(
        test.t_s, np.column_stack([f["accel1_x_mps2"], f["accel1_y_mps2"]]),
        np.column_stack([f["accel2_x_mps2"], f["accel2_y_mps2"]]), f["gyro_z_radps"],
        test.params.sensor1_position_m, test.params.sensor2_position_m, a.contact_time_s,
        a.config.event_window_s, test.sample_rate_hz)
    if got is None:
        return None
    dx, dy = got.relative_offset_m
    verdict = ("agree with their stated positions" if got.consistent else
               f"disagree with their stated positions by {got.offset_m * 100:.1f} cm: one of "
               "them (or both) is not where it is stated, or not aligned with the body axes")
    return {"relative_offset_m": [dx, dy], "standard_error_m": list(got.standard_error_m),
            "tolerance_m": got.tolerance_m, "consistent": got.consistent,
            "note": f"the two accelerometers {verdict} (accelerometer 1 relative to 2, "
                    "measured from their difference and the yaw rate, no vehicle model)"}


def severity_section(a: Analysis) -> dict[str, Any]:
    """``severity``: EN 1317-1 occupant severity from the CG accelerations (CFC 180, the
    analysis' integration class) and the yaw rate where measured (docs/severity.md)."""
    test = a.test
    ax, ay, _ = cg_acceleration(test, a.config.integration_cfc)
    if ay is None:
        ay = np.zeros_like(ax)
    az = (a.filtered[a.config.integration_cfc].get("accel1_z_mps2")
          if "z" in test.accel_axes else None)
    yaw = (a.filtered[a.config.integration_cfc]["gyro_z_radps"] if "z" in test.gyro_axes
           else None)
    out = severity_report(test.t_s, ax, ay, az, yaw, sample_rate_hz=test.sample_rate_hz,
                          v0_mps=a.impact_speed_mps, contact_time_s=a.contact_time_s, cfc=None)
    if "y" not in test.accel_axes:
        out.setdefault("notes", []).append("no lateral accelerometer: a_y taken as 0")
    return out


def en12767_section(a: Analysis, i_end: int, kinematics: dict[str, Any],
                    severity: dict[str, Any]) -> dict[str, Any]:
    """``severity.en12767``: the EN 12767:2007 classification (docs/severity.md).

    Exit speed: ``kinematics.planar.exit_speed_mps`` when the planar kinematics exist, else
    the 1D longitudinal velocity at the end of the event window (sample ``i_end``); negative
    when the vehicle moves against its heading at contact (a rebound). ASI and THIV are the
    reported (rounded) figures of ``severity``.
    """
    if a.planar is not None and "planar" in kinematics:
        vx, vy = a.planar.vx_global_mps[i_end], a.planar.vy_global_mps[i_end]
        heading = np.radians(a.test.params.impact_angle_deg)  # global heading at contact
        speed = float(kinematics["planar"]["exit_speed_mps"])
        exit_mps = speed if vx * np.cos(heading) + vy * np.sin(heading) >= 0.0 else -speed
        source = "kinematics.planar.exit_speed_mps"
    else:
        exit_mps = float(a.kinematics.velocity_mps[i_end])
        source = "the 1D longitudinal velocity"
    out = en12767_report(a.impact_speed_mps, exit_mps, severity["asi_2010"],
                         severity["thiv_kmh"])
    t_end = float(a.test.t_s[i_end] - a.contact_time_s)
    out["notes"].insert(1, f"exit speed from {source} at t = {t_end:.3f} s after contact")
    return out


def report_dict(a: Analysis) -> dict[str, Any]:
    """The ``report.json`` document (the documented keys plus more; times from contact)."""
    k = a.kinematics
    p = a.test.params
    t_rel = a.test.t_s - a.contact_time_s
    window = (t_rel >= 0) & (t_rel <= a.config.event_window_s)
    ax60, _, _ = cg_acceleration(a.test, a.config.total_vehicle_cfc)
    ax180 = a.accel_x_cg_mps2
    kinematics = kinematics_summary(k, a.impact_speed_mps, a.contact_time_s)
    kinematics.update({
        "contact_time_source": a.contact_source,
        "peak_decel_cfc60_g": float(-np.min(ax60[window]) / G),
        "peak_decel_cfc180_g": float(-np.min(ax180[window]) / G),
        "esw_g": _finite(a.esw_g),
        "accel_source": a.accel_source,
        "integration_cfc": a.config.integration_cfc,
    })
    if a.yaw_rad is not None:
        kinematics["max_abs_yaw_deg"] = float(np.degrees(np.max(np.abs(a.yaw_rad[window]))))
        kinematics["yaw_at_window_end_deg"] = float(np.degrees(a.yaw_rad[window][-1]))
    i_end = int(np.flatnonzero(window)[-1])
    if a.planar is not None:
        kinematics["planar"] = planar_section(a.planar, i_end, a.impact_speed_mps,
                                              p.impact_angle_deg, a.test.sample_rate_hz)
    agreement = sensor_agreement_section(a)
    if agreement is not None:
        kinematics["sensor_agreement"] = agreement
    severity = severity_section(a)
    severity["en12767"] = en12767_section(a, i_end, kinematics, severity)
    unmeasured = [f"accel {ax}" for ax in "xyz" if ax not in p.accel_axes]
    unmeasured += [f"gyro {ax}" for ax in "xyz" if ax not in p.gyro_axes]
    return {
        "test_id": p.test_id,
        "source": str(a.test.source),
        "synthetic": p.extra.get("synthetic"),
        "data_source": p.extra.get("data_source"),
        "sample_rate_hz": float(a.test.sample_rate_hz),
        "n_samples": int(a.test.n_samples),
        "record_n_samples": int(a.test.record_n_samples or a.test.n_samples),
        "analysis_window_s": [float(a.test.t_s[0]), float(a.test.t_s[-1])],
        "vehicle_mass_kg": float(p.vehicle_mass_kg),
        "impact_angle_deg": float(p.impact_angle_deg),
        "unmeasured_channels": unmeasured,
        "kinematics": kinematics,
        "severity": severity,
        "pulse_approximation": a.pulse_fits,
        "notes": a.notes,
    }
