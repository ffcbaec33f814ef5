"""The blind suites' detectability oracle (``bench_diagnosis_suites.py --trace``).

A case's twin is the same test without its labelled effect; the trace is how much more misfit
the diagnosis' reference leaves on the case than on its twin. Checked against what the
effects do to the record: an accelerometer offset of 0.6 m/s^2 (frontal 7100/6, whose
diagnosis finds it) leaves a trace far above the selection's threshold; one of 0.25 m/s^2 in x
(frontal 7100/11) on a car that a drag also slows leaves none; and a case identical to its
twin (the effect removed from both) leaves exactly none.
"""

from __future__ import annotations

import dataclasses
import importlib.util
from pathlib import Path

import pytest

from crash_pipeline.bench import suites
from crash_pipeline.workflow.analyze import analyze_test

BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_diagnosis_suites.py"


@pytest.fixture(scope="module")
def bench():
    spec = importlib.util.spec_from_file_location("bench_diagnosis_suites", BENCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _trace(bench, tmp_path: Path, sc) -> tuple[float, bool]:
    case = analyze_test(suites.write_suite([sc], tmp_path / "case")[0])
    twin = analyze_test(suites.write_suite([bench._twin(sc)], tmp_path / "twin")[0],
                        diagnose=False)
    return bench._trace(case, twin, sc.case["label"], sc.case["background"])


def test_twin_lacks_only_the_labelled_effect(bench):
    sc = suites.frontal_case(7100, 6)
    twin = bench._twin(sc)
    assert sc.case["label"] == "accel_bias" and "accel_bias" in sc.effects
    assert set(twin.effects) == set(sc.effects) - {"accel_bias"}
    assert dataclasses.replace(twin, effects=sc.effects) == sc


def test_a_clear_offset_leaves_a_trace(bench, tmp_path):
    trace, detectable = _trace(bench, tmp_path, suites.frontal_case(7100, 6))
    assert detectable and trace > 50.0


def test_a_small_offset_beside_a_drag_leaves_none(bench, tmp_path):
    trace, detectable = _trace(bench, tmp_path, suites.frontal_case(7100, 11))
    assert not detectable and trace < 5.0


def test_a_case_equal_to_its_twin_leaves_no_trace(bench, tmp_path):
    sc = bench._twin(suites.frontal_case(7100, 6))
    trace, detectable = _trace(bench, tmp_path, sc)
    # the same misfit on both: what is left is the labelled effect's parameter penalty
    assert -15.0 < trace < 0.0 and not detectable
