"""The plant's realtime loop: a step on every tick of the wall clock under the newest input (held until one comes),
the input's staleness, and the loop latency (plant/state published at step k → the plant/input stamped t_k)."""

from __future__ import annotations

import time

import numpy as np

from .messages import ERROR, diagnostics, status
from .names import PLANT_INPUT
from .plant_peers import STATUS


class PlantRealtime:
    def __init__(self, node, m: int) -> None:
        self.node = node
        self.u = np.zeros(m)                     # held until the first input arrives
        self.u_k = -1                            # the step of the input in force
        self.input_wall = self.stale_reported = 0.0   # wall time of the last input, of the last staleness report
        self.stale_inputs = 0
        self.sent: dict[int, float] = {}         # step → wall time its plant/state went out, until answered
        self.latencies: list[float] = []         # s

    def sent_state(self, k: int) -> None:
        self.sent[k] = time.monotonic()

    def input(self, k: int, u: np.ndarray) -> None:
        """plant/input stamped t_k (newer than the one in force): in force from the next tick."""
        self.u, self.u_k, self.input_wall = u, k, time.monotonic()
        sent = self.sent.pop(k, None)
        if sent is not None:
            self.latencies.append(time.monotonic() - sent)

    def tick(self) -> None:
        n = self.node
        if n.finished:
            return
        n.held = self.u.copy()
        if not n.advance(self.u, n.latest):
            return
        n.publish_step()
        now = time.monotonic()
        age = now - (self.input_wall or n.started_wall)
        if age > n.stale_timeout:
            self.stale_inputs += 1
            if now - self.stale_reported > n.stale_timeout:      # at most once per stale_timeout
                self.stale_reported = now
                text = (f"{PLANT_INPUT} is stale: no input for {age:.3f} s > stale_timeout {n.stale_timeout:g} s; "
                        + ("holding the last u" if self.u_k >= 0 else "applying u = 0 (no input yet)"))
                n.get_logger().error(text)
                n.pub_diag.publish(diagnostics(n.time_of(n.k), [status(
                    STATUS, ERROR, text, {"stale_steps": self.stale_inputs})]))
        if n.k >= n.steps:
            n.get_logger().info(f"run complete: {n.steps} steps")
            n.finish(0)

    def latency(self, steps: int, step: float) -> dict[str, float] | None:
        """p50/p99/max [ms] and the deadline misses (latency > step, or never answered) of `steps` steps; None
        before any input matched a published state."""
        lat = np.array(self.latencies) * 1e3
        if lat.size == 0:
            return None
        return {"p50_ms": float(np.percentile(lat, 50)), "p99_ms": float(np.percentile(lat, 99)),
                "max_ms": float(lat.max()), "misses": int((lat > step * 1e3).sum()) + len(self.sent),
                "steps": steps}
