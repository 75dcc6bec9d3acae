"""The project's lockstep loop (three nodes + recorder) against the relay ring, same run."""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from .common import Row, domain, pct, ros_env
from .fanout import run_fanout
from .ring import run_ring

CONFIG = Path(__file__).resolve().parents[1] / "gaas_ros" / "config" / "case_study_1.yaml"


def run_lockstep(steps: int, step: float = 0.1, executor: str = "lean", scenario: Path = CONFIG) -> dict[str, float]:
    from gaas_ros.bag.reader import records

    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / "bench.mcap"
        cmd = [sys.executable, "-m", "gaas_ros.cli", "launch", str(scenario), "--duration", str(steps * step),
               "--step", str(step), "--record", str(bag), "--quiet", "--executor", executor]
        out = subprocess.run(cmd, capture_output=True, text=True, env=ros_env(domain()), timeout=1800)
        if out.returncode != 0:
            raise RuntimeError(out.stdout + out.stderr)
        # step time = interval between successive plant/state receptions at the recorder
        t = np.array([r.log_time for r in records(bag, ["/plant/state"])], dtype=float) * 1e-9
    gaps = np.diff(t)
    return {"steps_per_s": (t.size - 1) / (t[-1] - t[0]), "p50_ms": pct(gaps, 50) * 1e3, "p99_ms": pct(gaps, 99) * 1e3}


def bench(quick: bool) -> list[Row]:
    """Each spin loop against the ring spun the same way (and the default loop against both rings); the
    default loop against the floor of its own topic graph, and that floor against the ring. Every run twice,
    interleaved (this machine's speed drifts by 2-4x within minutes), the best of each kept."""
    steps = 1000 if quick else 5000
    runs: dict[str, list[dict[str, float]]] = {}
    for _ in range(2):
        for name, fn in (("ring standard", lambda: run_ring(steps, loop="standard")),
                         ("ring lean", lambda: run_ring(steps, loop="lean")), ("floor", lambda: run_fanout(steps)),
                         ("lean", lambda: run_lockstep(steps, executor="lean")),
                         ("standard", lambda: run_lockstep(steps, executor="standard"))):
            runs.setdefault(name, []).append(fn())
    best = {name: max(r, key=lambda x: x["steps_per_s"]) for name, r in runs.items()}
    both = {name: " / ".join(f"{x['steps_per_s']:.0f}" for x in r) for name, r in runs.items()}
    print(f"<!-- lockstep steps/s, both runs: {both} -->", flush=True)
    rings = {"standard": best["ring standard"], "lean": best["ring lean"]}
    fan = best["floor"]
    target = "≥ 0.7× the ring and ≥ 1000 steps/s"
    rows = [Row(f"topic-graph floor: the run's 7 topics and 12 readers per step, no computation (bench/fanout.py), "
                f"lean loop, {steps} steps (steps/s, best of 2)", f"{fan['steps_per_s']:.0f}",
                f"relay ring of 3 rclpy processes, lean loop: {rings['lean']['steps_per_s']:.0f}",
                f"{fan['steps_per_s'] / rings['lean']['steps_per_s']:.2f}×", f"(what {target} allows)")]
    for executor in ("lean", "standard"):
        loop = best[executor]
        for kind in ((executor, "standard") if executor == "lean" else (executor,)):
            ring = rings[kind]
            rows.append(Row(
                f"lockstep loop ({executor} spin loop), {steps} steps, recorder on (steps/s, best of 2)",
                f"{loop['steps_per_s']:.0f} (p50 {loop['p50_ms']:.2f} ms, p99 {loop['p99_ms']:.2f} ms)",
                f"relay ring of 3 rclpy processes, {kind} loop: {ring['steps_per_s']:.0f} "
                f"(p50 {ring['p50_ms']:.2f} ms, p99 {ring['p99_ms']:.2f} ms)",
                f"{loop['steps_per_s'] / ring['steps_per_s']:.2f}×", target))
        if executor == "lean":
            rows.append(Row(f"lockstep loop (lean spin loop), {steps} steps, recorder on (steps/s, best of 2)",
                            f"{loop['steps_per_s']:.0f}", f"topic-graph floor: {fan['steps_per_s']:.0f}",
                            f"{loop['steps_per_s'] / fan['steps_per_s']:.2f}×", "(the nodes' own cost)"))
    return rows
