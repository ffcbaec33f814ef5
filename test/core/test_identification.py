"""Tests of crash_pipeline.core.identification.

The synthetic truth is generated here from the Kelvin closed form (docs/method.md), written out
in this file, not from the module under test: k = 3.5e5 N/m, zeta = 0.25, m = 873 kg,
v0 = 9.833 m/s, 10 kHz. "Measured" acceleration = truth + white noise (0.5 g RMS) + decaying
ringing (3 g RMS at 230 Hz, 2 g RMS at 410 Hz), low-passed by a 4-pole zero-phase Butterworth
at 300 Hz (butter(2) run forward and backward with sosfiltfilt) to stand in for CFC 180.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.signal import butter, sosfiltfilt

from crash_pipeline.core.identification import (
    identify_3d,
    identify_kelvin,
    identify_kelvin_ls,
    identify_kelvin_output_error,
    identify_kelvin_tls,
    identify_planar,
    integrate_kinematics,
    kelvin_from_crush,
    plausibility_warnings,
)
from crash_pipeline.core.models import Kelvin3D, KelvinPlanar
from crash_pipeline.errors import CrashInputError

G = 9.80665
M_KG, V0_MPS, K_TRUE, ZETA = 873.0, 9.833, 3.5e5, 0.25
C_TRUE = 2.0 * ZETA * math.sqrt(K_TRUE * M_KG)
FS_HZ = 10_000.0
T_S = np.arange(-200, 3000) / FS_HZ          # -20 ms pre-trigger .. 300 ms, t = 0 on the grid


def kelvin_truth(t: np.ndarray, k: float = K_TRUE, c: float = C_TRUE, m: float = M_KG,
                 v0: float = V0_MPS) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Underdamped closed form with separation at F = 0 (t_sep = 2 arccos(zeta)/omega_d)."""
    w = math.sqrt(k / m)
    z = c / (2.0 * m * w)
    wd = w * math.sqrt(1.0 - z * z)
    t_sep = 2.0 * math.acos(z) / wd

    def xv(tt):
        e = np.exp(-z * w * tt)
        return (v0 / wd * e * np.sin(wd * tt),
                v0 * e * (np.cos(wd * tt) - z * w / wd * np.sin(wd * tt)))

    x, v = np.where(t >= 0, v0 * t, 0.0), np.full_like(t, v0)
    con = (t >= 0) & (t < t_sep)
    x[con], v[con] = xv(t[con])
    xs, vs = xv(np.array([t_sep]))
    post = t >= t_sep
    x[post], v[post] = xs[0] + vs[0] * (t[post] - t_sep), vs[0]
    a = np.where(con, -(k * x + c * v) / m, 0.0)
    return a, v, x


def measured_accel(seed: int, t: np.ndarray = T_S) -> np.ndarray:
    rng = np.random.default_rng(seed)
    a, _, _ = kelvin_truth(t)
    noise = 0.5 * G * rng.standard_normal(t.size)
    env = np.where(t >= 0.0, np.exp(-t / 0.15), 0.0)     # structure rings after contact
    for g_rms, f_hz in ((3.0, 230.0), (2.0, 410.0)):
        noise += g_rms * G * math.sqrt(2) * np.sin(2 * np.pi * f_hz * t
                                                   + rng.uniform(0, 2 * np.pi)) * env
    sos = butter(2, 300.0, fs=FS_HZ, output="sos")
    return sosfiltfilt(sos, a + noise)


def rel_err(ident, k: float = K_TRUE, c: float = C_TRUE) -> tuple[float, float]:
    return ident.params["k_n_per_m"] / k - 1.0, ident.params["c_ns_per_m"] / c - 1.0


def ci_contains(ident, name: str, value: float) -> bool:
    lo, hi = ident.confidence_intervals[name]
    return lo <= value <= hi


# ------------------------------------------------------------------ closed-form inversion


@pytest.mark.parametrize("zeta", [0.0, 0.02, 0.25, 0.6, 0.999, 1.0, 1.7, 5.0])
def test_kelvin_from_crush_inverts_the_closed_form(zeta: float) -> None:
    c = 2 * zeta * math.sqrt(K_TRUE * M_KG)
    w = math.sqrt(K_TRUE / M_KG)
    if zeta < 1:
        u = math.acos(zeta) / math.sqrt(1 - zeta ** 2)
    elif zeta == 1:
        u = 1.0
    else:
        u = math.acosh(zeta) / math.sqrt(zeta ** 2 - 1)
    t_m, c_m = u / w, (V0_MPS / w) * math.exp(-zeta * u)
    g = kelvin_from_crush(c_m, t_m, V0_MPS, M_KG)
    assert g.exact
    assert g.k_n_per_m == pytest.approx(K_TRUE, rel=1e-9)
    assert g.c_ns_per_m == pytest.approx(c, rel=1e-8, abs=1e-6)
    assert g.damping_ratio == pytest.approx(zeta, abs=1e-9)


def test_kelvin_from_crush_flags_a_real_pulse_shape() -> None:
    # docs/method.md: a real 35 km/h pulse, 0.55 m at 80 ms: v0 t_m / C_m = 1.4 < pi/2
    g = kelvin_from_crush(0.55, 0.080, 35 / 3.6, 1000.0)
    assert not g.exact and g.damping_ratio == 0.0 and g.warnings


# ------------------------------------------------------------------ equation-error methods


def test_ls_and_tls_exact_on_noise_free_data() -> None:
    a, v, x = kelvin_truth(T_S)
    for fun in (identify_kelvin_ls, identify_kelvin_tls):
        r = fun(T_S, a, v, x, M_KG)
        ek, ec = rel_err(r)
        assert abs(ek) < 1e-9 and abs(ec) < 1e-9, r.method
        t_sep = 2 * math.acos(ZETA) / math.sqrt(K_TRUE / M_KG * (1 - ZETA ** 2))
        assert t_sep - 3e-3 < r.window_s[1] < t_sep  # contact phase, no free-flight samples
        assert r.warnings == [] and r.identifiable == {"k_n_per_m": True, "c_ns_per_m": True}


def test_ls_and_tls_bias_on_noisy_filtered_data() -> None:
    """What is true on these data (8 noise draws): LS is close to unbiased (the noise sits mainly
    in the regressand, and integration smooths it out of x and v); the seed's unscaled TLS
    attributes the misfit to the tiny x, v columns and overestimates k by ~2 %; its CIs then miss
    the truth, which is what a bias does."""
    ls_k, tls_k, tls_miss = [], [], 0
    for seed in range(8):
        am = measured_accel(seed)
        v, x = integrate_kinematics(T_S, am, V0_MPS)
        ls = identify_kelvin_ls(T_S, am, v, x, M_KG)
        tls = identify_kelvin_tls(T_S, am, v, x, M_KG)
        ls_k.append(rel_err(ls)[0])
        tls_k.append(rel_err(tls)[0])
        tls_miss += not ci_contains(tls, "k_n_per_m", K_TRUE)
        assert abs(rel_err(ls)[1]) < 0.02 and abs(rel_err(tls)[1]) < 0.02
    assert abs(np.mean(ls_k)) < 0.005
    assert np.mean(tls_k) > 0.01 and min(tls_k) > -0.005
    assert tls_miss >= 3


def test_ls_confidence_interval_coverage_when_its_assumptions_hold() -> None:
    """Noise only in m a (exact x, v), coloured like a filtered channel: the sandwich CI must
    cover the truth ~95 % of the time (the white-noise formula would cover far less)."""
    a, v, x = kelvin_truth(T_S)
    sos = butter(2, 300.0, fs=FS_HZ, output="sos")
    hits_k = hits_c = white_hits = 0
    n = 150
    for seed in range(n):
        e = sosfiltfilt(sos, 3 * G * np.random.default_rng(100 + seed).standard_normal(T_S.size))
        r = identify_kelvin_ls(T_S, a + e, v, x, M_KG)
        hits_k += ci_contains(r, "k_n_per_m", K_TRUE)
        hits_c += ci_contains(r, "c_ns_per_m", C_TRUE)
        se = r.diagnostics["se_white_k_n_per_m"]
        white_hits += abs(r.params["k_n_per_m"] - K_TRUE) <= 1.97 * se
    assert hits_k >= 0.9 * n and hits_c >= 0.9 * n      # measured: 95.5 % and 95 %
    assert white_hits < 0.6 * n


# ------------------------------------------------------------------ output error


def test_output_error_exact_on_clean_data() -> None:
    t = T_S[T_S >= 0]
    a, _, _ = kelvin_truth(t)
    r = identify_kelvin_output_error(t, a, V0_MPS, M_KG)
    ek, ec = rel_err(r)
    assert abs(ek) < 2e-5 and abs(ec) < 2e-5
    assert r.method == "output_error" and r.n_iterations >= 1 and r.wall_time_s > 0


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_output_error_recovers_k_and_c_on_noisy_filtered_data(seed: int) -> None:
    am = measured_accel(seed)
    r = identify_kelvin_output_error(T_S, am, V0_MPS, M_KG)
    ek, ec = rel_err(r)
    assert abs(ek) < 0.02 and abs(ec) < 0.02
    assert ci_contains(r, "k_n_per_m", K_TRUE) and ci_contains(r, "c_ns_per_m", C_TRUE)
    # the CIs are informative, not just wide
    for nm, val in (("k_n_per_m", K_TRUE), ("c_ns_per_m", C_TRUE)):
        lo, hi = r.confidence_intervals[nm]
        assert (hi - lo) / 2 < 0.05 * val
    assert r.warnings == []
    assert r.natural_frequency_hz == pytest.approx(math.sqrt(K_TRUE / M_KG) / (2 * math.pi),
                                                   rel=0.02)
    assert r.damping_ratio == pytest.approx(ZETA, rel=0.03)


def test_output_error_converges_from_a_poor_start() -> None:
    am = measured_accel(0)
    good = identify_kelvin_output_error(T_S, am, V0_MPS, M_KG)
    poor = identify_kelvin_output_error(T_S, am, V0_MPS, M_KG,
                                        x0={"k_n_per_m": 3 * K_TRUE, "c_ns_per_m": 0.3 * C_TRUE})
    for nm in ("k_n_per_m", "c_ns_per_m"):
        assert poor.params[nm] == pytest.approx(good.params[nm], rel=1e-4)


def test_output_error_fit_to_subset_and_dispatcher() -> None:
    am = measured_accel(1)
    r = identify_kelvin("output_error", T_S, am, V0_MPS, M_KG, fit_to=("velocity", "crush"))
    assert max(map(abs, rel_err(r))) < 0.03
    for method in ("ls", "tls"):
        assert identify_kelvin(method, T_S, am, V0_MPS, M_KG).method == method
    json.dumps(r.to_dict())  # report-ready
    with pytest.raises(CrashInputError):
        identify_kelvin("lm", T_S, am, V0_MPS, M_KG)
    with pytest.raises(CrashInputError):
        identify_kelvin_output_error(T_S, am, V0_MPS, M_KG, fit_to=("jerk",))


# ------------------------------------------------------------------ plausibility


def test_plausibility_flags_the_seed_stiffness() -> None:
    # seed ch. 6: K_x = 14,667 N/m, C_x = 1,930 N s/m for 873 kg, 35 km/h, 0.50 m max crush
    w = plausibility_warnings({"k_n_per_m": 14_667.0, "c_ns_per_m": 1_930.0}, 873.0, 9.833,
                              0.5016)
    assert any("implausible" in s for s in w)
    assert any("maximum crush" in s for s in w)    # the model would crush ~1.7 m
    w = plausibility_warnings({"k_n_per_m": 14_667.0, "c_ns_per_m": 1_930.0}, 873.0, 9.833,
                              0.5016, t_max_crush_s_measured=0.07458)   # Table 7.1
    assert any("time of maximum crush" in s for s in w)


def test_plausibility_quiet_for_a_plausible_fit() -> None:
    am = measured_accel(0)
    r = identify_kelvin_output_error(T_S, am, V0_MPS, M_KG)
    _, _, x = kelvin_truth(T_S)
    assert plausibility_warnings(r.params, M_KG, V0_MPS, float(x.max()),
                                 confidence_intervals=r.confidence_intervals,
                                 t_max_crush_s_measured=float(T_S[np.argmax(x)])) == []


def test_plausibility_other_flags() -> None:
    base = {"k_n_per_m": K_TRUE, "c_ns_per_m": C_TRUE}
    cmax = 0.35
    assert any("overdamped" in s for s in plausibility_warnings(
        base | {"c_ns_per_m": 3 * 2 * math.sqrt(K_TRUE * M_KG)}, M_KG, V0_MPS, cmax))
    assert any("undamped" in s for s in plausibility_warnings(
        base | {"c_ns_per_m": 10.0}, M_KG, V0_MPS, cmax))
    assert any("lower bound" in s for s in plausibility_warnings(
        base | {"c_ns_per_m": 0.0}, M_KG, V0_MPS, cmax))
    assert any("wider than the estimate" in s for s in plausibility_warnings(
        base, M_KG, V0_MPS, cmax, confidence_intervals={"c_ns_per_m": (-2e4, 3e4)}))


# ------------------------------------------------------------------ planar and 3D

M_OBL, V0_OBL, TH_OBL = 893.0, 104 / 3.6, math.radians(20.0)
PLANAR = dict(k_x_n_per_m=4e5, c_x_ns_per_m=9e3, k_y_n_per_m=2e5, c_y_ns_per_m=6e3)
T_OBL = np.arange(0, 3000) / FS_HZ


def test_planar_oblique_recovers_all_translational_parameters() -> None:
    r = np.sin(np.pi * np.clip(T_OBL, 0, 0.2) / 0.2) * 2.0        # prescribed yaw rate
    resp = KelvinPlanar(**PLANAR, mass_kg=M_OBL).simulate(T_OBL, V0_OBL, TH_OBL,
                                                         yaw_rate_radps=r)
    for method in ("output_error", "ls", "tls"):
        res = identify_planar(T_OBL, resp.accel_body_mps2, M_OBL, V0_OBL, TH_OBL,
                              yaw_rate_radps=r, method=method)
        for name, val in PLANAR.items():
            assert res.params[name] == pytest.approx(val, rel=2e-3), (method, name)
        assert res.identifiable["k_yaw_nm_per_rad"] is False
        assert "i_zz_kgm2" in res.not_identified["k_yaw_nm_per_rad"]
        assert "k_yaw_nm_per_rad" not in res.params


def test_planar_frontal_lateral_and_yaw_not_identifiable() -> None:
    am = measured_accel(0)
    lat = 0.8 * G * np.random.default_rng(5).standard_normal(T_S.size)   # noise only
    res = identify_planar(T_S, np.column_stack([am, lat]), M_KG, V0_MPS, 0.0,
                          yaw_rate_radps=np.zeros(T_S.size))
    assert res.params["k_x_n_per_m"] == pytest.approx(K_TRUE, rel=0.02)
    for nm in ("k_y_n_per_m", "c_y_ns_per_m", "k_yaw_nm_per_rad", "c_yaw_nms_per_rad"):
        assert res.identifiable[nm] is False and nm not in res.params
    assert "no y impact velocity" in res.not_identified["k_y_n_per_m"]


def test_planar_dynamic_yaw_is_identified_when_measured() -> None:
    mdl = KelvinPlanar(**PLANAR, mass_kg=M_OBL, i_zz_kgm2=1200.0, k_yaw_nm_per_rad=3e5,
                       c_yaw_nms_per_rad=4e3, contact_point_body_m=(1.6, 0.3))
    t = T_OBL[::2]
    resp = mdl.simulate(t, V0_OBL, TH_OBL)
    res = identify_planar(t, resp.accel_body_mps2, M_OBL, V0_OBL, TH_OBL,
                          yaw_rate_radps=resp.yaw_rate_radps, i_zz_kgm2=1200.0,
                          contact_point_body_m=(1.6, 0.3), method="ls")
    assert res.params["k_yaw_nm_per_rad"] == pytest.approx(3e5, rel=1e-3)
    assert res.params["c_yaw_nms_per_rad"] == pytest.approx(4e3, rel=1e-2)
    assert res.identifiable["k_yaw_nm_per_rad"]


def test_3d_reports_missing_gyro_axes_and_never_copies_yaw() -> None:
    r = np.sin(np.pi * np.clip(T_OBL, 0, 0.2) / 0.2) * 2.0
    planar = KelvinPlanar(**PLANAR, mass_kg=M_OBL).simulate(T_OBL, V0_OBL, TH_OBL,
                                                           yaw_rate_radps=r)
    acc3 = np.column_stack([planar.accel_body_mps2, np.zeros(T_OBL.size)])
    res = identify_3d(T_OBL, acc3, M_OBL, V0_OBL, TH_OBL, gyro_radps={"z": r}, method="ls",
                      inertia_kgm2=[400.0, 1500.0, 1200.0], contact_point_body_m=(1.6, 0, 0))
    for rot in ("roll", "pitch"):
        for kind in ("k", "c"):
            nm = f"{kind}_{rot}_{'nm_per_rad' if kind == 'k' else 'nms_per_rad'}"
            assert res.identifiable[nm] is False and nm not in res.params
            assert "gyro" in res.not_identified[nm]
    assert res.identifiable["k_z_n_per_m"] is False
    assert "no z impact velocity" in res.not_identified["k_z_n_per_m"]
    assert any("never copied" in w for w in res.warnings)
    # had roll/pitch been set from the yaw rate, the frame transform (and x, y) would differ
    ref = identify_planar(T_OBL, planar.accel_body_mps2, M_OBL, V0_OBL, TH_OBL,
                          yaw_rate_radps=r, method="ls")
    for name in PLANAR:
        assert res.params[name] == pytest.approx(ref.params[name], rel=1e-9)


def test_3d_rotational_parameters_identified_with_full_gyro() -> None:
    """With all three rates measured (what the reference test lacks) roll/pitch/yaw elements
    are determined: contact point above the CG gives a pitch moment, offset gives yaw/roll."""
    kr, cr = (2e5, 4e5, 3e5), (2e3, 5e3, 4e3)
    mdl = Kelvin3D(4e5, 9e3, 2e5, 6e3, 1e5, 1e3, M_OBL, inertia_kgm2=[400.0, 1500.0, 1200.0],
                   k_rot_nm_per_rad=kr, c_rot_nms_per_rad=cr,
                   contact_point_body_m=(1.6, 0.3, 0.2))
    t = T_OBL[::4]
    s = mdl.simulate(t, V0_OBL, TH_OBL)
    gyro = {ax: s.body_rates_radps[:, i] for i, ax in enumerate("xyz")}
    res = identify_3d(t, s.accel_body_mps2, M_OBL, V0_OBL, TH_OBL, gyro_radps=gyro,
                      method="ls", inertia_kgm2=[400.0, 1500.0, 1200.0],
                      contact_point_body_m=(1.6, 0.3, 0.2))
    for rot, k, c in zip(("roll", "pitch", "yaw"), kr, cr, strict=True):
        assert res.params[f"k_{rot}_nm_per_rad"] == pytest.approx(k, rel=0.02), rot
        assert res.params[f"c_{rot}_nms_per_rad"] == pytest.approx(c, rel=0.05), rot


def test_the_hac_statistics_use_scipy_s_correlation_and_t_quantile() -> None:
    # statistics.py avoids importing scipy.signal and scipy.stats (start-up); what it computes
    # instead must be theirs: the full cross-correlation (direct sum) and Student's t quantile
    import scipy.signal
    import scipy.stats

    from crash_pipeline.core.identification import statistics

    rng = np.random.default_rng(11)
    for n, m in [(1, 1), (2, 7), (500, 500), (3001, 3001), (777, 31)]:
        x, y = rng.normal(size=n), rng.normal(size=m)
        ref = scipy.signal.correlate(x, y, mode="full", method="direct")
        got = statistics._correlate_full(x, y)
        assert got.shape == ref.shape
        assert np.max(np.abs(got - ref)) <= 1e-13 * np.max(np.abs(ref))
    for dof in (0, 1, 2, 5, 30, 4999):
        assert statistics._t_quantile(dof) == float(scipy.stats.t.ppf(0.975, max(dof, 1)))
