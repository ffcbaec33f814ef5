"""Keep one pipeline run's DDS traffic to itself.

Each run gets its own ``ROS_DOMAIN_ID`` and localhost-only discovery, so two runs (or two CI
jobs) on one machine never see each other's topics. Fast DDS is selected explicitly, with a
participant profile that announces quickly at start-up (``fastdds_discovery.xml``).
"""

from __future__ import annotations

import os
import secrets
from pathlib import Path

#: Fast DDS participant profile with quick initial discovery announcements (see the file)
FASTDDS_PROFILE = Path(__file__).with_name("fastdds_discovery.xml")
_PROFILE_VARS = ("FASTDDS_DEFAULT_PROFILES_FILE", "FASTRTPS_DEFAULT_PROFILES_FILE")

# Domain IDs 0-101 and 215-232 are the ones every RMW accepts with default ports; keep 0 (the
# default everybody uses) out.
_DOMAIN_RANGE = (1, 101)


def pick_domain_id() -> int:
    """A random domain ID: parallel runs are unlikely to share one (topics are namespaced too)."""
    low, high = _DOMAIN_RANGE
    return low + secrets.randbelow(high - low + 1)


def isolated_env(domain_id: int | None = None, base: dict[str, str] | None = None
                 ) -> dict[str, str]:
    """Environment for a node process on its own domain with localhost-only discovery."""
    env = dict(os.environ if base is None else base)
    env["ROS_DOMAIN_ID"] = str(pick_domain_id() if domain_id is None else domain_id)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env.pop("ROS_LOCALHOST_ONLY", None)  # deprecated since Jazzy; the range above replaces it
    env["RMW_IMPLEMENTATION"] = "rmw_fastrtps_cpp"
    if not any(env.get(v) for v in _PROFILE_VARS) and FASTDDS_PROFILE.is_file():
        env["FASTDDS_DEFAULT_PROFILES_FILE"] = str(FASTDDS_PROFILE)  # the user's file wins
    env.setdefault("PYTHONUNBUFFERED", "1")
    return env
