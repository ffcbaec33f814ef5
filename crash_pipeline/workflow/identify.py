"""Identify the Kelvin models of one analysed test and compare them with the recording.

Pure (no files, no ROS): an :class:`~crash_pipeline.workflow.analysis.Analysis` in, model
results out.
The 1D Kelvin model is identified by the seed's equation-error least squares (Eq. 5.25), total
least squares (Eq. 5.26-5.27) and output-error nonlinear least squares (the seed's ch. 8 asks
for it); ``models.kelvin`` of report.json is the output-error one. Where the test measured a
lateral acceleration and the yaw rate, the planar model (seed 5.1) is identified too, and the
3D model (seed 5.2) reports what the channels can and cannot determine.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from crash_pipeline.core import identification as ident
from crash_pipeline.core.metrics import Comparison, compare
from crash_pipeline.core.models import Kelvin1D, KelvinPlanar, ModelResponse
from crash_pipeline.core.units import STANDARD_GRAVITY_MPS2
from crash_pipeline.workflow.analysis import Analysis, cg_accel
from crash_pipeline.workflow.parallel import Ref, TaskGraph

#: report.json model name per identification method (``kelvin`` = the recommended one).
MODEL_NAMES = {"output_error": "kelvin", "ls": "kelvin_ls", "tls": "kelvin_tls"}


@dataclass
class ModelResult:
    """One identified model, its simulated response on the event window and its scores."""

    name: str
    method: str
    identification: ident.Identification
    t_from_contact_s: np.ndarray
    response: ModelResponse
    comparison: Comparison
    notes: list[str] = field(default_factory=list)


@dataclass
class PlanarResult:
    identification: ident.MultiAxisIdentification
    rmse_accel_x_g: float
    rmse_accel_y_g: float
    iso18571_x: float
    iso18571_y: float
    params: dict[str, float]


@dataclass
class Models:
    kelvin: dict[str, ModelResult]
    planar: PlanarResult | None
    spatial: ident.MultiAxisIdentification | None


def _event(a: Analysis) -> tuple[np.ndarray, np.ndarray]:
    t_rel = a.test.t_s - a.contact_time_s
    window = (t_rel >= 0.0) & (t_rel <= a.config.event_window_s)
    return t_rel, window


def fit_kelvin(a: Analysis, method: str) -> ModelResult:
    """Identify the 1D Kelvin model by ``method`` and score it against the recording."""
    t_rel, window = _event(a)
    m = a.test.params.vehicle_mass_kg
    v0 = a.impact_speed_mps
    # Identification on the CFC 180 CG pulse (SAE J211: integration class), decelerations as
    # positive crush-direction forces: the models use crush-positive, frontal-negative accel.
    # A vehicle that does not stop has no contact end to find: fit the event window only.
    fit_window = None if a.kinematics.t_zero_velocity_s == a.kinematics.t_zero_velocity_s \
        else (0.0, a.config.event_window_s)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        result = ident.identify_kelvin(method, t_rel, a.accel_x_cg_mps2, v0, m,
                                       window_s=fit_window)
    k = result.params["k_n_per_m"]
    c = result.params["c_ns_per_m"]
    tw = t_rel[window]
    notes: list[str] = []
    if k > 0.0 and c >= 0.0 and math.isfinite(k) and math.isfinite(c):
        response = Kelvin1D(k, c, m).simulate(tw, v0)
    else:
        # A negative stiffness or damping (TLS can give one) is not a Kelvin model: show the
        # response of the nearest admissible one and say so.
        response = Kelvin1D(max(k, 1e-9), max(c, 0.0), m).simulate(tw, v0)
        notes.append(f"identified k = {k:.4g}, c = {c:.4g}: not a physical Kelvin element; "
                     "scores are for k, c clipped at 0")
    ax60, _, _ = cg_accel(a, a.config.total_vehicle_cfc)
    comparison = compare(a.test.sample_rate_hz,
                         model_accel_mps2=response.accel_mps2, data_accel_mps2=ax60[window],
                         model_vel_mps=response.velocity_mps,
                         data_vel_mps=a.kinematics.velocity_mps[window],
                         model_disp_m=response.crush_m, data_disp_m=a.kinematics.crush_m[window])
    return ModelResult(name=MODEL_NAMES[method], method=method, identification=result,
                       t_from_contact_s=tw, response=response, comparison=comparison,
                       notes=notes)


def fit_planar(a: Analysis) -> PlanarResult | None:
    """The planar model (seed 5.1, Eq. 5.11-5.18) where x, y and the yaw rate were measured."""
    test = a.test
    if not ({"x", "y"} <= set(test.accel_axes) and "z" in test.gyro_axes):
        return None
    t_rel, window = _event(a)
    cfc = a.config.integration_cfc
    ax, ay, _ = cg_accel(a, cfc)
    yaw_rate = a.filtered[cfc]["gyro_z_radps"]
    angle = math.radians(test.params.impact_angle_deg)
    m = test.params.vehicle_mass_kg
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        result = ident.identify_planar(t_rel, np.column_stack([ax, ay]), m, a.impact_speed_mps,
                                       angle, yaw_rate_radps=yaw_rate)
    p = result.params
    model = KelvinPlanar(p.get("k_x_n_per_m", 0.0), p.get("c_x_ns_per_m", 0.0),
                         p.get("k_y_n_per_m", 0.0), p.get("c_y_ns_per_m", 0.0), m)
    tw = t_rel[window]
    resp = model.simulate(tw, a.impact_speed_mps, angle, yaw_rate_radps=yaw_rate[window])
    ax60, ay60, _ = cg_accel(a, a.config.total_vehicle_cfc)
    from crash_pipeline.core.iso18571 import iso18571_rating
    from crash_pipeline.core.metrics import rmse

    g = STANDARD_GRAVITY_MPS2
    return PlanarResult(
        identification=result,
        rmse_accel_x_g=rmse(resp.accel_body_mps2[:, 0], ax60[window]) / g,
        rmse_accel_y_g=rmse(resp.accel_body_mps2[:, 1], ay60[window]) / g,
        iso18571_x=iso18571_rating(ax60[window], resp.accel_body_mps2[:, 0],
                                   test.sample_rate_hz).overall,
        iso18571_y=iso18571_rating(ay60[window], resp.accel_body_mps2[:, 1],
                                   test.sample_rate_hz).overall,
        params=dict(p),
    )


def fit_spatial(a: Analysis) -> ident.MultiAxisIdentification:
    """The 3D model (seed 5.2): identifies only what the measured channels determine."""
    test = a.test
    t_rel, _ = _event(a)
    cfc = a.config.integration_cfc
    ax, ay, _ = cg_accel(a, cfc)
    az = a.filtered[cfc].get("accel1_z_mps2")
    cols = [ax, ay if ay is not None else np.zeros_like(ax),
            az if az is not None else np.zeros_like(ax)]
    gyro = {axis: a.filtered[cfc][f"gyro_{axis}_radps"] for axis in test.gyro_axes}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return ident.identify_3d(t_rel, np.column_stack(cols), test.params.vehicle_mass_kg,
                                 a.impact_speed_mps,
                                 math.radians(test.params.impact_angle_deg), gyro_radps=gyro,
                                 accel_axes=test.accel_axes)


#: task priorities (higher starts first): the slowest fits first, so that the short ones fill in
PRIORITY = {"spatial": 80.0, "planar": 70.0, "output_error": 55.0, "ls": 50.0, "tls": 50.0}


def kelvin_task(method: str) -> str:
    """The task name of the 1D fit by ``method`` in :func:`add_model_tasks`."""
    return f"kelvin:{method}"


def _models(kelvin: dict[str, ModelResult], planar: PlanarResult | None,
            spatial: ident.MultiAxisIdentification | None) -> Models:
    return Models(kelvin=kelvin, planar=planar, spatial=spatial)


def add_model_tasks(graph: TaskGraph, a: Analysis,
                    methods: tuple[str, ...] = ("output_error", "ls", "tls"), *,
                    done: dict[str, ModelResult] | None = None,
                    priority: dict[str, float] | None = None) -> Ref:
    """Add the fits of :func:`fit_models` to ``graph`` (each its own task, in the serial order
    1D methods, planar, 3D); returns the task that assembles :class:`Models`. ``priority``
    overrides :data:`PRIORITY` (by method, ``planar`` or ``spatial``)."""
    done = done or {}
    prio = {**PRIORITY, **(priority or {})}
    kelvin: dict[str, Any] = {}
    for m in methods:
        name = MODEL_NAMES[m]
        kelvin[name] = done.get(name) or graph.add(kelvin_task(m), fit_kelvin, a, m,
                                                   priority=prio.get(m, 50.0))
    planar = graph.add("planar", fit_planar, a, priority=prio["planar"])
    spatial = graph.add("spatial", fit_spatial, a, priority=prio["spatial"])
    return graph.add_local("models", _models, kelvin, planar, spatial)


def fit_models(a: Analysis, methods: tuple[str, ...] = ("output_error", "ls", "tls"), *,
               done: dict[str, ModelResult] | None = None, workers: int | None = 1) -> Models:
    """All models of one test (``done``: 1D fits already made, by report name).

    ``workers`` > 1 (``None``: one per CPU) runs the fits in that many worker processes; the
    results are the same bit for bit.
    """
    with TaskGraph(workers) as graph:
        return graph.result(add_model_tasks(graph, a, methods, done=done))


def _ci(result: ident.Identification) -> dict[str, list[float]]:
    return {k: [float(v[0]), float(v[1])] for k, v in result.confidence_intervals.items()}


def models_report(models: Models) -> dict[str, Any]:
    """The ``models`` section of report.json."""
    out: dict[str, Any] = {}
    for name, r in models.kelvin.items():
        i = r.identification
        out[name] = {
            "method": r.method,
            "params": {k: float(v) for k, v in i.params.items()},
            "confidence_95": _ci(i),
            "natural_frequency_hz": float(i.natural_frequency_hz),
            "damping_ratio": float(i.damping_ratio),
            "max_crush_m": float(r.response.max_crush_m),
            "t_max_crush_s": float(r.response.t_max_crush_s),
            "rebound_speed_mps": float(max(0.0, -r.response.separation_velocity_mps))
            if math.isfinite(r.response.separation_velocity_mps) else None,
            "rmse": r.comparison.rmse(),
            "iso18571": float(r.comparison.iso18571),
            "iso18571_scores": r.comparison.iso(),
            "fit_window_s": [float(v) for v in i.window_s],
            "warnings": list(i.warnings) + r.notes,
            "notes": list(i.notes),
        }
    if models.planar is not None:
        pr = models.planar
        out["planar"] = {
            "method": pr.identification.method,
            "params": {k: float(v) for k, v in pr.params.items()},
            "not_identified": dict(pr.identification.not_identified),
            "rmse": {"accel_x_g": pr.rmse_accel_x_g, "accel_y_g": pr.rmse_accel_y_g},
            "iso18571_x": float(pr.iso18571_x),
            "iso18571_y": float(pr.iso18571_y),
            "warnings": list(pr.identification.warnings),
        }
    if models.spatial is not None:
        sp = models.spatial
        out["spatial_3d"] = {
            "method": sp.method,
            "params": {k: float(v) for k, v in sp.params.items()},
            "not_identified": dict(sp.not_identified),
            "warnings": list(sp.warnings),
        }
    return out
