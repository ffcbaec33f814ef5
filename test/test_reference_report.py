"""The pole sample's report figures are pinned: a refactoring must leave them unchanged.

``test/data/pole_35kmh.reference.json`` was written by ``crash-pipeline analyze`` before the
package was reorganised. The kinematics and the least-squares Kelvin fit must match it
exactly. The other fits depend on the CPU's vector kernels (numpy and OpenBLAS pick AVX-512 or
AVX2 code at run time, which round differently): TLS (an SVD) to 1e-10, and the iterative
fits (output error, planar, 3D) to 1e-6, above what their optimiser's stopping rule leaves
between two such machines (measured: 2.3e-7 on an AMD EPYC without AVX-512 against the
reference's machine) and far below what a change of method or data moves.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = ROOT / "test" / "data" / "pole_35kmh.reference.json"


def _leaves(d, prefix=""):
    if isinstance(d, dict):
        for k, v in d.items():
            yield from _leaves(v, f"{prefix}.{k}" if prefix else k)
    elif isinstance(d, list):
        for i, v in enumerate(d):
            yield from _leaves(v, f"{prefix}[{i}]")
    else:
        yield prefix, d


@pytest.fixture(scope="module")
def report() -> dict:
    from crash_pipeline.workflow.analyze import analyze_bag

    _, rep = analyze_bag(ROOT / "bags" / "pole_35kmh", out=None, plots=False, diagnose=False,
                         write=False)
    return rep


#: relative tolerance by report key prefix (0: exact); see the module docstring
TOLERANCES = {"models.kelvin_tls.": 1e-10, "models.kelvin.": 1e-6, "models.planar.": 1e-6,
              "models.spatial_3d.": 1e-6}


def _tolerance(key: str) -> float:
    return next((tol for prefix, tol in TOLERANCES.items() if key.startswith(prefix)), 0.0)


def test_kinematics_and_kelvin_fits_match_the_reference(report: dict) -> None:
    ref = json.loads(REFERENCE.read_text())
    got = {"test_id": report["test_id"], "kinematics": report["kinematics"],
           "models": {k: {kk: report["models"][k][kk] for kk in v} for k, v in
                      ref["models"].items()}}
    # JSON round trip: the reference stores repr() of the floats
    got = json.loads(json.dumps(got))
    mismatches = []
    have_by_key = dict(_leaves(got))
    assert set(have_by_key) == {k for k, _ in _leaves(ref)}
    for key, want in _leaves(ref):
        have = have_by_key[key]
        rel = _tolerance(key)
        if isinstance(want, float) and isinstance(have, float) and rel > 0.0:
            ok = math.isclose(want, have, rel_tol=rel, abs_tol=1e-12) or (
                math.isnan(want) and math.isnan(have))
        else:
            ok = want == have or (isinstance(want, float) and math.isnan(want)
                                  and isinstance(have, float) and math.isnan(have))
        if not ok:
            mismatches.append(f"{key}: {want!r} -> {have!r}")
    assert not mismatches, "\n".join(mismatches[:20])
