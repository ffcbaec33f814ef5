"""A node process imports what it uses: the replay starts five of them on two cores, and each
heavy package costs one 0.5-3 s of start-up (docs/decisions.md, "The CFC filter imports no
scipy.signal"). Each node module is imported in a fresh interpreter and the packages it loaded
are compared with what it may load."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

HEAVY = ("scipy.signal", "scipy.stats", "scipy.integrate", "scipy.spatial", "scipy.optimize",
         "scipy.ndimage", "matplotlib", "rosbags")

#: node module -> the heavy packages it needs at start-up
ALLOWED = {
    "cfc_node": (),
    "diagnosis_node": (),      # its diagnosis stack loads with the record's last batch
    "recorder_node": (),
    "replay_node": (),
    # expm and brentq of the exact Kelvin stepper (scipy.optimize brings scipy.spatial)
    "model_node": ("scipy.optimize", "scipy.spatial"),
    # integrate_kinematics on the final batch: loaded before the run rather than then
    "kinematics_node": ("scipy.integrate", "scipy.ndimage", "scipy.optimize", "scipy.spatial"),
}


@pytest.mark.parametrize("module", sorted(ALLOWED))
def test_node_imports_only_what_it_uses(module: str) -> None:
    code = (f"import sys, json, crash_pipeline.nodes.{module}; "
            f"print(json.dumps([m for m in {list(HEAVY)!r} if m in sys.modules]))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=120).stdout
    extra = set(json.loads(out.strip().splitlines()[-1])) - set(ALLOWED[module])
    assert not extra, f"{module} imports {sorted(extra)} at start-up"


#: what the diagnosis node loads before it reports ready (DIAGNOSIS_STACK, FIGURE_DATA_STACK):
#: on the critical path of every run's start-up, so scipy.signal (0.4 s, it brings scipy.stats)
#: and matplotlib stay out of it
STACK_FORBIDDEN = ("scipy.signal", "scipy.stats", "matplotlib")


def test_diagnosis_stack_imports_no_scipy_signal() -> None:
    from crash_pipeline.nodes.diagnosis_node import DIAGNOSIS_STACK, FIGURE_DATA_STACK

    stack = [*DIAGNOSIS_STACK, *FIGURE_DATA_STACK]
    code = (f"import sys, json, importlib; [importlib.import_module(m) for m in {stack!r}]; "
            f"print(json.dumps([m for m in {list(STACK_FORBIDDEN)!r} if m in sys.modules]))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=120).stdout
    loaded = json.loads(out.strip().splitlines()[-1])
    assert not loaded, f"the diagnosis stack imports {loaded}"
