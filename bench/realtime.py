"""Realtime mode: loop latency (plant/state publish → plant/input receive) at 100 and 500 Hz, against a
paced two-process ring (driver → relay → driver, one message per period: the same two hops as
plant → interface → plant), spun by rclpy's executor and by the lean loop."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

from .common import Row, domain, ros_env
from .ring import run_ring

CONFIG = Path(__file__).resolve().parents[1] / "gaas_ros" / "config" / "case_study_2.yaml"


def bench(quick: bool) -> list[Row]:
    rows = []
    seconds = 3.0 if quick else 10.0
    for hz in (100, 500):
        rings = {loop: run_ring(int(seconds * hz), period=1.0 / hz, loop=loop, hops=2,
                                  mode="realtime") for loop in ("standard", "lean")}
        run = subprocess.run([sys.executable, "-m", "gaas_ros.cli", "launch", str(CONFIG), "--mode", "realtime",
                              "--step", str(1.0 / hz), "--duration", str(seconds)], capture_output=True, text=True,
                             env=ros_env(domain()), timeout=600)
        out = run.stdout
        m = re.search(r"latency p50 ([\d.]+) ms, p99 ([\d.]+) ms, max ([\d.]+) ms; deadline misses (\d+) of (\d+)",
                      out)
        if not m:
            tail = " / ".join((out + run.stderr).strip().splitlines()[-3:])
            rows.append(Row(f"realtime {hz} Hz", f"no latency line (exit {run.returncode}): {tail}"[:300], "-", "-",
                            "p99 ≤ 2× the ring's"))
            continue
        p50, p99, mx, miss, n = float(m[1]), float(m[2]), float(m[3]), int(m[4]), int(m[5])
        for loop, ring in rings.items():
            rows.append(Row(f"realtime {hz} Hz, {seconds:g} s: plant/state → plant/input latency (lean loop)",
                            f"p50 {p50:.2f} ms, p99 {p99:.2f} ms, max {mx:.2f} ms; {miss} of {n} deadlines missed",
                            f"paced 2-process ring, {loop} loop: p50 {ring['p50_ms']:.2f} ms, "
                            f"p99 {ring['p99_ms']:.2f} ms", f"p99 {p99 / ring['p99_ms']:.1f}×",
                            "p99 ≤ 2× the ring's"))
    return rows
