"""``replay --composed``: the same nodes in the replay's process on one executor give the same
report and the same recording as one process per node; the container names a failing node."""

from __future__ import annotations

import json
import subprocess
import sys
import time
import uuid
from pathlib import Path

import pytest
import yaml

from crash_pipeline import read_test
from crash_pipeline.workflow.replay import run_replay

ROOT = Path(__file__).resolve().parents[2]
POLE = ROOT / "bags" / "pole_35kmh"
EXE = Path(sys.executable).with_name("crash-pipeline")
TOPICS = [f"/crash_pipeline/{t}" for t in ("filtered", "kinematics", "model", "residuals",
                                           "summary")]


def payloads(out_dir: Path) -> dict[str, list[bytes]]:
    """Every message's payload by topic, in the file's order, read with the mcap library.

    An RTPS payload between processes is padded to a multiple of 4 bytes, one handed over
    inside a process is not; both are compared padded so (the CDR content is the same)."""
    from mcap.reader import make_reader

    out: dict[str, list[bytes]] = {}
    with open(out_dir / "results.mcap", "rb") as f:
        for _, channel, message in make_reader(f).iter_messages(log_time_order=False):
            data = bytes(message.data)
            out.setdefault(channel.topic, []).append(data + b"\0" * (-len(data) % 4))
    return out


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """The composed run through the command line, and the default run for reference, at the
    same time (each run has its own domain and namespace)."""
    tmp = tmp_path_factory.mktemp("composed")
    proc = subprocess.Popen([str(EXE), "replay", str(POLE), "--out", str(tmp / "composed"),
                             "--composed"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    try:
        multi_dir, _ = run_replay(POLE, out=tmp / "multi", progress=False)
        stdout, stderr = proc.communicate(timeout=600)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return subprocess.CompletedProcess(proc.args, proc.returncode, stdout, stderr), \
        tmp / "composed", multi_dir


def test_composed_command_exits_0_and_writes_the_report(runs):
    proc, composed, multi = runs
    assert proc.returncode == 0, proc.stderr
    assert "(node pipeline)" in proc.stdout and "Traceback" not in proc.stderr
    report = json.loads((composed / "report.json").read_text())
    assert report["pipeline"]["mode"] == "composed"
    assert json.loads((multi / "report.json").read_text())["pipeline"]["mode"] == "multi_process"
    assert (composed / "results.mcap").is_file() and (composed / "metadata.yaml").is_file()


def test_composed_report_equals_the_multi_process_one(runs, json_numbers):
    _, composed, multi = runs
    c = json.loads((composed / "report.json").read_text())
    m = json.loads((multi / "report.json").read_text())
    assert c["pipeline"]["nodes"] == m["pipeline"]["nodes"]

    def kept(doc):
        return {k: v for k, v in json_numbers(doc) if not k.startswith(".pipeline.timings")}

    cn, mn = kept(c), kept(m)
    assert set(cn) == set(mn) and len(cn) > 100
    worst = max(abs(cn[k] - mn[k]) / max(abs(mn[k]), 1e-300) for k in mn)
    assert worst <= 1e-9, worst
    assert "kinematics.max_crush_m" in c["pipeline"]["computed_by_nodes"]


def test_composed_draws_the_same_figures(runs):
    """Every figure, the diagnosis ones from the diagnosis node's data in either mode (the
    replay fails without them), the same to the byte."""
    _, composed, multi = runs
    figures = sorted(p.name for p in composed.glob("*.png"))
    assert figures == sorted(f"{n}.png" for n in (
        "raw_vs_cfc", "spectra", "kinematics", "global_frame", "pulse_fits", "severity_asi",
        "severity_head_path", "models", "diagnosis_residual", "diagnosis_fit"))
    assert sorted(p.name for p in multi.glob("*.png")) == figures
    for name in figures:
        assert (composed / name).read_bytes() == (multi / name).read_bytes(), name
    assert (composed / "report.html").read_bytes() == (multi / "report.html").read_bytes()


def test_composed_records_the_same_messages(runs):
    _, composed, multi = runs
    pc, pm = payloads(composed), payloads(multi)
    assert sorted(pc) == sorted(pm) == sorted(TOPICS)
    for topic in TOPICS:
        assert len(pc[topic]) == len(pm[topic]), topic
        for i, (a, b) in enumerate(zip(pc[topic], pm[topic], strict=True)):
            assert a == b, f"{topic} message {i}"
    # and that content is the whole record: every sample of the bag passed every stage
    from crash_pipeline.io.results_mcap import read_results

    got = read_results(composed)
    n = read_test(POLE).n_samples
    for topic in TOPICS[:4]:
        assert sum(len(msg.t_s) for msg in got[topic]) == n, topic


# -- the container's supervision, without a replay -------------------------------------------

@pytest.fixture
def context(tmp_path, monkeypatch):
    """An rclpy context on a private domain whose nodes read ``params`` (set by the test)."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    from crash_pipeline.nodes.isolation import isolated_env, pick_domain_id

    domain = pick_domain_id()
    for key, value in isolated_env(domain).items():
        if key.startswith(("ROS_", "RMW_", "FASTDDS_")):
            monkeypatch.setenv(key, value)
    params_file = tmp_path / "run.params.yaml"

    def init(params: dict) -> None:
        params_file.write_text(yaml.safe_dump({"/**": {"ros__parameters": params}}))
        rclpy.init(args=["test", "--ros-args", "-r", f"__ns:=/t{uuid.uuid4().hex[:10]}",
                         "--params-file", str(params_file)], domain_id=domain,
                   signal_handler_options=SignalHandlerOptions.NO)

    yield init
    if rclpy.ok():
        rclpy.shutdown()


def _first_failure(container, timeout_s: float = 30.0) -> str:
    deadline = time.monotonic() + timeout_s
    while (failure := container.check()) is None:
        assert time.monotonic() < deadline, "the container never reported a failure"
        container.spin_once(0.02)
    return failure


MODEL = {"contact_time_s": 0.02, "impact_speed_mps": 9.833,
         "kelvin": {"k_n_per_m": 3.0e5, "c_ns_per_m": 5000.0, "mass_kg": 873.0}}


def test_container_names_a_node_that_can_not_be_built(context):
    from crash_pipeline.nodes.container import Container
    from crash_pipeline.nodes.model_node import NODE_CLASS

    context({**MODEL, "kelvin": {"k_n_per_m": 3.0e5, "c_ns_per_m": 5000.0}})
    container = Container({"kelvin_model": NODE_CLASS})
    container.build()
    try:
        assert _first_failure(container) == (
            "node kelvin_model failed: missing required parameter 'kelvin.mass_kg' "
            "(vehicle mass of the model [kg])")
    finally:
        container.destroy()


def test_container_applies_each_nodes_discovery_timeout(context):
    from crash_pipeline.nodes.container import Container
    from crash_pipeline.nodes.model_node import NODE_CLASS

    context({**MODEL, "discovery_timeout_s": 1.0})
    container = Container({"kelvin_model": NODE_CLASS})
    container.build()
    try:
        failure = _first_failure(container)
        assert failure.startswith("node kelvin_model failed: no publisher on kinematics "
                                  "after 1 s"), failure
        # a node that failed is never done: the container does not wait for it
        assert container.wait_done(5.0) == failure
    finally:
        container.destroy()
        container.destroy()  # idempotent


def test_a_private_runs_nodes_have_no_parameter_services(context, monkeypatch):
    """The replay's own nodes (private domain and namespace: no tool can reach them) are built
    without the seven parameter services; the same node built on its own keeps them."""
    from crash_pipeline.nodes.common import PRIVATE_RUN_ENV
    from crash_pipeline.nodes.container import Container
    from crash_pipeline.nodes.model_node import NODE_CLASS

    monkeypatch.delenv(PRIVATE_RUN_ENV, raising=False)
    context(MODEL)
    services = {}
    for private in (False, True):
        container = Container({"kelvin_model": NODE_CLASS}, private=private)
        container.build()
        try:
            assert container.check() is None
            node = container.nodes["kelvin_model"]
            services[private] = {s.srv_name.rsplit("/", 1)[-1] for s in node.services}
        finally:
            container.destroy()
    assert {"describe_parameters", "get_parameters", "set_parameters"} <= services[False]
    assert not services[True] & {"describe_parameters", "get_parameters", "set_parameters",
                                 "list_parameters"}


def test_nodes_spin_with_the_events_executor(context):
    """The composed nodes (and each node process, ``common.new_executor``) spin with rclpy's
    events executor; its lack of guard conditions is why a node polls for its end-of-run
    result (the pipeline tests see the summaries arrive)."""
    from crash_pipeline.nodes.common import new_executor
    from crash_pipeline.nodes.container import Container
    from crash_pipeline.nodes.model_node import NODE_CLASS

    context(MODEL)
    container = Container({"kelvin_model": NODE_CLASS})
    try:
        assert type(container.executor).__name__ == "EventsExecutor"   # rclpy's C++ class
    finally:
        container.destroy()
    executor = new_executor()
    assert type(executor).__name__ == "EventsExecutor"
    executor.shutdown()
