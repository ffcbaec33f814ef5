"""``analyze`` with worker processes writes exactly what the serial run writes: report.json
(text), the HTML page, the model parameters and every figure, byte for byte.

The pole sample with a shorter analysis window and lower pulse-fit orders than the defaults,
so that the two runs take seconds rather than a minute: every task of the graph still runs
(pulse fits, 1D/planar/3D fits, diagnosis, all figures).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from crash_pipeline.workflow.analyze import analyze_bag

ROOT = Path(__file__).resolve().parents[2]
POLE = ROOT / "bags" / "pole_35kmh"


@pytest.fixture(scope="module")
def outputs(tmp_path_factory) -> dict[int, Path]:
    base = tmp_path_factory.mktemp("analyze_workers")
    config = base / "analysis.yaml"
    config.write_text("analysis_window: {before_s: 0.02, after_s: 0.5}\n"
                      "pulse_fit: {gaussian_terms: 3, polynomial_degree: 5}\n")
    dirs = {}
    for workers in (1, 2):
        timings: dict = {}
        out, _ = analyze_bag(POLE, out=base / f"workers{workers}", config=config,
                             workers=workers, timings=timings)
        assert timings["workers"] == workers
        dirs[workers] = out
    return dirs


def test_report_json_of_one_and_two_workers_is_identical(outputs):
    serial = (outputs[1] / "report.json").read_text()
    parallel = (outputs[2] / "report.json").read_text()
    assert '"diagnosis"' in serial and '"spatial_3d"' in serial and '"gaussian3"' in serial
    assert parallel == serial


def test_every_file_of_one_and_two_workers_is_identical(outputs):
    names = sorted(p.name for p in outputs[1].iterdir())
    assert names == sorted(p.name for p in outputs[2].iterdir())
    assert {"models.png", "pulse_fits.png", "diagnosis_fit.png", "severity_asi.png",
            "report.html", "model.params.yaml"} <= set(names)
    differ = [n for n in names if (outputs[1] / n).read_bytes() != (outputs[2] / n).read_bytes()]
    assert not differ
