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
