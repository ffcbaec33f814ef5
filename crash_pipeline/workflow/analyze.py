"""``crash-pipeline analyze``: read, analyse, write report.json + plots + HTML atomically.

The parts that need only the signal analysis (pulse fits, the 1D, planar and 3D fits, the
diagnosis, the figures) are independent tasks of one :class:`TaskGraph`: with ``workers`` > 1
they run in worker processes, the diagnosis chain first (it is the longest), the diagnosis
itself here with its single-effect fits spread over the workers (``TaskGraph.map``);
``workers=1`` runs them one after the other in this process. The report is the same bit for
bit.

The numerical modules are imported inside the functions: the worker processes start importing
them (the forkserver's preload) while this process does the same and reads the bag.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from crash_pipeline.workflow.parallel import (
    PRELOAD,
    PRELOAD_DIAGNOSIS,
    PRELOAD_PLOTS,
    Ref,
    TaskGraph,
)

if TYPE_CHECKING:
    from crash_pipeline.core.record import CrashTest
    from crash_pipeline.workflow.analysis import Analysis
    from crash_pipeline.workflow.diagnose import Diagnosis
    from crash_pipeline.workflow.identify import Models

#: the diagnosis and what it waits for start before everything else
DIAGNOSIS_PRIORITY = 100.0


def default_out_dir(test_id: str) -> Path:
    """docs/commands.md: ``--out`` defaults to ``out/<test_id>/``."""
    return Path("out") / test_id


@dataclass
class AnalyzeResult:
    """Everything ``analyze`` computes for one test (the report and the objects behind it)."""

    test: CrashTest
    analysis: Analysis
    models: Models
    diagnosis: Diagnosis | None
    report: dict[str, Any]


@dataclass
class _Pending:
    """The tasks of one analysis in its graph (``analysis`` is without the pulse fits)."""

    test: CrashTest
    analysis: Analysis
    full: Ref            # the analysis with its pulse fits
    models: Ref
    diagnosis: Ref | None


def _graph(workers: int | None, *, diagnose: bool, plots: bool) -> TaskGraph:
    preload = PRELOAD + (PRELOAD_DIAGNOSIS if diagnose else ()) + (PRELOAD_PLOTS if plots else ())
    return TaskGraph(workers, preload=preload)


def _start(graph: TaskGraph, bag: str | Path, params: str | Path | None,
           config: str | Path | None, diagnose: bool) -> _Pending:
    """Read and analyse the bag here, add its fits and diagnosis to ``graph``."""
    from crash_pipeline.io.bag_reader import read_test
    from crash_pipeline.workflow.analysis import (
        analyze_signals,
        load_config,
        pulse_fit_results,
        with_pulse_fits,
    )
    from crash_pipeline.workflow.identify import add_model_tasks, kelvin_task

    cfg = load_config(Path(config) if config else None)
    test = read_test(bag, params=params, window=cfg.event_window())
    graph.mark("read")
    analysis = analyze_signals(test, cfg, pulse_fits=False)
    graph.mark("signals")
    diagnosis = None
    # tasks in the serial order of the analysis: pulse fits, models, diagnosis
    pulse = graph.add("pulse_fits", pulse_fit_results, analysis, priority=60.0)
    full = graph.add_local("analysis", with_pulse_fits, analysis, pulse)
    needs_kelvin = False
    if diagnose:
        from crash_pipeline.workflow.diagnose_planar import planar_reason

        # the planar baseline (oblique tests) identifies its own model: no 1D fit to wait for
        needs_kelvin = planar_reason(test) is None
    models = add_model_tasks(graph, analysis, priority={"output_error": DIAGNOSIS_PRIORITY}
                             if needs_kelvin else None)
    if diagnose:
        from crash_pipeline.workflow.diagnose import diagnose_analysis

        baseline = Ref(kelvin_task("output_error")) if needs_kelvin else None
        if graph.parallel:
            # here, with its single-effect fits spread over the workers (the longest part)
            diagnosis = graph.add_local("diagnosis", diagnose_analysis, analysis,
                                        baseline=baseline, map_fn=graph.map)
        else:
            diagnosis = graph.add("diagnosis", diagnose_analysis, analysis, baseline=baseline,
                                  priority=DIAGNOSIS_PRIORITY)
    return _Pending(test, analysis, full, models, diagnosis)


def _finish(graph: TaskGraph, p: _Pending) -> AnalyzeResult:
    """Wait for the tasks of ``p``; the report in the order of the serial analysis."""
    from crash_pipeline.report.document import report_dict
    from crash_pipeline.workflow.identify import models_report

    analysis = graph.result(p.full)
    report = report_dict(analysis)
    models = graph.result(p.models)
    report["models"] = models_report(models)
    diagnosis = None
    if p.diagnosis is not None:
        from crash_pipeline.workflow.diagnose import diagnosis_report

        diagnosis = graph.result(p.diagnosis)
        report["diagnosis"] = diagnosis_report(diagnosis)
    return AnalyzeResult(p.test, analysis, models, diagnosis, report)


def analyze_test(bag: str | Path, *, params: str | Path | None = None,
                 config: str | Path | None = None, diagnose: bool = True,
                 workers: int | None = 1) -> AnalyzeResult:
    """Read, analyse, identify and (optionally) diagnose one bag; writes nothing.

    ``workers`` > 1 (``None``: one per CPU) runs the fits and the diagnosis in that many worker
    processes (same results); the default runs them here, as a campaign's worker needs.
    """
    with _graph(workers, diagnose=diagnose, plots=False) as graph:
        return _finish(graph, _start(graph, bag, params, config, diagnose))


def analyze_bag(bag: str | Path, *, params: str | Path | None = None,
                out: str | Path | None = None, config: str | Path | None = None,
                plots: bool = True, diagnose: bool = True, write: bool = True,
                workers: int | None = None, timings: dict[str, Any] | None = None
                ) -> tuple[Path, dict[str, Any]]:
    """Run the offline analysis of one bag and write its outputs atomically (``write=False``:
    compute only); returns the output folder and the report.

    ``workers``: worker processes for the fits, the diagnosis and the figures (``None``:
    ``$CRASH_PIPELINE_WORKERS``, else one per CPU; 1: all in this process). Same report.
    ``timings`` (for benchmarks) receives the graph's ``marks``, its ``tasks`` (TaskTiming by
    task) and ``total_s``, the wall time of this call.
    """
    with _graph(workers, diagnose=diagnose, plots=plots and write) as graph:
        try:
            return _analyze_bag(graph, bag, params, out, config, plots, diagnose, write)
        finally:
            if timings is not None:
                graph.mark("total")
                timings.update(workers=graph.workers, marks=dict(graph.marks),
                               tasks=dict(graph.timings), total_s=graph.marks["total"])


def _analyze_bag(graph: TaskGraph, bag: str | Path, params: str | Path | None,
                 out: str | Path | None, config: str | Path | None, plots: bool,
                 diagnose: bool, write: bool) -> tuple[Path, dict[str, Any]]:
    pending = _start(graph, bag, params, config, diagnose)
    out_dir = Path(out) if out else default_out_dir(pending.test.test_id)
    if not write:
        return out_dir, _finish(graph, pending).report
    from crash_pipeline.io.model_params import KelvinParams, write_kelvin_params
    from crash_pipeline.report.output import REPORT, report_json_text, staged_output

    with staged_output(out_dir) as stage:
        try:
            files = None
            if plots:
                from crash_pipeline.report import plots as figures

                # added now: the figures of the analysis start while the fits run
                files = figures.write_plots(pending.analysis, stage, pending.models,
                                            pending.diagnosis, graph=graph,
                                            full=pending.full)
            res = _finish(graph, pending)
        except BaseException:
            graph.close()       # no worker may still write into the staging folder
            raise
        test, report, models = res.test, res.report, res.models
        if files is not None:
            from crash_pipeline.report.html import write_html

            write_html(report, files, stage / "report.html")
        best = models.kelvin.get("kelvin")
        if best is not None:
            i = best.identification
            write_kelvin_params(stage / "model.params.yaml", KelvinParams(
                k_n_per_m=i.params["k_n_per_m"], c_ns_per_m=i.params["c_ns_per_m"],
                mass_kg=test.params.vehicle_mass_kg, method=best.method,
                identified_from=test.test_id))
        (stage / REPORT).write_text(report_json_text(report), encoding="utf-8")
    return out_dir, report
