"""Shared helpers: timing, percentiles, a result table, loopback-only ROS environment."""

from __future__ import annotations

import importlib.util
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")


@dataclass
class Row:
    item: str
    figure: str
    baseline: str
    ratio: str
    target: str

    def markdown(self) -> str:
        return f"| {self.item} | {self.figure} | {self.baseline} | {self.ratio} | {self.target} |"


HEADER = "| measured | figure | baseline (same run) | ratio | target |\n|---|---|---|---|---|"


def timed(fn):
    start = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - start


def pct(values, q: float) -> float:
    return float(np.percentile(np.asarray(values, dtype=float), q)) if len(values) else float("nan")


def ros_env(domain: int) -> dict[str, str]:
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(domain)
    env["PYTHONUNBUFFERED"] = "1"
    return env


def domain() -> int:
    """A ROS_DOMAIN_ID no concurrent benchmark or test process holds: tests/ros/rosproc.py's unique_domain()
    (an exclusive flock per ID on the same lock files), so a benchmark beside the tests never shares a domain."""
    return _rosproc().unique_domain()


def _rosproc():
    """tests/ros/rosproc.py (standard library only), loaded once by path: one implementation of the claim."""
    global _ROSPROC
    if _ROSPROC is None:
        path = Path(__file__).resolve().parent.parent / "tests" / "ros" / "rosproc.py"
        spec = importlib.util.spec_from_file_location("gaas_bench_rosproc", path)
        _ROSPROC = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(_ROSPROC)
    return _ROSPROC


_ROSPROC = None
