"""Realtime loop latency: plant/state published at step k → the plant/input stamped t_k received."""

from __future__ import annotations

import time

import numpy as np


class LatencyMeter:
    def __init__(self) -> None:
        self.sent: dict[int, float] = {}        # step → wall time its plant/state went out, until answered
        self.latencies: list[float] = []        # s

    def sent_state(self, k: int) -> None:
        self.sent[k] = time.monotonic()

    def answered(self, k: int) -> None:
        sent = self.sent.pop(k, None)
        if sent is not None:
            self.latencies.append(time.monotonic() - sent)

    def summary(self, steps: int, step: float) -> dict[str, float] | None:
        """p50/p99/max [ms] and the deadline misses (latency > step, or never answered) of `steps` steps; None
        before any input matched a published state."""
        lat = np.array(self.latencies) * 1e3
        if lat.size == 0:
            return None
        return {"p50_ms": float(np.percentile(lat, 50)), "p99_ms": float(np.percentile(lat, 99)),
                "max_ms": float(lat.max()), "misses": int((lat > step * 1e3).sum()) + len(self.sent),
                "steps": steps}
