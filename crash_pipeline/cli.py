"""``crash-pipeline``: one console script with subcommands (INTERFACE.md).

Exit status: 0 on success, 2 on bad input (one line on stderr naming the file, topic or key,
no traceback), other non-zero only for internal errors.
"""

from __future__ import annotations

import argparse
import signal
import sys
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import NoReturn

from crash_pipeline.errors import CrashInputError

PROG = "crash-pipeline"


def _terminate(*_) -> None:
    raise KeyboardInterrupt


def _one_line_warning(message, category, filename, lineno, file=None, line=None) -> None:
    print(f"{PROG}: warning: {' '.join(str(message).split())}", file=sys.stderr)


def _cmd_info(args: argparse.Namespace) -> int:
    from crash_pipeline.core.units import STANDARD_GRAVITY_MPS2 as G
    from crash_pipeline.io.bag_reader import read_test

    test = read_test(args.bag, params=args.params)
    p = test.params
    synthetic = p.extra.get("synthetic")
    print(f"test {p.test_id}  ({test.source})")
    if synthetic:
        print(f"  SYNTHETIC: {synthetic}")
    print(f"  {test.n_samples} samples at {test.sample_rate_hz:g} Hz, {test.duration_s:.4f} s")
    print(f"  vehicle {p.vehicle_mass_kg:g} kg, impact angle {p.impact_angle_deg:g} deg, "
          f"impact speed {test.impact_speed_mps(p.contact_time_s):.3f} m/s")
    print(f"  accel axes {list(p.accel_axes)}, gyro axes {list(p.gyro_axes)}, "
          f"accelerometer 2 {'present' if test.accel2_mps2 is not None else 'absent'}")
    for axis in p.accel_axes:
        a = test.accel(axis)
        print(f"  accel1 {axis}: min {a.min() / G:8.2f} g   max {a.max() / G:8.2f} g")
    for note in test.warnings:
        print(f"  note: {note}")
    return 0


def _cmd_synth(args: argparse.Namespace) -> int:
    from crash_pipeline.bench.export import SCENARIOS, write_synthetic

    if args.scenario not in SCENARIOS:
        raise CrashInputError(args.scenario, f"unknown scenario; choose from {sorted(SCENARIOS)}, "
                                             "oblique_random:SEED[:INDEX] or "
                                             "frontal_random:SEED[:INDEX]")
    effects: dict[str, dict[str, float]] = {}
    for spec in args.effect or []:
        name, _, rest = spec.partition(":")
        values: dict[str, float] = {}
        for item in filter(None, rest.split(",")):
            key, _, value = item.partition("=")
            try:
                values[key.strip()] = float(value)
            except ValueError:
                raise CrashInputError(f"--effect {spec}", f"'{item}' is not key=number") from None
        effects[name.strip()] = values
    out = write_synthetic(args.scenario, Path(args.out), seed=args.seed, storage=args.storage,
                          effects=effects, overwrite=args.force)
    print(f"wrote {out} (+ {out.name}.params.yaml, {out.name}.truth.json): SYNTHETIC test")
    return 0


def _cmd_import_ev5(args: argparse.Namespace) -> int:
    from crash_pipeline.io.ev5 import import_ev5

    out = import_ev5(Path(args.header), Path(args.out), vehicle=args.vehicle,
                     overwrite=args.force)
    print(f"wrote {out} (+ {out.name}.params.yaml): NHTSA EV5 import, SAE J211 axes and g "
          "converted to REP-103 and m/s^2")
    return 0


def _cmd_import_isomme(args: argparse.Namespace) -> int:
    from crash_pipeline.io.isomme import import_isomme

    out = import_isomme(Path(args.source), Path(args.out), test_object=args.test_object,
                        sensor_position_m=args.sensor_position,
                        impact_angle_deg=args.impact_angle_deg, overwrite=args.force)
    print(f"wrote {out} (+ {out.name}.params.yaml): ISO-MME import, ISO/SAE axes and units "
          "converted to REP-103 and SI")
    return 0


def _add_bag_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("bag", help="rosbag2 directory or .mcap file (BAGS.md)")
    p.add_argument("--params", help="ROS 2 parameters YAML (default: BAG.params.yaml)")
    p.add_argument("--out", help="output folder (default: out/<test_id>/)")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog=PROG, description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("info", help="validate a recorded test and print a summary")
    p.add_argument("bag")
    p.add_argument("--params")
    p.set_defaults(func=_cmd_info)

    p = sub.add_parser("synth", help="write a synthetic test from known physics (bench)")
    p.add_argument("scenario", help="pole_35kmh, oblique_104kmh_20deg, kelvin_clean, "
                   "oblique_random:SEED[:INDEX], frontal_random:SEED[:INDEX]")
    p.add_argument("out", help="bag directory to write")
    p.add_argument("--seed", type=int, help="noise seed (default: the scenario's own)")
    p.add_argument("--storage", choices=("mcap", "sqlite3"), default="mcap")
    p.add_argument("--effect", action="append",
                   help="add a generator effect, e.g. time_offset:offset_s=0.002 (repeatable)")
    p.add_argument("--force", action="store_true", help="overwrite an existing bag")
    p.set_defaults(func=_cmd_synth)

    p = sub.add_parser("import-ev5", help="convert an NHTSA EV5 test into a BAGS.md bag")
    p.add_argument("header", help="the vNNNNN.EV5.txt header file")
    p.add_argument("out", help="bag directory to write")
    p.add_argument("--vehicle", type=int, default=1)
    p.add_argument("--force", action="store_true", help="overwrite an existing bag")
    p.set_defaults(func=_cmd_import_ev5)

    p = sub.add_parser("import-isomme", help="convert an ISO-MME data set into a BAGS.md bag")
    p.add_argument("source", help="the data set: its folder, its .mme file or a .zip")
    p.add_argument("out", help="bag directory to write")
    p.add_argument("--test-object", type=int, default=1, help="which test object (vehicle)")
    p.add_argument("--sensor-position", type=float, nargs=3, metavar=("X", "Y", "Z"),
                   help="single non-CG sensor: its position from the CG, m, ISO axes "
                        "(x forward, y right, z down)")
    p.add_argument("--impact-angle-deg", type=float, help="override the test file's angle")
    p.add_argument("--force", action="store_true", help="overwrite an existing bag")
    p.set_defaults(func=_cmd_import_isomme)

    for name, target, text in _ANALYSIS_COMMANDS:
        p = sub.add_parser(name, help=text)
        _add_bag_args(p)
        p.add_argument("--config", help="analysis config (default: config/analysis.yaml)")
        p.add_argument("--no-plots", action="store_true", help="report.json only")
        if name == "analyze":
            p.add_argument("--no-diagnose", action="store_true",
                           help="no diagnosis of missing physics (analysis and models only)")
        if name == "replay":
            p.add_argument("--rate", type=float, default=0.0,
                           help="0 = as fast as lock-step allows (default), 1 = real time")
            p.add_argument("--batch-size", type=int, default=2000,
                           help="samples per message (default 2000; see bench_replay.py)")
            p.add_argument("--clock", action="store_true", help="also publish /clock")
            p.add_argument("--composed", action="store_true",
                           help="the nodes in this process on one executor (a component "
                           "container) instead of one process each: no fault isolation")
        p.set_defaults(func=target)

    p = sub.add_parser("campaign", help="analyse and diagnose every test under some folders "
                       "on Dask; speed-dependent model per vehicle (docs/campaign.md)")
    p.add_argument("paths", nargs="+", metavar="PATH", help="bags, or folders holding bags")
    p.add_argument("--out", required=True, help="output folder (results are reused from it)")
    p.add_argument("--workers", type=int, help="local cluster size (default: CPU count)")
    p.add_argument("--scheduler", help="an existing Dask scheduler, e.g. tcp://host:8786")
    p.add_argument("--group", metavar="KEY",
                   help="parameter naming the vehicle (default: same mass within 2 %%)")
    p.add_argument("--config", help="analysis config (default: config/analysis.yaml)")
    p.add_argument("--no-diagnose", action="store_true", help="analysis and models only")
    p.add_argument("--no-html", action="store_true", help="no campaign.html")
    p.set_defaults(func=_cmd_campaign)
    return parser


def _cmd_analyze(args: argparse.Namespace) -> int:
    from crash_pipeline.workflow.analyze import analyze_bag

    out, report = analyze_bag(args.bag, params=args.params, out=args.out, config=args.config,
                              plots=not args.no_plots,
                              diagnose=not args.no_diagnose)
    k = report["kinematics"]
    print(f"{report['test_id']}: max dynamic crush {k['max_crush_m']:.4f} m at "
          f"{k['t_max_crush_s'] * 1e3:.1f} ms, rebound {k['rebound_speed_mps']:.3f} m/s")
    print(f"wrote {out / 'report.json'}" + ("" if args.no_plots else " (+ plots, report.html)"))
    return 0


def _cmd_replay(args: argparse.Namespace) -> int:
    from crash_pipeline.workflow.replay import PipelineError, run_replay

    try:
        out, report = run_replay(args.bag, params=args.params, out=args.out, config=args.config,
                                 rate=args.rate, batch_size=args.batch_size, clock=args.clock,
                                 plots=not args.no_plots, composed=args.composed)
    except PipelineError as err:
        print(f"{PROG}: pipeline failed: {err}", file=sys.stderr)
        return 3
    k = report["kinematics"]
    print(f"{report['test_id']}: max dynamic crush {k['max_crush_m']:.4f} m at "
          f"{k['t_max_crush_s'] * 1e3:.1f} ms, rebound {k['rebound_speed_mps']:.3f} m/s "
          "(node pipeline)")
    print(f"wrote {out / 'results.mcap'}, {out / 'report.json'}")
    return 0


def _cmd_diagnose(args: argparse.Namespace) -> int:
    from crash_pipeline.workflow.analyze import analyze_bag

    out, report = analyze_bag(args.bag, params=args.params, out=args.out, config=args.config,
                              plots=not args.no_plots)
    d = report["diagnosis"]
    print(f"{report['test_id']}: selected {d['selected'] or 'nothing'}; accel RMSE "
          f"{d['before']['rmse_accel_g']:.3g} g -> {d['after']['rmse_accel_g']:.3g} g, "
          f"ISO/TS 18571 {d['before']['iso18571']:.3f} -> {d['after']['iso18571']:.3f}")
    print(d["explanation"])
    print(f"wrote {out / 'report.json'}" + ("" if args.no_plots else " (+ plots, report.html)"))
    return 0


def _cmd_campaign(args: argparse.Namespace) -> int:
    from crash_pipeline.workflow.campaign import CAMPAIGN_JSON, run_campaign

    res = run_campaign(args.paths, args.out, workers=args.workers, scheduler=args.scheduler,
                       group=args.group, config=args.config, diagnose=not args.no_diagnose,
                       html=not args.no_html)
    counts = res.document["counts"]
    print(f"{counts['analysed']} of {counts['tests']} tests analysed ({res.computed} computed, "
          f"{res.reused} reused), {counts['failed']} failed; {res.document['engine']}")
    for f in res.failed:
        print(f"  failed: {f['error']}")
    better = res.document["speed_model"]["better"]
    if better:
        err = res.document["speed_model"]["loo_error"][better]
        print(f"speed model: {better} predicts max crush best (leave-one-out median "
              f"{err['median_rel_error']:.1%}, worst {err['worst_rel_error']:.1%})")
    print(f"wrote {Path(args.out) / CAMPAIGN_JSON} (+ campaign.csv"
          + ("" if args.no_html else ", campaign.html") + ", tests/)")
    return res.exit_status


_ANALYSIS_COMMANDS: list[tuple[str, Callable[[argparse.Namespace], int], str]] = [
    ("analyze", _cmd_analyze, "offline analysis: report.json + plots"),
    ("diagnose", _cmd_diagnose, "model-vs-recording diagnosis: what physics is missing"),
    ("replay", _cmd_replay, "the main job: the node pipeline over DDS, results.mcap + report"),
]


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``crash-pipeline``."""
    args = build_parser().parse_args(argv)
    warnings.showwarning = _one_line_warning
    if signal.getsignal(signal.SIGTERM) is not _interrupted:
        signal.signal(signal.SIGTERM, _terminate)  # SIGTERM stops a run like Ctrl-C: cleanly
    try:
        return int(args.func(args) or 0)
    except CrashInputError as err:
        print(f"{PROG}: error: {' '.join(str(err).split())}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130


#: how long an interrupted command may take to clean up before it ends, children and all
INTERRUPT_CLEANUP_S = 4.0


def _interrupted(*_) -> None:
    # Ctrl-C or SIGTERM: clean up (stop the nodes, remove the staging folder) as usual, but a
    # DDS teardown that blocks (docs/decisions.md, "A node's end") must not hold the command:
    # after INTERRUPT_CLEANUP_S the watchdog kills the node processes and exits with 130.
    from crash_pipeline.nodes import watchdog

    watchdog.arm(INTERRUPT_CLEANUP_S, 130, f"{PROG}: interrupted (clean-up cut short)\n")
    raise KeyboardInterrupt


def _bound_interrupts() -> None:
    """In an executable (never in a caller's process): interrupts end within
    INTERRUPT_CLEANUP_S."""
    signal.signal(signal.SIGINT, _interrupted)
    signal.signal(signal.SIGTERM, _interrupted)


def _end_process(code: int) -> NoReturn:
    """End the executable with ``code`` once its work is done and written: flush the standard
    streams, run the ``atexit`` handlers (worker pools, Dask), then ``os._exit``.

    What that skips is the interpreter's finalization, all of it wasted time here: ~0.1 s of
    module teardown, and in every process that used DDS the destructor of Fast DDS's
    ``DomainParticipantFactory``, which sleeps 100 ms unconditionally before stopping its log
    thread (the participants themselves are gone by then: ``rclpy.shutdown`` deleted them).
    Only in the executables: :func:`main` called from Python returns as usual.
    """
    import atexit
    import os

    try:
        sys.stdout.flush()
        sys.stderr.flush()
    except (OSError, ValueError):  # a closed or broken stream: nothing more can be said on it
        pass
    atexit._run_exitfuncs()
    os._exit(code)


def console_main() -> NoReturn:
    """The ``crash-pipeline`` executable: :func:`main` with interrupts bounded in time."""
    _bound_interrupts()
    _end_process(main())


def replay_main() -> NoReturn:
    """``ros2 run crash_pipeline replay BAG ...`` (INTERFACE.md)."""
    _bound_interrupts()
    _end_process(main(["replay", *sys.argv[1:]]))


if __name__ == "__main__":
    sys.exit(main())
