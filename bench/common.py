"""Shared helpers: timing, percentiles, a result table, loopback-only ROS environment."""

from __future__ import annotations

import os
import time
from dataclasses import dataclass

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
    return 1 + (os.getpid() * 13 + int(time.time())) % 100
