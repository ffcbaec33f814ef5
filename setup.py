"""ament_python package definition of crash_pipeline (colcon and pip both build it)."""

from pathlib import Path

from setuptools import find_packages, setup

PACKAGE = "crash_pipeline"
HERE = Path(__file__).parent

# One console script with subcommands, plus one executable per node (ros2 run crash_pipeline X).
NODES = {
    "replay": "crash_pipeline.cli:replay_main",
    "cfc_filter": "crash_pipeline.nodes.cfc_node:main",
    "kinematics": "crash_pipeline.nodes.kinematics_node:main",
    "kelvin_model": "crash_pipeline.nodes.model_node:main",
    "diagnosis": "crash_pipeline.nodes.diagnosis_node:main",
    "recorder": "crash_pipeline.nodes.recorder_node:main",
}

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    package_data={PACKAGE: ["bench/PHYSICS.md", "report/*.html", "nodes/*.xml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config",
         sorted(str(p.relative_to(HERE)) for p in HERE.glob("config/*.yaml"))),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="crash_pipeline maintainers",
    maintainer_email="crash-pipeline@example.org",
    description="Crash-test signal analysis, Kelvin model identification and lock-step "
    "replay over ROS 2.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [f"crash-pipeline = {PACKAGE}.cli:main"]
        + [f"{name} = {target}" for name, target in NODES.items()],
    },
)
