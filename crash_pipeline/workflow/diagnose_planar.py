"""The diagnosis of an oblique or side impact, against the planar contact baseline.

A test is planar when its impact angle is at least :data:`PLANAR_ANGLE_DEG` and the record
has the lateral acceleration and the yaw rate the planar model is compared with. The
geometry comes from the parameters, or is estimated from the mass (and the report says so);
the baseline (k, c) is identified by output error on body x and y accelerations and the yaw
rate, then the catalogue effects that extend the planar model are attributed and selected by
the same machinery as the 1D diagnosis.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np

from crash_pipeline.core import diagnosis as dx
from crash_pipeline.core import effects as fx
from crash_pipeline.core.cfc import cfc_filter
from crash_pipeline.core.cg import cg_acceleration
from crash_pipeline.core.diagnosis.data import Mismatch
from crash_pipeline.core.diagnosis.planar import (
    SECONDARY_MARGIN_S,
    PlanarDiagnosisData,
    free_yaw_damping_per_s,
    secondary_contact_s,
    simulate_planar,
)
from crash_pipeline.core.frames import OBLIQUE_ANGLE_DEG, integrate_planar
from crash_pipeline.core.identification.planar_contact import (
    GEOMETRY_BOUNDS,
    fit_planar_contact,
)
from crash_pipeline.core.metrics import Comparison, compare
from crash_pipeline.core.models.planar_contact import PlanarVehicle
from crash_pipeline.core.record import CrashTest
from crash_pipeline.core.vehicle_geometry import estimate_vehicle_geometry
from crash_pipeline.workflow.config import AnalysisConfig

#: smallest impact angle (deg) treated as oblique
PLANAR_ANGLE_DEG = OBLIQUE_ANGLE_DEG


def planar_reason(test: CrashTest) -> str | None:
    """Why the test needs the planar baseline (None: the 1D Kelvin baseline serves)."""
    angle = float(test.params.impact_angle_deg)
    if abs(angle) < PLANAR_ANGLE_DEG:
        return None
    if "y" not in test.accel_axes or "z" not in test.gyro_axes:
        return None
    return f"oblique impact ({angle:g} deg) with lateral acceleration and yaw rate measured"


@dataclass
class PlanarChannelView:
    """One channel of a planar response in the layout the 1D plots and metrics use."""

    accel_mps2: np.ndarray
    velocity_meas_mps: np.ndarray
    crush_meas_m: np.ndarray


def planar_diagnosis_data(test: CrashTest, cfg: AnalysisConfig, contact_time_s: float,
                          impact_speed_mps: float) -> tuple[PlanarDiagnosisData, float, float]:
    """The planar inputs of the diagnosis and the identified baseline (k, c)."""
    rate = test.sample_rate_hz
    p = test.params
    ax60, ay60, _ = cg_acceleration(test, cfg.total_vehicle_cfc)
    ax, ay, _ = cg_acceleration(test, cfg.integration_cfc)
    yaw = cfc_filter(test.gyro("z"), rate, cfg.integration_cfc)
    angle = float(p.impact_angle_deg)
    mirrored = angle < 0.0
    if mirrored:                       # barrier on the right: solve the mirror image
        ay60, ay, yaw, angle = -ay60, -ay, -yaw, -angle
    geo = estimate_vehicle_geometry(p.vehicle_mass_kg, yaw_inertia_kgm2=p.yaw_inertia_kgm2,
                                    vehicle_length_m=p.vehicle_length_m,
                                    vehicle_width_m=p.vehicle_width_m,
                                    cg_to_front_m=p.cg_to_front_m)
    vehicle = PlanarVehicle(geo.mass_kg, geo.yaw_inertia_kgm2, geo.vehicle_length_m,
                            geo.vehicle_width_m, geo.cg_to_front_m)
    note = (f"Vehicle geometry not in the parameters, estimated from the mass "
            f"({', '.join(geo.estimated)}): {geo.source}." if geo.estimated else "")
    t_rel = test.t_s - contact_time_s
    sl = (t_rel >= -0.03) & (t_rel <= 0.4)
    v0 = float(impact_speed_mps)
    yd = free_yaw_damping_per_s(t_rel[sl], yaw[sl], ax60[sl], ay60[sl])
    vehicle = dataclasses.replace(vehicle, yaw_damping_per_s=yd)
    yaw_note = (f"The tyres' yaw damping, from the measured yaw rate's decay where the car is "
                f"free of the barrier: time constant {1.0 / yd:.2f} s." if yd > 0.0 else
                "No yaw damping by the tyres: the measured yaw rate does not decay where the "
                "car is free of the barrier.")
    def identify(veh: PlanarVehicle, **options):
        return fit_planar_contact(veh, v0, angle, t_rel[sl], ax60[sl], ay60[sl], yaw[sl],
                                  window_s=(0.0, cfg.event_window_s),
                                  filter=lambda x: cfc_filter(x, rate, cfg.total_vehicle_cfc),
                                  **options)

    estimate = vehicle
    inertia = "yaw_inertia_kgm2" in geo.estimated
    # both estimated: a stated length or CG position is the user's, not refitted
    corners = {"vehicle_length_m", "cg_to_front_m"} <= set(geo.estimated)
    if inertia or corners:
        # what was estimated is identified with a barrier friction beside it (else the inertia
        # takes up the friction's yaw moment) and, for the corners, a sensor offset (else they
        # take up a sensor off its stated place), then the frictionless baseline on that car:
        # an estimated geometry left as it is leaves a misfit that catalogue effects take up
        car = identify(vehicle, fit_rear_ratio=True, fit_yaw_inertia=inertia,
                       fit_friction=True, fit_geometry=corners, fit_sensor_offset=corners)
        vehicle = dataclasses.replace(car.vehicle, yaw_damping_per_s=vehicle.yaw_damping_per_s)
    fit = identify(vehicle, fit_rear_ratio=True)
    notes = [f"The baseline's rear-corner element is {fit.rear_stiffness_ratio:.2f} x the "
             "front's (identified with k and c: a car's tail is not built like its front).",
             yaw_note]
    if inertia:
        notes.append(f"Yaw inertia identified from the record: {fit.yaw_inertia_kgm2:.0f} kg m^2 "
                     f"(with a barrier friction beside it; the mass-based estimate, "
                     f"{estimate.yaw_inertia_kgm2:.0f} kg m^2, was its start).")
    if corners:
        factors = (vehicle.length_m / estimate.length_m,
                   vehicle.cg_to_front_m / estimate.cg_to_front_m)
        lo, hi = GEOMETRY_BOUNDS
        bound = any(f > 0.995 * hi or f < 1.005 * lo for f in factors)
        notes.append(f"Corner positions identified from the record: length "
                     f"{vehicle.length_m:.2f} m, CG {vehicle.cg_to_front_m:.2f} m behind the "
                     f"front (with a barrier friction and a sensor offset beside them; the "
                     f"mass-based estimates, {estimate.length_m:.2f} m and "
                     f"{estimate.cg_to_front_m:.2f} m, were their start)."
                     + (f" At least one is at the {hi - 1:.0%} bound of its search: the record "
                        "asks for more than a change of geometry gives, so read it as standing "
                        "in for what the two-corner car lacks (a side contact, plastic "
                        "unloading), not as the car's size." if bound else ""))
    vehicle = dataclasses.replace(vehicle, rear_stiffness_ratio=fit.rear_stiffness_ratio,
                                  yaw_inertia_kgm2=fit.yaw_inertia_kgm2)
    sim = fit.simulation
    second = secondary_contact_s(t_rel[sl], ax60[sl], ay60[sl],
                                 sim.normal_force_front_n + sim.normal_force_rear_n)
    window = float(cfg.event_window_s)
    if second is not None:
        window = min(window, second[0] - SECONDARY_MARGIN_S)
    data = PlanarDiagnosisData(
        t_s=t_rel, accel_x_mps2=ax60, accel_y_mps2=ay60, accel_x_hf_mps2=ax,
        accel_y_hf_mps2=ay, yaw_rate_radps=yaw, sample_rate_hz=float(rate),
        mass_kg=float(p.vehicle_mass_kg), v0_mps=v0, impact_angle_deg=angle, vehicle=vehicle,
        max_crush_m=float(sim.max_penetration_m), t_max_crush_s=float(sim.t_max_penetration_s),
        event_window_s=window, comparison_cfc=int(cfg.total_vehicle_cfc),
        mirrored=mirrored, geometry_note=note, notes=notes, secondary_contact_s=second)
    return data, float(fit.k_n_per_m), float(fit.c_ns_per_m)


def _combined(fs: float, w: np.ndarray, model: dict[str, np.ndarray],
              data: dict[str, np.ndarray]) -> Comparison:
    """Both channels at once: RMSE over x and y (accelerations, global velocity and path
    components), ISO/TS 18571 the mean of the two accelerations' ratings."""
    cx = compare(fs, model_accel_mps2=model["ax"][w], data_accel_mps2=data["ax"][w],
                 model_vel_mps=model["vx"][w], data_vel_mps=data["vx"][w],
                 model_disp_m=model["px"][w], data_disp_m=data["px"][w])
    cy = compare(fs, model_accel_mps2=model["ay"][w], data_accel_mps2=data["ay"][w],
                 model_vel_mps=model["vy"][w], data_vel_mps=data["vy"][w],
                 model_disp_m=model["py"][w], data_disp_m=data["py"][w])

    def both(u: float, v: float) -> float:
        return float(np.sqrt(0.5 * (u * u + v * v)))

    def mean(u: float, v: float) -> float:
        return 0.5 * (u + v)

    return Comparison(
        rmse_accel_g=both(cx.rmse_accel_g, cy.rmse_accel_g),
        rmse_vel_mps=both(cx.rmse_vel_mps, cy.rmse_vel_mps),
        rmse_disp_m=both(cx.rmse_disp_m, cy.rmse_disp_m),
        iso18571=mean(cx.iso18571, cy.iso18571),
        iso18571_corridor=mean(cx.iso18571_corridor, cy.iso18571_corridor),
        iso18571_phase=mean(cx.iso18571_phase, cy.iso18571_phase),
        iso18571_magnitude=mean(cx.iso18571_magnitude, cy.iso18571_magnitude),
        iso18571_slope=mean(cx.iso18571_slope, cy.iso18571_slope))


def diagnose_planar(test: CrashTest, cfg: AnalysisConfig, contact_time_s: float,
                    impact_speed_mps: float, **kwargs):
    """Run the planar diagnosis on one oblique test (a ``workflow.diagnose.Diagnosis``)."""
    from crash_pipeline.workflow.diagnose import Diagnosis, _metrics, withdraw

    t0 = time.perf_counter()
    data, k0, c0 = planar_diagnosis_data(test, cfg, contact_time_s, impact_speed_mps)
    second = data.secondary_contact_s
    if second is not None:
        kwargs["domain_end_s"] = min(float(kwargs.get("domain_end_s", 0.4)),
                                     second[0] - SECONDARY_MARGIN_S)
    res = dx.diagnose(data, k0, c0, **kwargs)
    if second is not None:
        res.mismatch.append(Mismatch(
            channel="accel_cfc60", t_start_s=second[0], t_end_s=second[1],
            kind="secondary contact",
            note=(f"a later contact ({second[0] * 1e3:.0f}-{second[1] * 1e3:.0f} ms) that the "
                  "baseline does not make: the car swings back into the barrier, which hangs "
                  "on the tyres the model has not got; the attribution and the comparison "
                  f"end {SECONDARY_MARGIN_S * 1e3:.0f} ms before it"),
            peak_sigma=float("nan"), mean_residual_g=float("nan")))
    t_rel = data.t_s
    sl = (t_rel >= min(-0.03, t_rel[0])) & (t_rel <= data.event_window_s + 0.05)
    tt = t_rel[sl]
    w = (tt >= 0.0) & (tt <= data.event_window_s)
    fs, cfc = data.sample_rate_hz, data.comparison_cfc
    yaw = data.yaw_rate_radps[sl]
    signals = fx.Signals(yaw, np.gradient(yaw, tt))
    side = -1.0 if data.mirrored else 1.0
    angle = side * data.impact_angle_deg
    yaw_real = side * yaw

    def as_measured(resp, filtered: bool) -> dict[str, np.ndarray]:
        ax, ay = resp.accel_x_mps2, side * resp.accel_y_mps2
        pk = integrate_planar(tt, ax, ay, yaw_real, data.v0_mps, angle, 0.0)
        if filtered:
            ax, ay = cfc_filter(ax, fs, cfc), cfc_filter(ay, fs, cfc)
        return {"ax": ax, "ay": ay, "vx": pk.vx_global_mps, "vy": pk.vy_global_mps,
                "px": pk.x_global_m, "py": pk.y_global_m}

    pk = integrate_planar(tt, data.accel_x_hf_mps2[sl], side * data.accel_y_hf_mps2[sl],
                          yaw_real, data.v0_mps, angle, 0.0)
    measured = {"ax": data.accel_x_mps2[sl], "ay": side * data.accel_y_mps2[sl],
                "vx": pk.vx_global_mps, "vy": pk.vy_global_mps, "px": pk.x_global_m,
                "py": pk.y_global_m}
    fin = res.final
    base_resp = simulate_planar(data, tt, k0, c0, {}, signals)
    fin_resp = (simulate_planar(data, tt, fin.k_n_per_m, fin.c_ns_per_m, fin.params, signals)
                if res.selected else base_resp)
    before = _combined(fs, w, as_measured(base_resp, True), measured)
    after = _combined(fs, w, as_measured(fin_resp, True), measured)
    before_u = _combined(fs, w, as_measured(base_resp, False), measured)
    after_u = _combined(fs, w, as_measured(fin_resp, False), measured)
    if res.selected and not after.rmse_accel_g < before.rmse_accel_g:
        def domain_accel(f) -> np.ndarray:
            td = res.t_domain_s
            yd = data.yaw_rate_radps[np.searchsorted(data.t_s, td)]
            r = simulate_planar(data, td, f.k_n_per_m, f.c_ns_per_m, f.params,
                                fx.Signals(yd, np.gradient(yd, td)))
            return np.concatenate([cfc_filter(r.accel_x_mps2, fs, cfc),
                                   cfc_filter(r.accel_y_mps2, fs, cfc)])

        fin_resp, after, after_u = withdraw(
            res, (base_resp, before, before_u), after.rmse_accel_g,
            lambda f: simulate_planar(data, tt, f.k_n_per_m, f.c_ns_per_m, f.params, signals),
            lambda r, filtered: _combined(fs, w, as_measured(r, filtered), measured),
            domain_accel)
    if data.mirrored:                  # report the parameters of the real (unmirrored) test
        fits = [*res.candidates, *res.combinations, res.final, res.baseline_refit]
        for f in {id(f): f for f in fits}.values():     # each once: the final is one of them
            f.params = {e: fx.effect(e).mirror(p) for e, p in f.params.items()}
    expl = dx.explain(res, _metrics(before), _metrics(after))
    res.explanation = expl

    def view(resp) -> PlanarChannelView:
        m = as_measured(resp, False)
        return PlanarChannelView(m["ax"], np.hypot(m["vx"], m["vy"]), m["py"])

    return Diagnosis(test_id=test.test_id, result=res, before=before, after=after,
                     before_unfiltered=before_u, after_unfiltered=after_u, t_event_s=tt,
                     baseline_response=view(base_resp),  # type: ignore[arg-type]
                     final_response=view(fin_resp),  # type: ignore[arg-type]
                     data_accel_cfc60_mps2=measured["ax"],
                     data_velocity_mps=np.hypot(measured["vx"], measured["vy"]),
                     data_crush_m=measured["py"], explanation=expl,
                     wall_time_s=time.perf_counter() - t0, sample_rate_hz=fs,
                     comparison_cfc=cfc)


__all__ = ["PLANAR_ANGLE_DEG", "diagnose_planar", "planar_diagnosis_data", "planar_reason"]
