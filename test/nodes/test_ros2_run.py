"""The `ros2 run` contract: colcon builds this repository's package, installs the node
executables into <prefix>/lib/crash_pipeline and registers the package in the ament index;
`replay` is then resolved and run exactly as `ros2 run crash_pipeline replay` would.

The interfaces (msg_defs, crash_pipeline_msgs) come from the underlay, the venv, where
`make setup` built and installed them from the same CMakeLists with CMake: building them a
second time with colcon took 90 s of the suite and tests rosidl rather than this package."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
VENV = Path(sys.prefix)
EXECUTABLES = {"replay", "cfc_filter", "kinematics", "kelvin_model", "diagnosis", "recorder"}


@pytest.fixture(scope="module")
def workspace(tmp_path_factory) -> Path:
    ws = tmp_path_factory.mktemp("ws")
    env = dict(os.environ, PATH=f"{VENV / 'bin'}:{os.environ['PATH']}",
               AMENT_PREFIX_PATH=str(VENV), CMAKE_PREFIX_PATH=str(VENV))
    proc = subprocess.run(
        [str(VENV / "bin" / "colcon"), "--log-base", str(ws / "log"), "build",
         "--base-paths", str(ROOT), "--packages-select", "crash_pipeline",
         "--build-base", str(ws / "build"), "--install-base", str(ws / "install"),
         "--cmake-args", f"-DPython3_EXECUTABLE={sys.executable}", "-DBUILD_TESTING=OFF"],
        cwd=ws, env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return ws / "install"


def _ros_env(install: Path) -> dict[str, str]:
    """What sourcing install/setup.bash sets for this package, over the venv's underlay."""
    site = "lib/python3.11/site-packages"
    return dict(os.environ, AMENT_PREFIX_PATH=f"{install / 'crash_pipeline'}:{VENV}",
                PYTHONPATH=f"{install / 'crash_pipeline' / site}")


def test_colcon_installs_executables_and_ament_index(workspace):
    lib = workspace / "crash_pipeline" / "lib" / "crash_pipeline"
    assert EXECUTABLES <= {p.name for p in lib.iterdir()}
    marker = (workspace / "crash_pipeline" / "share" / "ament_index" / "resource_index"
              / "packages" / "crash_pipeline")
    assert marker.is_file()
    assert (workspace / "crash_pipeline" / "share" / "crash_pipeline" / "package.xml").is_file()


def test_ros2_run_replay_resolves_and_runs(workspace, tmp_path):
    env = _ros_env(workspace)
    # ros2 run: prefix from the ament index, then <prefix>/lib/<package>/<executable>
    prefix = subprocess.run(
        [sys.executable, "-c", "from ament_index_python.packages import get_package_prefix;"
         "print(get_package_prefix('crash_pipeline'))"],
        env=env, capture_output=True, text=True, check=True).stdout.strip()
    assert Path(prefix) == workspace / "crash_pipeline"
    exe = Path(prefix) / "lib" / "crash_pipeline" / "replay"
    out = tmp_path / "out"
    proc = subprocess.run([str(exe), str(ROOT / "bags" / "pole_35kmh"), "--out", str(out),
                           "--no-plots"], env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    report = json.loads((out / "report.json").read_text())
    assert report["pipeline"]["nodes"] and (out / "results.mcap").is_file()
    # (In this venv the editable install's import hook serves `crash_pipeline` from the
    # source tree before PYTHONPATH; the executable itself is the colcon-installed one.)
    assert exe.read_text().startswith("#!") and "crash_pipeline" in exe.read_text()
