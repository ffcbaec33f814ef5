"""Plots of the EN 1317-1 occupant severity: ASI(t) and the theoretical head's path.

Computed from the same inputs as the report's ``severity`` section
(``crash_pipeline.report.document.severity_section``), so the plotted maxima are the reported
figures. Times are in ms from contact; vehicle axes are REP-103 (x forward, y left).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

import numpy as np

from crash_pipeline.core.severity import (
    FLAIL_X_M,
    FLAIL_Y_M,
    LEVEL_ASI_LIMITS,
    ASIResult,
    THIVResult,
    asi,
    thiv,
)
from crash_pipeline.workflow.analysis import Analysis, cg_accel

DPI = 110


def pyplot() -> ModuleType:
    """``matplotlib.pyplot`` on the headless Agg backend (no display on test machines or in
    CI), imported on the first figure: a process that draws none does not load it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


@dataclass(frozen=True)
class SeverityCurves:
    """ASI(t) in both forms and the THIV head path of one analysis (times from contact)."""

    asi_2010: ASIResult
    asi_1998: ASIResult
    thiv: THIVResult


def severity_curves(a: Analysis) -> SeverityCurves:
    """ASI (2010 and 1998) and THIV with the inputs of the report's severity section."""
    test = a.test
    cfc = a.config.integration_cfc
    ax, ay, _ = cg_accel(a, cfc)
    if ay is None:
        ay = np.zeros_like(ax)
    az = a.filtered[cfc].get("accel1_z_mps2") if "z" in test.accel_axes else None
    yaw = a.filtered[cfc]["gyro_z_radps"] if "z" in test.gyro_axes else None
    t = test.t_s - a.contact_time_s
    rate = test.sample_rate_hz
    return SeverityCurves(
        asi_2010=asi(t, ax, ay, az, sample_rate_hz=rate, form="2010"),
        asi_1998=asi(t, ax, ay, az, sample_rate_hz=rate, form="1998"),
        thiv=thiv(t, ax, ay, yaw, v0_mps=a.impact_speed_mps, t0_s=0.0),
    )


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    pyplot().close(fig)
    return path


def plot_asi(a: Analysis, path: Path, curves: SeverityCurves | None = None) -> Path:
    """ASI(t), 2010 form solid and 1998 form dashed, maximum marked, level limits drawn."""
    plt = pyplot()
    c = curves or severity_curves(a)
    a10, a98 = c.asi_2010, c.asi_1998
    t_ms = a10.t_s * 1e3
    # the event window, stretched to show the maximum should it fall later
    t_end_ms = max(a.config.event_window_s, a10.t_max_s + 0.02) * 1e3
    sel = (t_ms >= -10.0) & (t_ms <= t_end_ms)
    fig, ax = plt.subplots(figsize=(9, 4))
    ax.plot(t_ms[sel], a10.asi[sel], "C0", lw=1.3, label=f"ASI 2010 (13 Hz): max {a10.max:.2f}")
    ax.plot(t_ms[sel], a98.asi[sel], "C1--", lw=1.1, label=f"ASI 1998 (50 ms): max {a98.max:.2f}")
    ax.plot([a10.t_max_s * 1e3], [a10.max], "kv")
    ax.annotate(f"{a10.max:.2f} at {a10.t_max_s * 1e3:.1f} ms", (a10.t_max_s * 1e3, a10.max),
                textcoords="offset points", xytext=(8, 6), fontsize=9)
    for i, (level, limit) in enumerate(LEVEL_ASI_LIMITS):
        ax.axhline(limit, color=f"C{i + 2}", lw=0.8, ls=":",
                   label=f"level {level}: ASI ≤ {limit:g}")
    ax.set_ylim(0, max(LEVEL_ASI_LIMITS[-1][1], a10.max, np.nanmax(a98.asi)) * 1.1)
    ax.set_xlabel("time from contact [ms]")
    ax.set_ylabel("ASI [-]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    ax.set_title(f"{a.test.test_id}: acceleration severity index (EN 1317-1)")
    return _save(fig, path)


def plot_head_path(a: Analysis, path: Path, curves: SeverityCurves | None = None) -> Path:
    """The theoretical head's path in the vehicle frame within the flail space box."""
    plt = pyplot()
    th = (curves or severity_curves(a)).thiv
    q = th.head_path_m
    fig, ax = plt.subplots(figsize=(7, 5.2))
    box_x = [FLAIL_X_M, -FLAIL_X_M, -FLAIL_X_M, FLAIL_X_M, FLAIL_X_M]
    box_y = [FLAIL_Y_M, FLAIL_Y_M, -FLAIL_Y_M, -FLAIL_Y_M, FLAIL_Y_M]
    ax.plot(box_x, box_y, "k", lw=1.0,
            label=f"flail space ±{FLAIL_X_M:g} m x, ±{FLAIL_Y_M:g} m y")
    ax.plot(q[:, 0], q[:, 1], "C0", lw=1.3, label="head relative to the vehicle")
    ax.plot([q[0, 0]], [q[0, 1]], "ko", ms=4, label="at contact")
    if th.thiv_kmh is not None:
        ax.plot([q[-1, 0]], [q[-1, 1]], "r*", ms=12,
                label=f"head impact ({th.wall}): THIV {th.thiv_kmh:.1f} km/h at "
                      f"{th.t_head_impact_s * 1e3:.1f} ms")
    else:
        ax.text(0.5, 0.05, "no head impact within the record", ha="center",
                transform=ax.transAxes, fontsize=9)
    ax.set_xlim(-FLAIL_X_M * 1.15, FLAIL_X_M * 1.15)
    ax.set_ylim(-FLAIL_Y_M * 1.6, FLAIL_Y_M * 1.6)
    ax.set_aspect("equal")
    ax.set_xlabel("x forward [m]")
    ax.set_ylabel("y left [m]")
    ax.grid(alpha=0.3)
    # below the axes: inside, it would hide the box corner the head may reach
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2)
    ax.set_title(f"{a.test.test_id}: theoretical head path (EN 1317-1 THIV)", fontsize=11)
    return _save(fig, path)


def plot_severity(a: Analysis, folder: Path) -> list[Path]:
    """Both severity plots into ``folder``; returns the files written."""
    curves = severity_curves(a)
    return [plot_asi(a, folder / "severity_asi.png", curves),
            plot_head_path(a, folder / "severity_head_path.png", curves)]
