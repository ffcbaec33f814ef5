"""The report's occupant severity against the independent implementation of the bench.

``crash_pipeline.bench.severity_check`` computes ASI, THIV and PHD from the definitions in
docs/severity.md with other numerics than ``crash_pipeline.core.severity`` (docs/severity.md,
Verification). Both get the same channels: the CG accelerations at the analysis' integration CFC
and the filtered gyro, taken as ``report.document.severity_section`` takes them. The
independent implementation is first checked on closed forms of its own.
"""

from __future__ import annotations

import ast
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from crash_pipeline.bench import severity_check as check
from crash_pipeline.bench import suites
from crash_pipeline.bench.sensors import G

BAGS = Path(__file__).resolve().parents[2] / "bags"
FS = 10_000.0
# relative tolerances of the brief: the two implementations differ in their numerics only
TOL = {"asi_2010": 0.01, "asi_1998": 0.01, "thiv_kmh": 0.03, "phd_g": 0.05}
BENCH_CASES = ((1, 0), (1, 2))  # oblique_case(seed, index): ASI about 1.0 and 1.6


# ------------------------------------------------------------- the check on closed forms

def test_check_module_does_not_import_the_core() -> None:
    tree = ast.parse(Path(check.__file__).read_text())
    names = [a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names]
    names += [n.module or "" for n in ast.walk(tree)
              if isinstance(n, ast.ImportFrom) and n.level == 0]
    assert names and not [m for m in names if m.startswith("crash_pipeline")]


def _envelope(t: np.ndarray) -> np.ndarray:
    """1 from 0.8 s to 2.2 s, raised-cosine ramps of 0.3 s on both sides, 0 outside."""
    x = np.clip(np.minimum(t - 0.5, 2.5 - t) / 0.3, 0.0, 1.0)
    return 0.5 - 0.5 * np.cos(np.pi * x)


def test_check_asi_of_a_plateau_is_a_over_the_limit() -> None:
    # a plateau of 6 g along x and 4.5 g along y: ASI = hypot(6/12, 4.5/9); the smooth ramps
    # keep the overshoot of the zero-phase filter within 0.2 %
    t = np.arange(0.0, 3.0, 1 / FS)
    ax, ay = -6.0 * G * _envelope(t), 4.5 * G * _envelope(t)
    expected = math.hypot(6 / 12, 4.5 / 9)
    assert check.asi_2010(ax, ay, sample_rate_hz=FS) == pytest.approx(expected, rel=2e-3)
    assert check.asi_1998(ax, ay, sample_rate_hz=FS) == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize("f_hz", [5.0, 8.0, 13.0])
def test_check_asi_2010_filter_gain(f_hz: float) -> None:
    # a 12 g sine along x: ASI = the gain of the forward-backward 2-pole 13 Hz pair,
    # 1/(1 + (f/13)^4) (-6 dB at 13 Hz; a -3 dB reading at 13 Hz or 8 poles would differ)
    t = np.arange(0.0, 3.0, 1 / FS)
    ax = 12.0 * G * _envelope(t) * np.sin(2 * np.pi * f_hz * t)
    gain = 1.0 / (1.0 + (f_hz / 13.0) ** 4)
    assert check.asi_2010(ax, 0 * ax, sample_rate_hz=FS) == pytest.approx(gain, rel=2e-3)


def test_check_asi_1998_of_a_short_pulse_is_its_mean_over_50_ms() -> None:
    # 200 samples of 12 g (20 ms): a 50 ms window holding all of it has the trapezoid
    # integral 200 dt * 12 g, mean 12 g * 20/50
    ax = np.zeros(int(FS))
    ax[3000:3200] = -12.0 * G
    assert check.asi_1998(ax, 0 * ax, sample_rate_hz=FS) == pytest.approx(0.4, rel=1e-9)


def test_check_thiv_constant_deceleration() -> None:
    # head free, car at A: the head travels 0.6 m relative at t* = sqrt(1.2/A), speed A t*
    t = np.arange(0.0, 0.5, 1 / FS)
    a = 100.0
    got = check.thiv(t, -a * np.ones_like(t), 0 * t, None)
    assert got.wall == "front"
    assert got.t_impact_s == pytest.approx(math.sqrt(1.2 / a), rel=1e-6)
    assert got.thiv_kmh == pytest.approx(math.sqrt(1.2 * a) * 3.6, rel=1e-6)


def test_check_thiv_steady_turn() -> None:
    # ay = v0 w with yaw w (docs/severity.md, steady turn): p_x = v0 t cos wt - R sin wt,
    # p_y = -v0 t sin wt + R (1 - cos wt), R = v0/w, relative speed v0 w t; the first crossing
    # is found on a fine grid of the closed form
    v0, w = 20.0, 2.0
    t = np.arange(0.0, 0.5, 1 / FS)
    got = check.thiv(t, 0 * t, v0 * w * np.ones_like(t), w * np.ones_like(t))
    r = v0 / w
    tt = np.linspace(0, 0.5, 500_001)
    py = -v0 * tt * np.sin(w * tt) + r * (1 - np.cos(w * tt))
    px = v0 * tt * np.cos(w * tt) - r * np.sin(w * tt)
    hit = np.flatnonzero((np.abs(px) >= 0.6) | (np.abs(py) >= 0.3))[0]
    assert got.wall == ("right" if py[hit] < 0 else "left")
    assert got.t_impact_s == pytest.approx(tt[hit], abs=2e-6)
    assert got.thiv_kmh == pytest.approx(v0 * w * tt[hit] * 3.6, rel=1e-4)


def test_check_phd_rectangular_spike_after_impact() -> None:
    # 50 samples (5 ms) of 20 g at t = 0.2 s, after the impact at 0.1 s: best 10 ms mean
    # 10 g; a larger spike before the impact does not count
    t = np.arange(0.0, 0.4, 1 / FS)
    ax = np.zeros_like(t)
    ax[500:550] = -30.0 * G  # before
    ax[2000:2050] = -20.0 * G
    assert check.phd_g(t, ax, 0 * ax, 0.1, sample_rate_hz=FS) == pytest.approx(10.0, rel=1e-9)
    assert check.phd_g(t, ax, 0 * ax, None, sample_rate_hz=FS) is None


# ------------------------------------------------------------- the report against the check

def _channels(analysis: Any) -> dict[str, Any]:
    """The severity inputs as report.document.severity_section forms them."""
    from crash_pipeline.core.cg import cg_acceleration

    test, cfc = analysis.test, analysis.config.integration_cfc
    ax, ay, _ = cg_acceleration(test, cfc)
    filtered = analysis.filtered[cfc]
    return {
        "t_s": test.t_s, "ax": ax, "ay": np.zeros_like(ax) if ay is None else ay,
        "az": filtered.get("accel1_z_mps2") if "z" in test.accel_axes else None,
        "yaw_rate_radps": filtered["gyro_z_radps"] if "z" in test.gyro_axes else None,
        "sample_rate_hz": test.sample_rate_hz, "contact_time_s": analysis.contact_time_s,
    }


def _of(ch: dict[str, Any]) -> dict[str, Any]:
    return check.severity_check(ch["t_s"], ch["ax"], ch["ay"], ch["az"], ch["yaw_rate_radps"],
                                sample_rate_hz=ch["sample_rate_hz"],
                                contact_time_s=ch["contact_time_s"])


def _truth(bag: Path) -> dict[str, Any] | None:
    side = bag.with_name(bag.name + ".truth.json")
    if not side.exists():
        return None
    tr = json.loads(side.read_text())
    k = tr.get("kinematics", {})
    if not {"ax_body_mps2", "ay_body_mps2", "yaw_rate_radps"} <= set(k):
        return None
    return check.severity_check(k["t_s"], k["ax_body_mps2"], k["ay_body_mps2"],
                                k.get("az_body_mps2"), k["yaw_rate_radps"],
                                sample_rate_hz=k["rate_hz"], contact_time_s=tr["contact_time_s"])


@pytest.fixture(scope="module")
def cases(tmp_path_factory: pytest.TempPathFactory) -> dict[str, dict[str, Any]]:
    from crash_pipeline import read_test
    from crash_pipeline.report.document import severity_section
    from crash_pipeline.workflow.analysis import analyze_signals, load_config

    out = tmp_path_factory.mktemp("severity_bench")
    bags = [BAGS / "oblique_104kmh_20deg"]
    bags += suites.write_suite([suites.oblique_case(s, i) for s, i in BENCH_CASES], out)
    got = {}
    cfg = load_config(None)
    for bag in bags:
        # the report's own severity section, without the model fits analyze adds to it
        a = analyze_signals(read_test(bag, window=cfg.event_window()), cfg, pulse_fits=False)
        got[bag.name] = {"report": severity_section(a), "check": _of(_channels(a)),
                         "truth": _truth(Path(bag))}
    return got


def _rel(a: float, b: float) -> float:
    return abs(a - b) / abs(b)


@pytest.mark.parametrize("key", list(TOL))
def test_report_matches_the_independent_implementation(cases: dict[str, dict[str, Any]],
                                                       key: str) -> None:
    for name, c in cases.items():
        rep, ind = c["report"][key], c["check"][key]
        assert rep is not None and ind is not None, (name, key, rep, ind)
        assert _rel(ind, rep) <= TOL[key], (name, key, rep, ind)


def test_same_head_impact(cases: dict[str, dict[str, Any]]) -> None:
    for name, c in cases.items():
        assert c["check"]["head_impact_wall"] == c["report"]["head_impact_wall"], name
        # the report rounds the time to 0.1 ms
        assert c["check"]["t_head_impact_s"] == pytest.approx(c["report"]["t_head_impact_s"],
                                                              abs=2e-4), name


def test_print_deviations(cases: dict[str, dict[str, Any]]) -> None:
    """The figures for README and docs (pytest -s); informative: the true CG motion."""
    worst = dict.fromkeys(TOL, 0.0)
    worst_truth = dict.fromkeys(TOL, 0.0)
    print()
    for name, c in cases.items():
        rep, ind, tru = c["report"], c["check"], c["truth"]
        for key in TOL:
            worst[key] = max(worst[key], _rel(ind[key], rep[key]))
        line = "  ".join(f"{k} {rep[k]:.4g}/{ind[k]:.4g}" for k in TOL)
        print(f"{name}: report/check {line}  level {rep['level']}")
        if tru is not None:
            print(f"{name}: from the true CG motion (no sensors, no CFC 180) "
                  + "  ".join(f"{k} {tru[k]:.4g}" for k in TOL if tru[k] is not None))
            for key in TOL:
                if tru[key] is not None:
                    worst_truth[key] = max(worst_truth[key], _rel(tru[key], rep[key]))
    print("max deviation, check vs report "
          + "  ".join(f"{k} {100 * v:.3f} %" for k, v in worst.items()))
    print("max deviation, true CG motion vs report (informative) "
          + "  ".join(f"{k} {100 * v:.2f} %" for k, v in worst_truth.items()))
    assert all(v <= TOL[k] for k, v in worst.items())
