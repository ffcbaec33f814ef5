"""Randomised suites of labelled synthetic crash tests, for scoring a diagnosis (PHYSICS.md §9).

Each case is a widely randomised test (vehicle, speed, angle, structure, sensor chain, pre-trigger
length, sensor mounting) that is either *clean* (only the baseline physics) or carries *one*
effect at a plausible strength. The label is in ``Scenario.case`` and the truth sidecar's
``case``: ``{"suite", "seed", "index", "label", "background"}``. ``label`` is ``"clean"`` or the
effect name (what a top-1 score compares with), ``background`` the effects present on purpose
besides it (rolling resistance after separation); the truth's ``effects`` lists everything
present (so a selected effect outside it is a false positive).

Case ``index`` of a suite depends only on ``(seed, index)``: ``suite(n, seed)[:m] ==
suite(m, seed)``. Labels cycle through a seeded permutation of the label list, so any
``len(labels)`` consecutive cases hold each label once.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from .generate import simulate
from .scenario import PlanarPoint, PlanarSetup, Scenario, with_effect
from .sensors import G, Mode, SensorModel

__all__ = [
    "FRONTAL_LABELS",
    "OBLIQUE_LABELS",
    "frontal_case",
    "frontal_suite",
    "oblique_case",
    "oblique_clean_suite",
    "oblique_suite",
    "write_suite",
]

OBLIQUE_LABELS = (
    "clean", "barrier_friction", "hysteresis", "stiffness_hardening", "rate_damping",
    "sensor_lever_arm", "time_offset", "accel_bias", "rolling_resistance",
)
FRONTAL_LABELS = (
    "clean", "hysteresis", "stiffness_hardening", "rate_damping", "second_mass", "accel_bias",
    "sensor_lever_arm", "time_offset",
)
_OBLIQUE_TAG, _FRONTAL_TAG = 0x0B1, 0xF20


#: a smooth force onset over at least this crush is listed as background physics
SOFT_ONSET_BACKGROUND_M = 0.005


def _label(labels: tuple[str, ...], seed: int, index: int, tag: int) -> str:
    block, pos = divmod(index, len(labels))
    perm = np.random.default_rng([seed, block, tag, 1]).permutation(len(labels))
    return labels[int(perm[pos])]


def _u(rng: np.random.Generator, lo: float, hi: float) -> float:
    return float(rng.uniform(lo, hi))


def _ur(rng: np.random.Generator, lo: float, hi: float, step: float) -> float:
    """Uniform, rounded to ``step``: stated values look like a test report's (and are exact)."""
    return round(round(_u(rng, lo, hi) / step) * step, 10)


def _sign(rng: np.random.Generator) -> float:
    return float(rng.choice([-1.0, 1.0]))


def _position(rng: np.random.Generator, x: tuple[float, float],
              y: tuple[float, float]) -> tuple[float, float, float]:
    """A stated accelerometer position from the CG, to the millimetre."""
    return (_ur(rng, *x, 0.001), _ur(rng, *y, 0.001), _ur(rng, -0.2, 0.2, 0.001))


def _sensor_model(rng: np.random.Generator, full_scale_g: float) -> SensorModel:
    """The default chain (PHYSICS.md §6) with every strength and mode drawn around it."""
    ring = _u(rng, 0.6, 1.5)
    modes = tuple(
        Mode(
            m.freq_hz * _u(rng, 0.85, 1.15),
            m.damping_ratio * _u(rng, 0.7, 1.4),
            tuple(tuple(g * ring * _u(rng, 0.8, 1.2) for g in row) for row in m.gains),  # type: ignore[misc]
        )
        for m in SensorModel().modes
    )
    noise = _u(rng, 0.6, 1.5)
    return SensorModel(
        accel_full_scale_mps2=full_scale_g * G,
        noise_floor_mps2=_u(rng, 0.01, 0.04) * G,
        crash_noise_rel=tuple(x * noise for x in SensorModel().crash_noise_rel),  # type: ignore[arg-type]
        modes=modes,
        transverse_sensitivity=_u(rng, 0.005, 0.03),
    )


def _full_scale_g(peak_mps2: float) -> float:
    """The smallest usual DAS range that keeps the pulse and its ringing unclipped."""
    for fs_g in (100.0, 200.0, 500.0):
        if 2.0 * peak_mps2 < fs_g * G:
            return fs_g
    return 1000.0


def _pre_run(sc: Scenario) -> tuple[float, float]:
    """Maximum crush and peak CG deceleration of ``sc`` (true motion of the first 0.4 s)."""
    fs = float(sc.sample_rate_hz)
    t = np.arange(min(sc.n_samples, int(0.4 * fs) + int(sc.contact_time_s * fs))) / fs
    traj, _ = simulate(sc, t, sc.contact_time_s)
    return float(traj.crush_m.max()), float(np.abs(traj.acc_body_mps2).max())


def _lever_offsets(rng: np.random.Generator) -> dict[str, list[float]]:
    out = {}
    for key in ("sensor1_offset_m", "sensor2_offset_m"):
        r, phi = _u(rng, 0.2, 0.5), _u(rng, 0.0, 2.0 * math.pi)
        out[key] = [r * math.cos(phi), r * math.sin(phi), 0.0]
    return out


def _bias(rng: np.random.Generator) -> dict[str, list[float]]:
    # one offset per axis common to both transducers (a tilt, a shared supply), plus their own
    common = [_sign(rng) * _u(rng, 0.15, 0.6), _sign(rng) * _u(rng, 0.15, 0.6)]
    out = {}
    for key in ("sensor1_mps2", "sensor2_mps2"):
        out[key] = [common[0] + _u(rng, -0.05, 0.05), common[1] + _u(rng, -0.05, 0.05),
                    _u(rng, -0.2, 0.2)]
    return out


def _rolling(rng: np.random.Generator, lo: float, hi: float) -> dict[str, float]:
    before = _u(rng, 0.005, 0.02) if rng.uniform() < 0.3 else 0.0
    return {"mu": _u(rng, lo, hi), "mu_before_contact": before}


def _hardening(rng: np.random.Generator, k: float, x_max: float) -> dict[str, object]:
    if rng.uniform() < 0.3:
        return {"mode": "power", "crush_m": _u(rng, 0.9, 1.3) * x_max, "exponent": 2.0}
    return {"mode": "piecewise", "crush_m": _u(rng, 0.45, 0.7) * x_max,
            "k2_n_per_m": _u(rng, 0.4, 1.2) * k}


def _finish(sc: Scenario, rng: np.random.Generator, label: str, background: list[str],
            suite: str, seed: int, index: int) -> Scenario:
    """Label the case, and give it a randomised sensor chain whose range fits its pulse."""
    if sc.onset_m >= SOFT_ONSET_BACKGROUND_M:
        # the smooth onset is physics every case has; listed so that finding it is no error
        background = [*background, "soft_onset"]
    case = {"suite": suite, "seed": seed, "index": index, "label": label,
            "background": background}
    sensors = _sensor_model(rng, _full_scale_g(_pre_run(sc)[1]))
    return dataclasses.replace(sc, case=case, sensors=sensors)


def oblique_case(seed: int, index: int = 0) -> Scenario:
    """Case ``index`` of :func:`oblique_suite` ``(., seed)``: an oblique barrier test."""
    rng = np.random.default_rng([seed, index, _OBLIQUE_TAG])
    label = _label(OBLIQUE_LABELS, seed, index, _OBLIQUE_TAG)
    m = _ur(rng, 900.0, 1800.0, 1.0)
    size = (m - 900.0) / 900.0  # 0 (a supermini) .. 1 (a large saloon)
    length = round((3.6 + 1.3 * size) * _u(rng, 0.97, 1.03), 2)
    width = round((1.58 + 0.27 * size) * _u(rng, 0.97, 1.03), 2)
    cg_front = round(length * _u(rng, 0.40, 0.46), 2)  # front-heavy: engine ahead of the CG
    iz = round(m * (length**2 + width**2) / 12.0 * _u(rng, 0.8, 1.0), -1)
    k = 1.0e6 * (m / 900.0) * _u(rng, 0.6, 1.6)
    c = 2.0 * _u(rng, 0.04, 0.2) * math.sqrt(k * m)
    half = width / 2.0
    setup = PlanarSetup(
        points=(
            PlanarPoint("front_left", cg_front - 0.02, half - 0.02, 1.0),
            PlanarPoint("side_left", cg_front - 0.45 * length, half, _u(rng, 0.4, 0.8)),
            PlanarPoint("rear_left", cg_front - length + 0.05, half - 0.03, _u(rng, 0.4, 0.8)),
        ),
        friction=0.0,
    )
    stated = {"yaw_inertia_kgm2": iz, "vehicle_length_m": length, "vehicle_width_m": width,
              "cg_to_front_m": cg_front}
    if rng.uniform() < 0.5:
        stated = {}
    sc = Scenario(
        test_id=f"oblique_{seed}_{index:03d}",
        mass_kg=m,
        speed_mps=_ur(rng, 20.0, 30.0, 0.01),
        angle_deg=_ur(rng, 15.0, 25.0, 0.1),
        model="planar",
        k_n_per_m=k,
        c_ns_per_m=c,
        onset_m=_u(rng, 0.01, 0.05),
        contact_time_s=_ur(rng, 0.01, 0.05, 1e-4),
        sensor1_position_m=_position(rng, (-0.6, 0.3), (0.05, 0.4)),
        sensor2_position_m=_position(rng, (-0.6, 0.3), (-0.4, -0.05)),
        yaw_inertia_kgm2=iz,
        yaw_damping_time_s=_u(rng, 0.3, 0.8),
        vertical_coupling=_u(rng, 0.1, 0.2),
        planar=setup,
        substeps=4,
        seed=int(rng.integers(2**31)),
        description="SYNTHETIC randomised oblique barrier test (crash_pipeline.bench.suites).",
        stated_geometry=stated,
    )
    x_max = _pre_run(sc)[0] if label == "stiffness_hardening" else 0.0
    background: list[str] = []
    v_n = sc.speed_mps * math.sin(math.radians(sc.angle_deg))
    if label == "clean":
        if rng.uniform() < 0.5:  # a little rolling resistance after separation, no more
            sc = with_effect(sc, "rolling_resistance", mu=_u(rng, 0.01, 0.03),
                             mu_before_contact=0.0)
            background.append("rolling_resistance")
    elif label == "barrier_friction":
        sc = with_effect(sc, label, mu=_u(rng, 0.15, 0.45))
    elif label == "hysteresis":
        sc = with_effect(sc, label, unload_stiffness_n_per_m=_u(rng, 4.0, 15.0) * k,
                         exponent=_u(rng, 1.0, 2.0))
    elif label == "stiffness_hardening":
        sc = with_effect(sc, label, **_hardening(rng, k, x_max))  # type: ignore[arg-type]
    elif label == "rate_damping":
        sc = with_effect(sc, label, c2_ns2_per_m2=_u(rng, 0.3, 1.0) * c / v_n)
    elif label == "sensor_lever_arm":
        sc = with_effect(sc, label, **_lever_offsets(rng))
    elif label == "time_offset":
        sc = with_effect(sc, label, offset_s=_sign(rng) * _u(rng, 0.001, 0.005))
    elif label == "accel_bias":
        sc = with_effect(sc, label, **_bias(rng))
    elif label == "rolling_resistance":
        sc = with_effect(sc, label, **_rolling(rng, 0.1, 0.3))
    return _finish(sc, rng, label, background, "oblique", seed, index)


def frontal_case(seed: int, index: int = 0) -> Scenario:
    """Case ``index`` of :func:`frontal_suite` ``(., seed)``: a frontal barrier or pole test."""
    rng = np.random.default_rng([seed, index, _FRONTAL_TAG])
    label = _label(FRONTAL_LABELS, seed, index, _FRONTAL_TAG)
    m = _ur(rng, 800.0, 2000.0, 1.0)
    pole = bool(rng.uniform() < 0.4)
    fn = _u(rng, 2.5, 5.0) if pole else _u(rng, 4.0, 7.0)  # natural frequency, Hz
    k = m * (2.0 * math.pi * fn) ** 2
    c = 2.0 * _u(rng, 0.1, 0.35) * math.sqrt(k * m)
    size = (m - 800.0) / 1200.0
    length = (3.6 + 1.4 * size) * _u(rng, 0.97, 1.03)
    width = (1.58 + 0.3 * size) * _u(rng, 0.97, 1.03)
    sc = Scenario(
        test_id=f"frontal_{seed}_{index:03d}",
        mass_kg=m,
        speed_mps=_ur(rng, 6.0, 16.0, 0.01),
        k_n_per_m=k,
        c_ns_per_m=c,
        onset_m=_u(rng, 0.01, 0.04) if pole else _u(rng, 0.0, 0.015),
        contact_time_s=_ur(rng, 0.01, 0.05, 1e-4),
        sensor1_position_m=_position(rng, (-0.5, 0.3), (0.0, 0.3)),
        sensor2_position_m=_position(rng, (-0.5, 0.3), (-0.3, 0.0)),
        yaw_inertia_kgm2=m * (length**2 + width**2) / 12.0 * _u(rng, 0.8, 1.0),
        contact_lateral_offset_m=_u(rng, -0.1, 0.1),
        yaw_damping_time_s=_u(rng, 0.3, 0.6),
        vertical_coupling=_u(rng, 0.1, 0.25),
        seed=int(rng.integers(2**31)),
        description="SYNTHETIC randomised frontal "
        f"{'pole' if pole else 'rigid barrier'} test (crash_pipeline.bench.suites).",
    )
    x_max = _pre_run(sc)[0] if label in ("stiffness_hardening", "second_mass") else 0.0
    # every frontal case rolls (or brakes) to rest after separation
    sc = with_effect(sc, "rolling_resistance", **_rolling(rng, 0.01, 0.3))
    v0 = sc.speed_mps
    if label == "hysteresis":
        sc = with_effect(sc, label, unload_stiffness_n_per_m=_u(rng, 3.0, 15.0) * k,
                         exponent=_u(rng, 1.0, 2.0))
    elif label == "stiffness_hardening":
        sc = with_effect(sc, label, **_hardening(rng, k, x_max))  # type: ignore[arg-type]
    elif label == "rate_damping":
        sc = with_effect(sc, label, c2_ns2_per_m2=_u(rng, 0.15, 0.5) * c / v0)
    elif label == "second_mass":
        m2 = _u(rng, 0.08, 0.15) * m
        mr = m2 * (m - m2) / m
        k12 = mr * (2.0 * math.pi * _u(rng, 10.0, 20.0)) ** 2
        kb = _u(rng, 2.0, 5.0) * k
        sc = with_effect(sc, label, mass_kg=m2, k_n_per_m=k12,
                         c_ns_per_m=2.0 * _u(rng, 0.05, 0.15) * math.sqrt(k12 * mr),
                         gap_m=_u(rng, 0.5, 0.8) * x_max, barrier_k_n_per_m=kb,
                         barrier_c_ns_per_m=0.01 * kb, barrier_unload_stiffness_n_per_m=10 * kb)
    elif label == "accel_bias":
        sc = with_effect(sc, label, **_bias(rng))
    elif label == "sensor_lever_arm":
        # a visible yaw needs an off-centre contact
        sc.contact_lateral_offset_m = _sign(rng) * _u(rng, 0.05, 0.12)
        off = [_u(rng, -0.4, 0.4), _sign(rng) * _u(rng, 0.15, 0.4), 0.0]
        sc = with_effect(sc, label, sensor1_offset_m=off, sensor2_offset_m=off)
    elif label == "time_offset":
        sc = with_effect(sc, label, offset_s=_sign(rng) * _u(rng, 0.001, 0.004))
    return _finish(sc, rng, label, ["rolling_resistance"], "frontal", seed, index)


def oblique_suite(n: int, seed: int) -> list[Scenario]:
    """``n`` randomised oblique barrier tests: 20-30 m/s, 15-25 deg, 900-1800 kg."""
    return [oblique_case(seed, i) for i in range(n)]


def oblique_clean_suite(n: int, seed: int) -> list[Scenario]:
    """``n`` clean oblique tests, the clean case of each of the first ``n`` label blocks of
    :func:`oblique_suite` ``(., seed)``: what a false-positive rate is measured on."""
    k = len(OBLIQUE_LABELS)
    return [oblique_case(seed, b * k + next(i for i in range(k) if _label(
        OBLIQUE_LABELS, seed, b * k + i, _OBLIQUE_TAG) == "clean")) for b in range(n)]


def frontal_suite(n: int, seed: int) -> list[Scenario]:
    """``n`` randomised frontal barrier/pole tests: 6-16 m/s, 800-2000 kg."""
    return [frontal_case(seed, i) for i in range(n)]


def write_suite(cases: Iterable[Scenario], out_dir: Path, *, storage: str = "mcap",
                overwrite: bool = False) -> list[Path]:
    """Write each case as ``out_dir/<test_id>`` (bag, parameters and truth sidecar)."""
    from .export import write_synthetic  # the bag writer is only needed here

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    return [write_synthetic(sc, out_dir / sc.test_id, storage=storage, overwrite=overwrite)
            for sc in cases]
