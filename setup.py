"""ament_python package definition of crash_pipeline (colcon and pip both build it)."""

import re
from pathlib import Path

from setuptools import Extension, find_packages, setup

PACKAGE = "crash_pipeline"
HERE = Path(__file__).parent
# One version source: package.xml (what colcon and ament read); the Python distribution
# takes it from there and crash_pipeline.__version__ from the installed distribution.
VERSION = re.search(r"<version>([^<]+)</version>", (HERE / "package.xml").read_text()).group(1)

# Runtime requirements besides the ROS 2 Python packages (rclpy, the message packages and the
# Fast DDS RMW), which come from a ROS 2 installation or the PyPI wheels of requirements.txt.
# Ranges here, exact pins in requirements.txt.
INSTALL_REQUIRES = [
    "numpy>=2.0",
    "scipy>=1.13",
    "matplotlib>=3.8",
    "pyyaml>=6.0",
    "rosbags>=0.10",
    "mcap>=1.2",
    "mcap-ros2-support>=0.5",
]

# One console script with subcommands, plus one executable per node (ros2 run crash_pipeline X).
NODES = {
    "replay": "crash_pipeline.cli:replay_main",
    "cfc_filter": "crash_pipeline.nodes.cfc_node:main",
    "kinematics": "crash_pipeline.nodes.kinematics_node:main",
    "kelvin_model": "crash_pipeline.nodes.model_node:main",
    "diagnosis": "crash_pipeline.nodes.diagnosis_node:main",
    "recorder": "crash_pipeline.nodes.recorder_node:main",
}

# Compiled parts, one extension per C file, called through ctypes: the core's inner loops
# (crash_pipeline/core/native; no fused multiply-add, so that they give the floats of their
# Python reference) and the node processes' watchdog (crash_pipeline/nodes/native).
NATIVE_DIRS = [HERE / PACKAGE / "core" / "native", HERE / PACKAGE / "nodes" / "native"]
EXTENSIONS = [
    Extension(".".join(src.relative_to(HERE).parent.parts + (f"_{src.stem}",)),
              [str(src.relative_to(HERE))],
              depends=[str(h.relative_to(HERE)) for h in sorted(native.glob("*.h"))],
              extra_compile_args=["-O2", "-ffp-contract=off", "-fno-fast-math"])
    for native in NATIVE_DIRS for src in sorted(native.glob("*.c"))
]

setup(
    name=PACKAGE,
    version=VERSION,
    packages=find_packages(exclude=["test", "test.*"]),
    package_data={PACKAGE: ["bench/PHYSICS.md", "report/*.html", "nodes/*.xml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config",
         sorted(str(p.relative_to(HERE)) for p in HERE.glob("config/*.yaml"))),
    ],
    ext_modules=EXTENSIONS,
    install_requires=INSTALL_REQUIRES,
    extras_require={"campaign": ["dask[distributed]>=2024.1"]},
    python_requires=">=3.11",
    zip_safe=False,
    maintainer="crash_pipeline maintainers",
    maintainer_email="crash-pipeline@example.org",
    description="Crash-test signal analysis, Kelvin model identification and lock-step "
    "replay over ROS 2.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [f"crash-pipeline = {PACKAGE}.cli:console_main"]
        + [f"{name} = {target}" for name, target in NODES.items()],
    },
)
