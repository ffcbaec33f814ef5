"""``crash-pipeline replay`` / ``ros2 run crash_pipeline replay``: the node pipeline, end to end.

1. Read and validate the bag; run the offline analysis and identify the model (unless the
   parameters file already holds identified ``kelvin`` parameters), exactly as ``analyze``.
2. Start the nodes as separate processes on an isolated DDS domain (localhost-only discovery,
   a namespace per run): cfc_filter → kinematics → kelvin_model → diagnosis → recorder; or
   (``composed``) build the same nodes in this process, on one executor with the replay node
   (``nodes/container.py``), on the same kind of isolated domain.
3. Replay the channels in lock-step (this process is the replay node), wait for the recorder.
4. Write ``DIR/results.mcap`` (+ metadata.yaml), ``report.json`` and plots, atomically. The
   kinematics and model figures of the report are the ones the nodes computed. The plots of
   the offline analysis are drawn while the nodes finish; the diagnosis plots are drawn from
   the data the diagnosis node wrote (``report/figure_data.py``), not from a second diagnosis.

Ctrl-C or SIGTERM stops every process (every node); a failed node stops the run within
seconds, naming it.
"""

from __future__ import annotations

import copy
import importlib
import json
import os
import shutil
import sys
import tempfile
import time
import uuid
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from crash_pipeline.io.bag_reader import default_params_path, iter_record, read_test
from crash_pipeline.io.model_params import KelvinParams, read_kelvin_params, write_kelvin_params
from crash_pipeline.nodes import forked, watchdog
from crash_pipeline.nodes.common import PRIVATE_RUN_ENV, WAIT_ENV
from crash_pipeline.nodes.container import Container
from crash_pipeline.nodes.isolation import isolated_env, pick_domain_id
from crash_pipeline.report.document import report_dict
from crash_pipeline.report.output import REPORT, report_json_text, staged_output
from crash_pipeline.workflow.analysis import analyze_signals, cg_channel_plan, load_config
from crash_pipeline.workflow.node_processes import Children, PipelineError

#: node name -> module; started in this order, all before the first batch
NODES = {
    "cfc_filter": "crash_pipeline.nodes.cfc_node",
    "kinematics": "crash_pipeline.nodes.kinematics_node",
    "kelvin_model": "crash_pipeline.nodes.model_node",
    "diagnosis": "crash_pipeline.nodes.diagnosis_node",
    "recorder": "crash_pipeline.nodes.recorder_node",
}
#: matched readers every output needs before the run starts (the topology of the pipeline)
SUBSCRIBERS = {"raw": 2, "filtered": 2, "kinematics": 3, "model": 2, "residuals": 1, "summary": 2,
               "acks": 1}
#: the topics each node publishes (besides acks)
NODE_OUTPUTS = {"cfc_filter": ("filtered",), "kinematics": ("kinematics",),
                "kelvin_model": ("model",), "diagnosis": ("residuals", "summary"),
                "recorder": ()}
#: report.json keys that the nodes compute (the rest is the offline analysis)
NODE_KINEMATICS_KEYS = ("impact_speed_mps", "max_crush_m", "t_max_crush_s", "rebound_speed_mps",
                        "contact_time_s", "t_zero_velocity_s", "vehicle_stops", "t_pulse_end_s",
                        "peak_rebound_speed_mps", "restitution", "delta_v_mps",
                        "peak_decel_cfc60_g", "peak_decel_cfc180_g")
NODE_MODEL_KEYS = ("params", "max_crush_m", "t_max_crush_s", "rebound_speed_mps", "rmse",
                   "iso18571", "iso18571_scores")
#: report.json's pipeline.mode: one process per node, or the nodes composed into the replay's
MULTI_PROCESS, COMPOSED = "multi_process", "composed"
#: in the run's private folder: the diagnosis figures' data (written by the diagnosis node),
#: and the figures drawn before the run's end (moved into the output once it succeeded)
FIGURE_DATA, EARLY_FIGURES = "diagnosis_figures.npz", "figures"


def _given_model(bag: Path, params: Path | None) -> KelvinParams | None:
    for candidate in ([Path(params)] if params else default_params_path(bag)):
        if candidate.is_file():
            return read_kelvin_params(candidate)
    return None


def _node_params(test, analysis, model: KelvinParams, out_stage: Path,
                 figure_data: Path | None = None) -> dict[str, Any]:
    """Every value the nodes of this run are given, by (dotted) parameter name;
    ``figure_data``: where the diagnosis node writes the diagnosis figures' data (None: not)."""
    cg, lever = cg_channel_plan(test)
    cfg = analysis.config
    values: dict[str, Any] = {
        "test_id": test.test_id,
        "sample_rate_hz": float(test.sample_rate_hz),
        "contact_time_s": float(analysis.contact_time_s),
        "impact_speed_mps": float(analysis.impact_speed_mps),
        # one filter per class, even if the config uses one class for both
        "cfc_classes": list(dict.fromkeys([int(cfg.integration_cfc),
                                           int(cfg.total_vehicle_cfc)])),
        "integration_cfc": int(cfg.integration_cfc),
        "total_vehicle_cfc": int(cfg.total_vehicle_cfc),
        "event_window_s": float(cfg.event_window_s),
        "analysis_window_s": [float(test.t_s[0]), float(test.t_s[-1])],
        "impact_angle_deg": float(test.params.impact_angle_deg),
        "sensor1_position_m": [float(v) for v in test.params.sensor1_position_m],
        "sensor2_position_m": [float(v) for v in test.params.sensor2_position_m],
        "vehicle_geometry": [float(v or 0.0) for v in (
            test.params.yaw_inertia_kgm2, test.params.vehicle_length_m,
            test.params.vehicle_width_m, test.params.cg_to_front_m)],
        "cg_channels": list(cg),
        "cg_lever_arm_m": [float(v) for v in (lever or [0.0, 0.0, 0.0])],
        "kelvin.k_n_per_m": float(model.k_n_per_m),
        "kelvin.c_ns_per_m": float(model.c_ns_per_m),
        "kelvin.mass_kg": float(model.mass_kg),
        "output_dir": str(out_stage),
        "figure_data_path": "" if figure_data is None else str(figure_data),
        "discovery_timeout_s": 30.0,
        "stall_timeout_s": 30.0,
    }
    values.update({f"subscribers.{topic}": n for topic, n in SUBSCRIBERS.items()})
    return values


def _params_file_content(values: dict[str, Any]) -> dict[str, Any]:
    """One section per node (``/**/<name>``) holding exactly the parameters it declares: a
    node refuses parameters it does not know, and reports a required one that is missing."""
    from crash_pipeline.nodes.common import COMMON_PARAMETERS

    content: dict[str, Any] = {}
    for name, module in NODES.items():
        declared = [p.name for p in COMMON_PARAMETERS + importlib.import_module(module).PARAMETERS]
        declared += [f"subscribers.{topic}" for topic in NODE_OUTPUTS[name]]
        nested: dict[str, Any] = {}
        for key in declared:
            if key in values:
                *groups, leaf = key.split(".")
                target = nested
                for g in groups:
                    target = target.setdefault(g, {})
                target[leaf] = copy.deepcopy(values[key])  # no YAML aliases (rcl refuses)
        content[f"/**/{name}"] = {"ros__parameters": nested}
    return content


def _merge(report: dict[str, Any], summary: dict[str, Any], mode: str) -> dict[str, Any]:
    """The report with the figures the nodes computed in place of the offline ones."""
    kin = summary["kinematics"]
    for key in NODE_KINEMATICS_KEYS:
        report["kinematics"][key] = kin[key]
    node_model = summary["models"]["kelvin"]
    target = report.setdefault("models", {}).setdefault("kelvin", {})
    for key in NODE_MODEL_KEYS:
        target[key] = node_model[key]
    if "diagnosis" in summary:
        report["diagnosis"] = summary["diagnosis"]
    report["pipeline"] = {
        "computed_by_nodes": [f"kinematics.{k}" for k in NODE_KINEMATICS_KEYS]
        + [f"models.kelvin.{k}" for k in NODE_MODEL_KEYS]
        + (["diagnosis"] if "diagnosis" in summary else []),
        "nodes": list(NODES),
        "mode": mode,
    }
    return report


def run_replay(bag: str | Path, *, params: str | Path | None = None,
               out: str | Path | None = None, config: str | Path | None = None,
               rate: float = 0.0, batch_size: int = 2000,
               window: int = 8, clock: bool = False, plots: bool = True,
               progress: bool | None = None, timeout_s: float = 600.0,
               timings: dict[str, float] | None = None,
               composed: bool = False, run_dir: str | Path | None = None
               ) -> tuple[Path, dict]:
    """Run the node pipeline on one bag; returns the output folder and the report.

    ``config``: the analysis config (``config/analysis.yaml`` format; default: that file),
    as for ``analyze``. ``timings`` (if given) receives wall times of the phases, for the
    benchmark (report.json's ``pipeline.timings`` holds them too). ``composed``: the nodes
    run in this process on one executor instead of one process each (same nodes, topics and
    results; no fault isolation between them). ``run_dir``: the folder for the run's private
    files (parameters file, the diagnosis figures' data), kept afterwards; default a temporary
    one, removed at the end.
    """
    clock0 = time.perf_counter()
    timings = {} if timings is None else timings

    bag = Path(bag)
    cfg = load_config(Path(config) if config else None)
    test = read_test(bag, params=params, window=cfg.event_window())
    keep_run_dir = run_dir is not None
    if keep_run_dir:
        run_dir = Path(run_dir)
        run_dir.mkdir(parents=True, exist_ok=True)
    else:
        run_dir = Path(tempfile.mkdtemp(prefix="crash_pipeline-run-"))
    domain = pick_domain_id()
    run = _Run(test=test, config=cfg, bag=bag, params=Path(params) if params else None,
               out_dir=Path(out) if out else Path("out") / test.test_id, rate=rate,
               batch_size=batch_size, window=window, clock=clock, plots=plots,
               progress=sys.stderr.isatty() if progress is None else progress,
               timeout_s=timeout_s, timings=timings, clock0=clock0, children=Children(),
               run_dir=run_dir, params_file=run_dir / "run.params.yaml", domain=domain,
               env=isolated_env(domain), ns=f"/crash_pipeline/r{uuid.uuid4().hex[:10]}",
               composed=composed)
    run.env[WAIT_ENV] = str(run.params_file)
    run.env[PRIVATE_RUN_ENV] = "1"   # this run's nodes: no parameter services (nodes.common)
    # Start the node processes now; they wait for the parameters file (the offline analysis
    # below) before initialising ROS. Forked, they share this process's imports (imported
    # once, here); started as executables, their imports (~1-2 s each) overlap the analysis.
    # Composed, the nodes are built in _execute, once the parameters file is written.
    if not composed and forked.enabled():
        forked.preload(NODES.values())
    for name, module in ({} if composed else NODES).items():
        run.children.start(name, module, run.ns, run.params_file, run.env)
    try:
        return _execute(run)
    finally:
        run.children.stop()
        if not keep_run_dir:
            shutil.rmtree(run_dir, ignore_errors=True)


@dataclass
class _Run:
    """The state of one replay run."""

    test: Any
    config: Any
    bag: Path
    params: Path | None
    out_dir: Path
    rate: float
    batch_size: int
    window: int
    clock: bool
    plots: bool
    progress: bool
    timeout_s: float
    timings: dict[str, float]
    clock0: float
    children: Children
    run_dir: Path
    params_file: Path
    domain: int
    env: dict[str, str]
    ns: str
    composed: bool = False


def _execute(run: _Run) -> tuple[Path, dict]:
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    from crash_pipeline.nodes.replay_node import ReplayNode
    from crash_pipeline.workflow.identify import add_model_tasks, fit_kelvin, models_report

    test, timings = run.test, run.timings
    # Only what the nodes need before they can run (contact, v0, the model's parameters); the
    # rest of the offline report (pulse fits, LS/TLS/planar/3D) and its figures are computed
    # once every batch is through, while the nodes finish (finish_offline).
    analysis = analyze_signals(test, run.config, pulse_fits=False)
    given = _given_model(run.bag, run.params)
    oe = None
    if given is None:
        oe = fit_kelvin(analysis, "output_error")
        best = oe.identification
        given = KelvinParams(best.params["k_n_per_m"], best.params["c_ns_per_m"],
                             test.params.vehicle_mass_kg, "output_error", test.test_id)
    deferred: dict[str, Any] = {}
    figure_data = run.run_dir / FIGURE_DATA if run.plots else None

    def finish_offline() -> None:
        from crash_pipeline.workflow.analysis import pulse_fit_results, with_pulse_fits
        from crash_pipeline.workflow.parallel import PRELOAD, PRELOAD_PLOTS, TaskGraph

        # Composed, the nodes share this process's interpreter lock: the fits and figures go
        # to two worker processes, so that the diagnosis of the record keeps it. Else they run
        # here, one after the other, while the diagnosis node has the other core.
        preload = PRELOAD + (PRELOAD_PLOTS if run.plots else ())
        with TaskGraph(2 if run.composed else 1, preload=preload) as graph:
            pulse = graph.add("pulse_fits", pulse_fit_results, analysis, priority=60.0)
            full = graph.add_local("analysis", with_pulse_fits, analysis, pulse)
            models = None if oe is None else add_model_tasks(graph, analysis,
                                                             done={"kelvin": oe})
            figures = None
            if run.plots:
                from crash_pipeline.report.plots import add_plot_tasks

                # every figure but the diagnosis': into the private folder, so that a failed
                # run leaves nothing of them in the output
                early = run.run_dir / EARLY_FIGURES
                early.mkdir(exist_ok=True)
                figures = add_plot_tasks(graph, analysis, early, models, full=full)
            report = report_dict(graph.result(full))
            fitted = None
            if models is not None:
                fitted = graph.result(models)
                report["models"] = models_report(fitted)
                report["models"]["kelvin"]["source"] = "identified by this run (output-error)"
            else:
                report["models"] = {"kelvin": {"method": given.method,
                                               "source": f"given ({given.identified_from})"}}
            deferred.update(report=report, models=fitted)
            if figures is not None:
                deferred["figures"] = [f for f in graph.results(figures) if f is not None]

    timings["offline_analysis_s"] = time.perf_counter() - run.clock0
    marks: dict[str, float] = {}
    with staged_output(run.out_dir) as stage:
        node_params = _node_params(test, analysis, given, stage, figure_data)
        tmp = run.params_file.with_suffix(".tmp")
        tmp.write_text(yaml.safe_dump(_params_file_content(node_params)))
        tmp.replace(run.params_file)  # atomic: the waiting nodes see it whole or not at all
        write_kelvin_params(stage / "model.params.yaml", given)
        for key in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE", "RMW_IMPLEMENTATION",
                    "FASTDDS_DEFAULT_PROFILES_FILE"):
            if key in run.env:
                os.environ[key] = run.env[key]
        # composed: the nodes of this context read their sections of the same parameters file
        args = ["replay", "--ros-args", "-r", f"__ns:={run.ns}"] \
            + (["--params-file", str(run.params_file)] if run.composed else [])
        rclpy.init(args=args, domain_id=run.domain,
                   signal_handler_options=SignalHandlerOptions.NO)
        container: Container | None = None
        node = None
        try:
            node = ReplayNode(test, nodes=list(NODES), batch_size=run.batch_size,
                              window=run.window, rate=run.rate, clock=run.clock,
                              raw_subscribers=SUBSCRIBERS["raw"], chunks=iter_record(test))
            if run.composed:
                container = Container({name: importlib.import_module(module).NODE_CLASS
                                       for name, module in NODES.items()}, private=True)
                container.add(node)
                container.build()
                spin_once, failure = container.spin_once, container.check
            else:
                spin_once = lambda t: rclpy.spin_once(node, timeout_sec=t)  # noqa: E731
                failure = run.children.failure
            # the rest of the offline work starts once every batch is through: then this
            # process only waits (for the nodes' summary, and for them to exit)
            offline = _Background(finish_offline, marks, "offline_done")
            _drive(node, spin_once, failure, run.progress, run.timeout_s, marks,
                   offline.start)
            summary = json.loads(node.summary.report_json)
            latency = node.latency_timings() if run.rate > 0.0 else {}
            if container is not None:
                if (why := container.wait_done(30.0)) is not None:
                    raise PipelineError(why)
            else:
                # keep this participant until the nodes are gone: peers that vanish first can
                # delay their shutdown
                run.children.wait_all(30.0)
            children_gone = time.perf_counter()
            # the offline work ends before this process's DDS teardown: one teardown that ran
            # while it computed blocked in a publisher's destroy for 30 s
            offline.join()
        finally:
            t_down = time.perf_counter()
            _teardown(node if container is None else None, container)
        # the shutdown is the nodes' and this participant's, not the wait for the offline work
        marks["nodes_gone"] = children_gone + (time.perf_counter() - t_down)
        report = _merge(deferred["report"], summary, COMPOSED if run.composed else MULTI_PROCESS)
        if run.plots:
            from crash_pipeline.report.html import write_html

            files = [Path(shutil.move(p, stage / p.name)) for p in deferred["figures"]]
            if "diagnosis" in summary:
                files += diagnosis_figures(figure_data, stage)
            write_html(report, files, stage / "report.html")
        if not (stage / "results.mcap").is_file():
            raise PipelineError("recorder exited without writing results.mcap")
        marks["total"] = time.perf_counter()
        timings.update(_pipeline_timings(marks, run.clock0, node.n_samples), **latency)
        report["pipeline"]["timings"] = {k: round(v, 6) if isinstance(v, float) else v
                                         for k, v in timings.items()
                                         if k in TIMING_KEYS}
        (stage / REPORT).write_text(report_json_text(report), encoding="utf-8")
    return run.out_dir, report


#: how long this process's DDS teardown may take before the run ends as failed
TEARDOWN_TIMEOUT_S = 30.0


def _teardown(node, container: Container | None) -> None:
    """Destroy the replay node (or the composed nodes) and this process's ROS context. Fast
    DDS can block there when peers vanish (docs/decisions.md, "A node's end"): after
    TEARDOWN_TIMEOUT_S the C watchdog ends the command (exit 3, no output written), with
    every thread's stack written to stderr first, rather than let it hang."""
    import faulthandler

    import rclpy

    faulthandler.dump_traceback_later(0.8 * TEARDOWN_TIMEOUT_S)
    token = watchdog.arm(TEARDOWN_TIMEOUT_S, 3, "crash-pipeline: pipeline failed: the "
                         f"replay's DDS teardown blocked for {TEARDOWN_TIMEOUT_S:g} s (thread "
                         "stacks above)\n")
    try:
        if container is not None:
            container.destroy()
        elif node is not None:
            node.destroy_node()
        rclpy.shutdown()
    finally:
        faulthandler.cancel_dump_traceback_later()
        watchdog.disarm_if(token)  # an interrupt's own bound (cli) stays armed


def diagnosis_figures(figure_data: Path, folder: Path) -> list[Path]:
    """The diagnosis figures into ``folder``, drawn from the data the diagnosis node wrote to
    ``figure_data``; missing or unreadable data are a PipelineError (never a second diagnosis).
    """
    import zipfile

    from crash_pipeline.report.figure_data import read_figure_data
    from crash_pipeline.report.plots import plot_diagnosis_fit, plot_diagnosis_residual

    try:
        pd, label = read_figure_data(figure_data)
    except FileNotFoundError:
        raise PipelineError(f"node diagnosis wrote no figure data ({figure_data})") from None
    except (OSError, ValueError, KeyError, zipfile.BadZipFile) as err:
        raise PipelineError(f"node diagnosis: unreadable figure data {figure_data}: "
                            f"{err}") from None
    return [plot_diagnosis_residual(pd, label, folder / "diagnosis_residual.png"),
            plot_diagnosis_fit(pd, label, folder / "diagnosis_fit.png")]


#: report.json's pipeline.timings (wall times of this run; the benchmark reads them too)
TIMING_KEYS = ("startup_s", "streaming_s", "samples_per_s_per_channel", "summary_s",
               "shutdown_s", "total_s", "batch_latency_ms_p50", "batch_latency_ms_p99",
               "late_batches")


def _pipeline_timings(marks: dict[str, float], clock0: float, n_samples: int
                      ) -> dict[str, float]:
    """The phases of one run from the instants ``_drive`` and ``_execute`` noted."""
    streaming = marks["last_recorded"] - marks["first_batch"]
    return {
        "startup_s": marks["first_batch"] - clock0,
        "streaming_s": streaming,
        "samples_per_s_per_channel": n_samples / streaming if streaming > 0 else 0.0,
        # <= 0 if a busy recorder acknowledged the last batch after the summary came
        "summary_s": max(0.0, marks["summary"] - marks["last_recorded"]),
        "shutdown_s": marks["nodes_gone"] - max(marks["summary"], marks["last_recorded"]),
        # the offline part of the report that was not done before the summary came
        "offline_finish_s": max(0.0, marks["offline_done"] - marks["summary"]),
        "total_s": marks["total"] - clock0,
    }


class _Background:
    """``fn`` on a worker thread, from :meth:`start` on; :meth:`join` waits for it (runs it
    here if it was never started) and raises its error. ``marks[mark]``: when it ended."""

    def __init__(self, fn: Callable[[], None], marks: dict[str, float], mark: str) -> None:
        self.fn, self.marks, self.mark = fn, marks, mark
        self.thread: Any = None
        self.error: list[BaseException] = []

    def start(self) -> None:
        import threading

        if self.thread is None:
            self.thread = threading.Thread(target=self._run, name="replay-offline", daemon=True)
            self.thread.start()

    def _run(self) -> None:
        try:
            self.fn()
        except BaseException as err:  # noqa: BLE001 - raised again by join()
            self.error.append(err)
        self.marks[self.mark] = time.perf_counter()

    def join(self) -> None:
        if self.thread is None:
            self._run()
        else:
            self.thread.join()
        if self.error:
            raise self.error[0]


def _drive(node, spin_once: Callable[[float], None], failure: Callable[[], str | None],
           progress: bool, timeout_s: float, marks: dict[str, float],
           on_all_recorded: Callable[[], None] | None = None) -> None:
    """Replay every batch, then wait for the summary; ``on_all_recorded()`` is called once, the
    moment the last batch is recorded (it must return at once: the summary is received, and
    timed, when it comes). ``marks`` receives the instants (perf_counter) of the phases.

    ``spin_once(timeout_s)`` runs the replay node's callbacks (composed: every node's);
    ``failure()`` names a failed node (composed: it also makes each node's checks).
    """
    started = time.monotonic()
    last_print = 0.0

    def note() -> bool:
        """Note the phases the last spin ended; True once every batch is recorded."""
        done = node.recorded() >= node.n_batches
        if done and "last_recorded" not in marks:
            # every batch has passed the whole pipeline; what follows is the final summary
            marks["last_recorded"] = time.perf_counter()
            node.last_progress = time.monotonic()
            if on_all_recorded is not None:
                on_all_recorded()
        if node.summary is not None:
            marks.setdefault("summary", time.perf_counter())
        return done

    write = (lambda s: print("\r" + s, end="", file=sys.stderr, flush=True)) if progress \
        else (lambda s: None)
    # a busy recorder may acknowledge the last batches after the summary came
    while node.summary is None or node.recorded() < node.n_batches:
        spin_once(0.0 if node.all_ready else 0.02)
        all_recorded = note()
        if (why := failure()) is not None:
            raise PipelineError(why)
        now = time.monotonic()
        if not node.all_ready:
            if now - started > 60.0:
                missing = sorted(set(node.expected_nodes) - node.ready_nodes)
                raise PipelineError(f"nodes never became ready: {', '.join(missing) or 'replay'}"
                                    " (discovery failed?)")
            continue
        if "first_batch" not in marks:
            marks["first_batch"] = time.perf_counter()
        sent = 0
        while sent < 64 and node.try_publish():
            sent += 1
        if not sent:
            # nothing to send: wait in the executor until an ack (or the summary) comes, but
            # paced, not past the instant the next batch is due
            wait = 0.02 if all_recorded else 0.002
            due = node.next_due_in()
            if due is not None and 0.0 < due < wait:
                wait = due
            spin_once(wait)
            all_recorded = note()
        # once every batch is through, the nodes' end-of-run work may take long (a loaded
        # machine): the overall timeout applies then, and a node that dies is seen above
        if not all_recorded and now - node.last_progress > 30.0:
            raise PipelineError(f"pipeline stalled: no batch acknowledged for 30 s; slowest "
                                f"node: {node.slowest()}")
        if now - started > timeout_s:
            raise PipelineError(f"replay did not finish within {timeout_s:g} s")
        if progress and now - last_print > 0.25:
            node.progress(write)
            last_print = now
    if progress:
        node.progress(write)
        print(file=sys.stderr)
