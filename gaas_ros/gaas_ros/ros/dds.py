"""The FastDDS profile of every process of a run (config/fastdds_lockstep.xml: a 600 s participant lease,
announcements every 200 ms, writers' heartbeat every 50 ms; the XML says why).

FastDDS reads the profile once, when rclpy creates the first participant: `use_profile()` must run
before that (entry.py for the nodes and the recorder, the launcher's child environment, the run
observer, the tests' probes). A profile the user chose (FASTRTPS_DEFAULT_PROFILES_FILE or
FASTDDS_DEFAULT_PROFILES_FILE) is kept.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import MutableMapping

NAME = "fastdds_lockstep.xml"
VARIABLES = ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE")
LEASE = 600.0        # s, as in the XML: a reader silent longer than this is dropped (docs/failures.md)


def profile_path() -> Path | None:
    """The XML: next to the sources (a checkout, pip -e), else in share/gaas_ros/config (setup.py data_files)."""
    here = Path(__file__).resolve().parents[2] / "config" / NAME
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p] + [sys.prefix]
    for path in [here] + [Path(p) / "share" / "gaas_ros" / "config" / NAME for p in prefixes]:
        if path.is_file():
            return path
    return None


def lease_text() -> str:
    """The participant lease in force, for messages: ours (LEASE) or the profile the user chose."""
    chosen = next((os.environ[v] for v in VARIABLES if os.environ.get(v)), "")
    ours = profile_path()
    if not chosen or (ours is not None and Path(chosen).resolve() == ours):
        return f"{LEASE:g} s"
    return f"as set in {chosen}"


def use_profile(env: MutableMapping[str, str] = os.environ) -> MutableMapping[str, str]:
    """Point `env` at the profile unless a profile is already chosen there; `env` back."""
    if not any(env.get(v) for v in VARIABLES):
        path = profile_path()
        if path is not None:
            env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(path)
    return env
