"""The signal analysis of one recorded test, as plain data: filtering, contact, kinematics,
frames, pulse approximations.

:func:`analyze_signals` is pure (a :class:`CrashTest` in, an :class:`Analysis` out) and is what
both the offline ``analyze`` command and the node pipeline call, so their numbers agree;
:func:`crash_pipeline.report.document.report_dict` turns it into ``report.json``.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from crash_pipeline.core import kinematics as kin
from crash_pipeline.core.cfc import CFCWarning, cfc_filter
from crash_pipeline.core.cg import cg_acceleration, cg_channel_plan, raw_longitudinal_accel
from crash_pipeline.core.frames import PlanarKinematics, integrate_planar
from crash_pipeline.core.kinematics import kinematics_summary
from crash_pipeline.core.pulse import (
    equivalent_square_wave_g,
    fit_gaussian_sum,
    fit_polynomial,
    integrate_fit,
)
from crash_pipeline.core.record import CrashTest
from crash_pipeline.core.units import STANDARD_GRAVITY_MPS2 as G
from crash_pipeline.errors import CrashInputError
from crash_pipeline.workflow.checks import (
    check_sample_rate,
    check_units,
    clipping_notes,
    measured_channels,
)
from crash_pipeline.workflow.config import AnalysisConfig, load_config

__all__ = ["Analysis", "AnalysisConfig", "PulseFits", "analyze_signals",
           "cg_accel", "cg_acceleration", "cg_channel_plan", "kinematics_summary", "load_config",
           "pulse_fit_results", "raw_longitudinal_accel", "with_pulse_fits"]

#: what :func:`pulse_fit_results` gives: figures, fitted pulses and their crush, by fit name
PulseFits = tuple[dict[str, dict[str, float]], dict[str, np.ndarray], dict[str, np.ndarray]]


@dataclass
class Analysis:
    """Everything the signal analysis computed for one test (SI units, times from record start
    unless a name says ``from contact``)."""

    test: CrashTest
    config: AnalysisConfig
    contact_time_s: float
    contact_source: str
    impact_speed_mps: float
    accel_source: str
    accel_x_raw_mps2: np.ndarray
    accel_x_cg_mps2: np.ndarray  # CFC integration class, CG (see cg_acceleration)
    filtered: dict[int, dict[str, np.ndarray]]  # cfc -> channel name -> samples
    kinematics: kin.Kinematics
    yaw_rad: np.ndarray | None
    planar: PlanarKinematics | None
    pulse_fits: dict[str, dict[str, float]]
    pulse_fit_curves: dict[str, np.ndarray]
    pulse_fit_crush_m: dict[str, np.ndarray]
    esw_g: float
    notes: list[str] = field(default_factory=list)
    #: cg_acceleration of the test per CFC class (both classes of the config), made once
    cg_mps2: dict[int, tuple[np.ndarray, np.ndarray | None, str]] = field(default_factory=dict)


def cg_accel(a: Analysis, cfc: int) -> tuple[np.ndarray, np.ndarray | None, str]:
    """:func:`cg_acceleration` of the analysed test at ``cfc``: the one the analysis made, else
    from its filtered channels (the arrays are shared: do not change them)."""
    got = a.cg_mps2.get(cfc)
    return got if got is not None else cg_acceleration(a.test, cfc, a.filtered.get(cfc))


def analyze_signals(test: CrashTest, config: AnalysisConfig | None = None, *,
                    pulse_fits: bool = True) -> Analysis:
    """Filter, detect contact, integrate, transform and approximate one test (seed ch. 4).

    ``pulse_fits=False`` leaves the pulse approximations for :func:`pulse_fit_results` and
    :func:`with_pulse_fits` (analyze and the replay compute them beside the other fits: they
    are not needed to start the pipeline).
    """
    config = config or load_config()
    if "x" not in test.accel_axes:
        raise CrashInputError(test.source, "parameter 'accel_axes' lacks 'x': a frontal or "
                                           "oblique crash needs the longitudinal acceleration")
    notes: list[str] = list(test.warnings)
    rate = test.sample_rate_hz
    raw = measured_channels(test)
    check_sample_rate(test, config)
    notes += clipping_notes(test)
    filtered: dict[int, dict[str, np.ndarray]] = {}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", CFCWarning)
        for cfc in sorted({config.integration_cfc, config.total_vehicle_cfc}):
            filtered[cfc] = {name: cfc_filter(x, rate, cfc) for name, x in raw.items()}
    for w in caught:
        notes.append(f"CFC: {w.message}")
        warnings.warn(f"{test.source}: {w.message}", CFCWarning, stacklevel=2)

    ax_raw = raw_longitudinal_accel(test)
    # from the channels just filtered: each is filtered once per class
    cg = {cfc: cg_acceleration(test, cfc, filtered[cfc]) for cfc in filtered}
    ax, ay, accel_source = cg[config.integration_cfc]
    if test.params.contact_time_s is not None:
        contact, contact_source = float(test.params.contact_time_s), "parameter contact_time_s"
    else:
        try:
            # detect_contact counts from the first sample it is given: the window's
            contact = float(test.t_s[0]) + kin.detect_contact(
                ax_raw, rate, threshold_g=config.contact_threshold_g)
        except ValueError as err:
            raise CrashInputError(test.source, f"cannot detect the contact instant ({err}); "
                                               "give parameter 'contact_time_s'") from None
        contact_source = "detected from the data (kinematics.detect_contact)"
    if not test.t_s[0] <= contact < test.t_s[-1]:
        span = "analysed window" if test.is_cropped else "record"
        raise CrashInputError(test.source, f"contact_time_s = {contact:g} s lies outside the "
                                           f"{span} ({test.t_s[0]:g} .. {test.t_s[-1]:g} s)")
    v0 = test.impact_speed_mps(contact)
    gyro_z = (filtered[config.integration_cfc]["gyro_z_radps"] if "z" in test.gyro_axes
              else None)
    check_units(test, ax, ay, gyro_z, contact, v0)
    k = kin.integrate_kinematics(test.t_s, ax, v0, contact)
    if not math.isfinite(k.t_zero_velocity_s):
        notes.append("the velocity never reaches zero in the record (the vehicle does not stop: "
                     "vehicle-to-vehicle, moving barrier or ride-down): max_crush_m is the CG "
                     "travel up to the end of the pulse, not a structural crush")

    yaw = None
    if "z" in test.gyro_axes:
        yaw = kin.yaw_angle(test.t_s, filtered[config.integration_cfc]["gyro_z_radps"], contact)
    planar = None
    if yaw is not None and ay is not None:
        planar = integrate_planar(test.t_s, ax, ay,
                                  filtered[config.integration_cfc]["gyro_z_radps"], v0,
                                  test.params.impact_angle_deg, contact)
    elif yaw is None:
        notes.append("no yaw gyro (gyro_axes lacks 'z'): no yaw angle, no global-frame "
                     "kinematics")

    fits, curves, crushes = (_pulse_fits(test, ax_raw, contact, v0, k, config) if pulse_fits
                             else ({}, {}, {}))
    esw = equivalent_square_wave_g(v0, k.max_crush_m) if k.max_crush_m > 0 else math.nan
    return Analysis(test=test, config=config, contact_time_s=contact,
                    contact_source=contact_source, impact_speed_mps=v0,
                    accel_source=accel_source, accel_x_raw_mps2=ax_raw, accel_x_cg_mps2=ax,
                    filtered=filtered,
                    kinematics=k, yaw_rad=yaw, planar=planar, pulse_fits=fits,
                    pulse_fit_curves=curves, pulse_fit_crush_m=crushes, esw_g=esw,
                    notes=notes, cg_mps2=cg)


def pulse_fit_results(a: Analysis) -> PulseFits:
    """The pulse approximations of an analysis made with ``pulse_fits=False``."""
    return _pulse_fits(a.test, a.accel_x_raw_mps2, a.contact_time_s, a.impact_speed_mps,
                       a.kinematics, a.config)


def with_pulse_fits(a: Analysis, fits: PulseFits) -> Analysis:
    """A copy of ``a`` holding the pulse approximations ``fits`` (``a`` is left as it is: it
    may be on its way to a worker)."""
    return dataclasses.replace(a, pulse_fits=fits[0], pulse_fit_curves=fits[1],
                               pulse_fit_crush_m=fits[2])


def _pulse_fits(test: CrashTest, ax_raw: np.ndarray, contact: float, v0: float,
                k: kin.Kinematics, config: AnalysisConfig
                ) -> tuple[dict[str, dict[str, float]], dict[str, np.ndarray],
                           dict[str, np.ndarray]]:
    """Seed 4.2.3: Gaussian-sum and polynomial fits of the raw pulse, integrated, compared."""
    end = k.t_pulse_end_s if math.isfinite(k.t_pulse_end_s) else config.event_window_s
    t_end = min(contact + max(end, 0.02), test.t_s[-1])
    fits: dict[str, dict[str, float]] = {}
    curves: dict[str, np.ndarray] = {}
    crushes: dict[str, np.ndarray] = {}
    makers = {
        f"gaussian{config.gaussian_terms}": lambda: fit_gaussian_sum(
            test.t_s, ax_raw, config.gaussian_terms, t_start_s=contact, t_end_s=t_end),
        f"polynomial{config.polynomial_degree}": lambda: fit_polynomial(
            test.t_s, ax_raw, config.polynomial_degree, t_start_s=contact, t_end_s=t_end),
    }
    for name, make in makers.items():
        fit = make()
        fk = integrate_fit(fit, test.t_s, v0, contact)
        inside = (test.t_s >= contact) & (test.t_s <= t_end)
        curves[name] = np.where(inside, fit.predict(test.t_s), 0.0)
        crushes[name] = np.asarray(fk.crush_m)
        fits[name] = {
            "rmse_vs_raw_g": float(fit.rmse / G),
            "max_crush_m": float(fk.max_crush_m),
            "t_max_crush_s": float(fk.t_max_crush_s),
            "d_max_crush_vs_cfc180_m": float(fk.max_crush_m - k.max_crush_m),
            "d_t_max_crush_vs_cfc180_s": float(fk.t_max_crush_s - k.t_max_crush_s),
        }
    return fits, curves, crushes
