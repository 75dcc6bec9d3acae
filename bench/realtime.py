"""Realtime mode: loop latency (plant/state publish → plant/input receive) at 100 and 500 Hz, against a
paced two-process ring (driver → relay → driver, one message per period: the same two hops as
plant → interface → plant), spun by rclpy's executor and by the lean loop."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from .common import Row, domain, ros_env
from .ring import run_ring

CONFIG = Path(__file__).resolve().parents[1] / "gaas_ros" / "config" / "case_study_2.yaml"


def run_launch(hz: int, seconds: float) -> dict[str, float] | str:
    """The realtime loop's latency from the plant's run report (`gaas launch --json`), or what went wrong."""
    run = subprocess.run([sys.executable, "-m", "gaas_ros.cli", "launch", str(CONFIG), "--mode", "realtime",
                          "--step", str(1.0 / hz), "--duration", str(seconds), "--json", "--quiet"],
                         capture_output=True, text=True, env=ros_env(domain()), timeout=600)
    try:
        lat = json.loads(run.stdout)["latency"]
    except (ValueError, KeyError):
        lat = None
    if not lat:
        tail = " / ".join((run.stdout + run.stderr).strip().splitlines()[-3:])
        return f"no latency in the run report (exit {run.returncode}): {tail}"[:300]
    return {"p50_ms": lat["p50_ms"], "p99_ms": lat["p99_ms"], "max_ms": lat["max_ms"], "miss": lat["misses"],
            "n": lat["steps"]}


def bench(quick: bool) -> list[Row]:
    """At 100 and 500 Hz: the loop and both paced rings, twice, interleaved (the machine's speed drifts
    within minutes); the run with the lower p99 of each kept."""
    rows = []
    seconds = 3.0 if quick else 10.0
    for hz in (100, 500):
        runs: dict[str, list] = {}
        for _ in range(2):
            for loop in ("standard", "lean"):
                runs.setdefault(loop, []).append(run_ring(int(seconds * hz), period=1.0 / hz, loop=loop, hops=2,
                                                          mode="realtime"))
            runs.setdefault("ours", []).append(run_launch(hz, seconds))
        ours = [r for r in runs["ours"] if isinstance(r, dict)]
        if not ours:
            rows.append(Row(f"realtime {hz} Hz", runs["ours"][0], "-", "-", "p99 ≤ 2× the ring's"))
            continue
        print(f"<!-- realtime {hz} Hz p99 (ms), both runs: ours {[r['p99_ms'] for r in ours]}, rings "
              f"{ {k: [round(r['p99_ms'], 2) for r in runs[k]] for k in ('standard', 'lean')} } -->", flush=True)
        best = min(ours, key=lambda r: r["p99_ms"])
        for loop in ("standard", "lean"):
            ring = min(runs[loop], key=lambda r: r["p99_ms"])
            rows.append(Row(f"realtime {hz} Hz, {seconds:g} s: plant/state → plant/input latency (lean loop, "
                            "best p99 of 2)",
                            f"p50 {best['p50_ms']:.2f} ms, p99 {best['p99_ms']:.2f} ms, max {best['max_ms']:.2f} ms; "
                            f"{best['miss']} of {best['n']} deadlines missed",
                            f"paced 2-process ring, {loop} loop: p50 {ring['p50_ms']:.2f} ms, "
                            f"p99 {ring['p99_ms']:.2f} ms", f"p99 {best['p99_ms'] / ring['p99_ms']:.1f}×",
                            "p99 ≤ 2× the ring's"))
    return rows
