"""The analysis plots (matplotlib, no display needed). Times are in ms from contact.

Each figure is one function of what it shows, so :func:`write_plots` can draw them in worker
processes (``workers`` > 1, or the task graph of ``analyze``); matplotlib is imported where a
figure is drawn, so a process that only hands the figures out does not load it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from crash_pipeline.core.spectra import amplitude_spectrum
from crash_pipeline.core.units import STANDARD_GRAVITY_MPS2 as G
from crash_pipeline.report.severity_plots import (
    plot_asi,
    plot_head_path,
    pyplot,
    severity_curves,
)
from crash_pipeline.workflow.analysis import Analysis, cg_accel
from crash_pipeline.workflow.parallel import PRELOAD, PRELOAD_PLOTS, Ref, TaskGraph

DPI = 110


def _window(a: Analysis, before_s: float = 0.01) -> tuple[np.ndarray, np.ndarray]:
    t_ms = (a.test.t_s - a.contact_time_s) * 1e3
    sel = (t_ms >= -before_s * 1e3) & (t_ms <= a.config.event_window_s * 1e3)
    return t_ms, sel


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    pyplot().close(fig)
    return path


def plot_raw_vs_filtered(a: Analysis, path: Path) -> Path:
    """Raw vs CFC 60 / CFC 180 per measured axis (seed Figs. 4.1-4.3, 4.17-4.26)."""
    plt = pyplot()
    t_ms, sel = _window(a)
    axes = a.test.accel_axes
    fig, axs = plt.subplots(len(axes), 1, figsize=(9, 2.6 * len(axes)), sharex=True,
                            squeeze=False)
    for ax, axis in zip(axs[:, 0], axes, strict=True):
        name = f"accel1_{axis}_mps2"
        ax.plot(t_ms[sel], a.test.accel(axis)[sel] / G, color="0.75", lw=0.6, label="raw")
        for cfc, style in ((a.config.integration_cfc, "C0"), (a.config.total_vehicle_cfc, "C3")):
            ax.plot(t_ms[sel], a.filtered[cfc][name][sel] / G, style, lw=1.2, label=f"CFC {cfc}")
        ax.set_ylabel(f"accel {axis} [g]")
        ax.grid(alpha=0.3)
        ax.legend(loc="lower right", fontsize=8)
    axs[-1, 0].set_xlabel("time from contact [ms]")
    axs[0, 0].set_title(f"{a.test.test_id}: accelerometer 1, raw and filtered (ISO 6487 CFC)")
    return _save(fig, path)


def plot_spectra(a: Analysis, path: Path) -> Path:
    """Amplitude spectra of raw and CFC 180 channels over the event (seed Figs. 4.10-4.15)."""
    plt = pyplot()
    axes = a.test.accel_axes
    t0, t1 = a.contact_time_s, a.contact_time_s + a.config.event_window_s
    fig, axs = plt.subplots(len(axes), 1, figsize=(9, 2.4 * len(axes)), sharex=True,
                            squeeze=False)
    rate = a.test.sample_rate_hz
    f_max = min(rate / 2, 2.5 * a.config.component_cfc * 2)
    for ax, axis in zip(axs[:, 0], axes, strict=True):
        name = f"accel1_{axis}_mps2"
        top = 0.0
        for data, label, style in ((a.test.accel(axis), "raw", "0.55"),
                                   (a.filtered[a.config.integration_cfc][name],
                                    f"CFC {a.config.integration_cfc}", "C0")):
            f, amp = amplitude_spectrum(data, rate, t_start_s=t0, t_end_s=t1)
            shown = f <= f_max
            top = max(top, float(np.max(amp[shown])) / G)
            ax.semilogy(f[shown], np.maximum(amp[shown] / G, 1e-6), color=style, lw=0.8,
                        label=label)
        ax.set_ylabel(f"|A| {axis} [g]")
        ax.set_xlim(0, f_max)
        # six decades below the peak: what a filter does is visible, and a log axis over the
        # 1e-6 g floor would be mostly empty (and its ticks most of the drawing time)
        if top > 0.0:
            ax.set_ylim(max(top * 1e-6, 1e-6), top * 2.0)
        ax.grid(alpha=0.3, which="major")
        ax.legend(fontsize=8)
    axs[-1, 0].set_xlabel("frequency [Hz]")
    axs[0, 0].set_title("amplitude spectrum over the event window (Hann)")
    return _save(fig, path)


def plot_kinematics(a: Analysis, path: Path) -> Path:
    """Acceleration, velocity and dynamic crush with maximum crush marked (seed Fig. 4.31)."""
    plt = pyplot()
    t_ms, sel = _window(a)
    k = a.kinematics
    acc = a.accel_x_cg_mps2
    fig, axs = plt.subplots(3, 1, figsize=(9, 7.5), sharex=True)
    axs[0].plot(t_ms[sel], acc[sel] / G, "C0")
    axs[0].set_ylabel(f"accel x, CFC {a.config.integration_cfc} [g]")
    axs[1].plot(t_ms[sel], k.velocity_mps[sel], "C1")
    axs[1].axhline(0, color="k", lw=0.5)
    axs[1].set_ylabel("velocity [m/s]")
    axs[2].plot(t_ms[sel], k.crush_m[sel], "C2")
    axs[2].plot([k.t_max_crush_s * 1e3], [k.max_crush_m], "kv")
    axs[2].annotate(f"max crush {k.max_crush_m * 100:.2f} cm at {k.t_max_crush_s * 1e3:.1f} ms",
                    (k.t_max_crush_s * 1e3, k.max_crush_m), textcoords="offset points",
                    xytext=(10, -18), fontsize=9)
    axs[2].set_ylabel("dynamic crush [m]")
    axs[2].set_xlabel("time from contact [ms]")
    for ax in axs:
        ax.grid(alpha=0.3)
    axs[0].set_title(f"{a.test.test_id}: kinematics (v0 = {a.impact_speed_mps:.3f} m/s, "
                     f"rebound {k.rebound_speed_mps:.2f} m/s)")
    return _save(fig, path)


def plot_global(a: Analysis, path: Path) -> Path | None:
    """Yaw angle and the global-frame path (seed ch. 5.1.1, 6.4)."""
    if a.yaw_rad is None:
        return None
    plt = pyplot()
    t_ms, sel = _window(a)
    fig, axs = plt.subplots(1, 2, figsize=(10, 3.8))
    axs[0].plot(t_ms[sel], np.degrees(a.yaw_rad[sel]), "C4")
    axs[0].set_xlabel("time from contact [ms]")
    axs[0].set_ylabel("yaw angle from gyro [deg]")
    axs[0].grid(alpha=0.3)
    if a.planar is not None:
        axs[1].plot(a.planar.x_global_m[sel], a.planar.y_global_m[sel], "C5")
        axs[1].set_xlabel("global X (barrier normal) [m]")
        axs[1].set_ylabel("global Y [m]")
        axs[1].set_aspect("equal", adjustable="datalim")
        axs[1].set_title("CG path in the global frame")
    else:
        axs[1].text(0.5, 0.5, "no lateral accelerometer:\nno planar path", ha="center",
                    va="center", transform=axs[1].transAxes)
    axs[1].grid(alpha=0.3)
    return _save(fig, path)


def plot_pulse_fits(a: Analysis, path: Path) -> Path:
    """Seed 4.2.3: Gaussian-sum and polynomial approximations of the raw pulse."""
    plt = pyplot()
    t_ms, sel = _window(a)
    fig, axs = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    axs[0].plot(t_ms[sel], a.accel_x_raw_mps2[sel] / G, color="0.75", lw=0.6, label="raw")
    for i, (name, curve) in enumerate(a.pulse_fit_curves.items()):
        axs[0].plot(t_ms[sel], curve[sel] / G, f"C{i}", lw=1.3, label=name)
    axs[0].plot(t_ms[sel], a.accel_x_cg_mps2[sel] / G, "k--", lw=0.8,
                label=f"CFC {a.config.integration_cfc}")
    axs[0].set_ylabel("accel x [g]")
    axs[0].legend(fontsize=8)
    k = a.kinematics
    for i, (name, crush) in enumerate(a.pulse_fit_crush_m.items()):
        f = a.pulse_fits[name]
        axs[1].plot(t_ms[sel], crush[sel], f"C{i}", label=f"{name}: {f['max_crush_m'] * 100:.2f} "
                    f"cm at {f['t_max_crush_s'] * 1e3:.1f} ms")
    axs[1].plot(t_ms[sel], k.crush_m[sel], "k--", lw=0.8,
                label=f"CFC {a.config.integration_cfc}: {k.max_crush_m * 100:.2f} cm at "
                      f"{k.t_max_crush_s * 1e3:.1f} ms")
    axs[1].set_ylabel("dynamic crush [m]")
    axs[1].set_xlabel("time from contact [ms]")
    axs[1].legend(fontsize=8, loc="lower right")
    for ax in axs:
        ax.grid(alpha=0.3)
    axs[0].set_title("pulse approximations of the raw pulse, integrated (seed 4.2.3)")
    return _save(fig, path)


def plot_models(a: Analysis, models, path: Path) -> Path:
    """Model vs recording: acceleration, velocity, crush for each 1D method (seed Figs. 6.x)."""
    plt = pyplot()
    t_ms, sel = _window(a, before_s=0.0)
    ax60, _, _ = cg_accel(a, a.config.total_vehicle_cfc)
    k = a.kinematics
    fig, axs = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    axs[0].plot(t_ms[sel], ax60[sel] / G, "k", lw=1.0,
                label=f"data CFC {a.config.total_vehicle_cfc}")
    axs[1].plot(t_ms[sel], k.velocity_mps[sel], "k", lw=1.0, label="data")
    axs[2].plot(t_ms[sel], k.crush_m[sel], "k", lw=1.0, label="data")
    for i, (name, r) in enumerate(models.kelvin.items()):
        tm = r.t_from_contact_s * 1e3
        label = f"{name} ({r.method}): ISO 18571 {r.comparison.iso18571:.2f}"
        axs[0].plot(tm, r.response.accel_mps2 / G, f"C{i}", lw=1.1, label=label)
        axs[1].plot(tm, r.response.velocity_mps, f"C{i}", lw=1.1, label=name)
        axs[2].plot(tm, r.response.crush_m, f"C{i}", lw=1.1, label=name)
    axs[2].plot([k.t_max_crush_s * 1e3], [k.max_crush_m], "kv")
    axs[0].set_ylabel("accel x [g]")
    axs[1].set_ylabel("velocity [m/s]")
    axs[2].set_ylabel("dynamic crush [m]")
    axs[2].set_xlabel("time from contact [ms]")
    for ax in axs:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    axs[0].set_title(f"{a.test.test_id}: 1D Kelvin models vs recording")
    return _save(fig, path)


def diagnosis_figure_data(diagnosis) -> tuple[dict[str, Any], str]:
    """What the diagnosis figures show: ``diagnosis_plot_data`` and the label of the final
    model (plain data, for a worker process)."""
    from crash_pipeline.workflow.diagnose import diagnosis_plot_data

    pd = diagnosis_plot_data(diagnosis)
    label = pd["event"]["final_label"] if diagnosis.result.selected else "(nothing selected)"
    return pd, label


def _n_channels(pd: dict[str, Any]) -> int:
    res = pd["residual"]
    return max(1, len(res["baseline_g"]) // np.asarray(res["t_s"]).size)  # planar: x and y


def _baseline_name(n_ch: int) -> str:
    return "planar contact baseline" if n_ch > 1 else "Kelvin baseline"


def plot_diagnosis_residual(pd: dict[str, Any], label: str, path: Path) -> Path:
    """Residual of the baseline and of the extended model, mismatch windows shaded."""
    plt = pyplot()
    res = pd["residual"]
    t = np.asarray(res["t_s"]) * 1e3
    n_ch = _n_channels(pd)
    base_name = _baseline_name(n_ch)
    fig, axs = plt.subplots(n_ch, 1, figsize=(9, 3.8 * n_ch), sharex=True, squeeze=False)
    for i, ax in enumerate(axs[:, 0]):
        s = slice(i * t.size, (i + 1) * t.size)
        axis = "xy"[i]
        sig = np.asarray(res["noise_sigma_g"])[s]
        ax.fill_between(t, -3 * sig, 3 * sig, color="0.85", label="±3σ noise (from the data)")
        ax.plot(t, np.asarray(res["baseline_g"])[s], "C3", lw=0.9,
                label=f"record − {base_name}")
        ax.plot(t, np.asarray(res["final_g"])[s], "C2", lw=0.9,
                label=f"record − extended: {label}")
        for t0, t1, kind, channel in res["windows"]:
            if n_ch > 1 and not channel.startswith(f"accel_{axis}"):
                continue
            ax.axvspan(t0 * 1e3, t1 * 1e3, color="C1", alpha=0.12)
            ax.text(t0 * 1e3, ax.get_ylim()[1] * 0.9, kind, fontsize=7, color="C1")
        ax.set_ylabel(f"accel {axis} residual, CFC 60 [g]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="lower right")
    axs[-1, 0].set_xlabel("time from contact [ms]")
    axs[0, 0].set_title("where the model fails (shaded: mismatch windows)")
    return _save(fig, path)


def plot_diagnosis_fit(pd: dict[str, Any], label: str, path: Path) -> Path:
    """Before / after: the record, the baseline and the model with the missing physics."""
    plt = pyplot()
    ev = pd["event"]
    n_ch = _n_channels(pd)
    base_name = _baseline_name(n_ch)
    fig, axs = plt.subplots(3, 1, figsize=(9, 7.5), sharex=True)
    te = np.asarray(ev["t_s"]) * 1e3
    labels = (("accel", "accel x, CFC 60 [g]"), ("velocity", "velocity [m/s]"),
              ("crush", "dynamic crush [m]"))
    if n_ch > 1:
        labels = (("accel", "accel x, CFC 60 [g]"), ("velocity", "speed [m/s]"),
                  ("crush", "travel normal to the barrier [m]"))
    for ax, (key, ylabel) in zip(axs, labels, strict=True):
        suffix = "_cfc60_g" if key == "accel" else ("_mps" if key == "velocity" else "_m")
        data_key = "data_accel_g" if key == "accel" else f"data_{key}{suffix}"
        ax.plot(te, ev[data_key], "k", lw=1.0, label="record")
        ax.plot(te, ev[f"baseline_{key}{suffix}"], "C3", lw=1.0, label=base_name)
        ax.plot(te, ev[f"final_{key}{suffix}"], "C2", lw=1.0, label=f"extended: {label}")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
    axs[0].legend(fontsize=8)
    axs[-1].set_xlabel("time from contact [ms]")
    axs[0].set_title("before / after: the baseline and the model with the missing physics")
    return _save(fig, path)


def plot_diagnosis(diagnosis, folder: Path) -> list[Path]:
    """Residual with the mismatch windows marked; baseline vs extended model vs data."""
    pd, label = diagnosis_figure_data(diagnosis)
    return [plot_diagnosis_residual(pd, label, folder / "diagnosis_residual.png"),
            plot_diagnosis_fit(pd, label, folder / "diagnosis_fit.png")]


#: task priorities (higher starts first); the diagnosis figures end the longest path of analyze
PRIORITY = {"diagnosis": 90.0, "models": 45.0, "pulse_fits": 44.0, "spectra": 40.0}


def add_plot_tasks(graph: TaskGraph, a: Analysis, folder: Path, models: Any = None,
                   diagnosis: Any = None, *, full: Any = None) -> list[Ref]:
    """Add every figure of :func:`write_plots` to ``graph``, in its order; returns the tasks
    (each gives the file written, or None). ``models``, ``diagnosis`` and ``full`` (the analysis
    with its pulse fits; default ``a``) may be values or tasks of ``graph``: the figures that
    need only ``a`` start at once."""
    full = a if full is None else full
    pr = PRIORITY
    refs = [graph.add("plot:raw_vs_cfc", plot_raw_vs_filtered, a, folder / "raw_vs_cfc.png",
                      priority=39.0),
            graph.add("plot:spectra", plot_spectra, a, folder / "spectra.png",
                      priority=pr["spectra"]),
            graph.add("plot:kinematics", plot_kinematics, a, folder / "kinematics.png",
                      priority=30.0),
            graph.add("plot:global_frame", plot_global, a, folder / "global_frame.png",
                      priority=30.0),
            graph.add("plot:pulse_fits", plot_pulse_fits, full, folder / "pulse_fits.png",
                      priority=pr["pulse_fits"])]
    curves = graph.add_local("severity_curves", severity_curves, a)
    refs += [graph.add("plot:severity_asi", plot_asi, a, folder / "severity_asi.png", curves,
                       priority=30.0),
             graph.add("plot:severity_head_path", plot_head_path, a,
                       folder / "severity_head_path.png", curves, priority=30.0)]
    if models is not None:
        refs.append(graph.add("plot:models", plot_models, a, models, folder / "models.png",
                              priority=pr["models"]))
    if diagnosis is not None:
        data = graph.add_local("diagnosis_figure_data", diagnosis_figure_data, diagnosis)
        refs += [graph.add("plot:diagnosis_residual", _with_data, plot_diagnosis_residual, data,
                           folder / "diagnosis_residual.png", priority=pr["diagnosis"]),
                 graph.add("plot:diagnosis_fit", _with_data, plot_diagnosis_fit, data,
                           folder / "diagnosis_fit.png", priority=pr["diagnosis"])]
    return refs


def _with_data(plot, data: tuple[dict[str, Any], str], path: Path) -> Path:
    return plot(*data, path)


def write_plots(a: Analysis, folder: Path, models=None, diagnosis=None, *,
                workers: int | None = 1, graph: TaskGraph | None = None,
                full: Any = None) -> list[Path]:
    """All analysis plots into ``folder``; returns the files written.

    ``workers`` > 1 (``None``: one per CPU) draws them in that many worker processes. ``graph``:
    add them to a running task graph instead; ``models``, ``diagnosis`` and ``full`` may then be
    its tasks (see :func:`add_plot_tasks`). The files are the same either way.
    """
    if graph is None:
        with TaskGraph(workers, preload=PRELOAD + PRELOAD_PLOTS) as own:
            return write_plots(a, folder, models, diagnosis, graph=own, full=full)
    refs = add_plot_tasks(graph, a, folder, models, diagnosis, full=full)
    return [p for p in graph.results(refs) if p is not None]
