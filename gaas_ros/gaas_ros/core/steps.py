"""The step grid t_k = t0 + k·h of a run: the one place its times are computed.

The live nodes (ros/gaas_node.py), the offline sampled simulation and the rollout's governor steps all take t_k
from here, so that live equals offline to the last bit: t_k is always t0 + k * h in this order of operations.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterator

import numpy as np

from .errors import InputError

ON_GRID = 1e-6     # s: a time within this of t_k is t_k (stamps are whole nanoseconds)


@dataclass(frozen=True)
class StepGrid:
    """t_k = t0 + k h for k = 0, …, steps (steps None: a grid without an end, not iterable)."""

    t0: float
    h: float
    steps: int | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.h) and self.h > 0):
            raise InputError(f"step h: expected a positive number of seconds, got {self.h}")

    def time_of(self, k):
        """t_k = t0 + k h (k an int, or an integer array for several at once)."""
        return self.t0 + k * self.h

    def index_of(self, t: float) -> int | None:
        """k with |t_k − t| < 1 µs, or None when t is off the grid."""
        k = int(round((t - self.t0) / self.h))
        return k if abs(self.time_of(k) - t) < ON_GRID else None

    def index_of_stamp(self, stamp_ns: int) -> int | None:
        """index_of for a stamp in nanoseconds."""
        return self.index_of(stamp_ns * 1e-9)

    def next_index(self, t: float) -> int:
        """The k of the first step strictly after t (t within 1e-9 h of a step counts as on it)."""
        return int(np.floor((t - self.t0) / self.h + 1e-9)) + 1

    def index_before(self, t: float) -> int:
        """The k of the last step strictly before t (t within 1e-9 h of a step counts as on it)."""
        return int(np.floor((t - self.t0) / self.h - 1e-9))

    def inside(self, t_a: float, t_b: float) -> np.ndarray:
        """The t_k in the open interval (t_a, t_b), in order."""
        ks = np.arange(np.floor((t_a - self.t0) / self.h) + 1, np.ceil((t_b - self.t0) / self.h))
        times = self.time_of(ks)
        return times[(times > t_a) & (times < t_b)]

    def __len__(self) -> int:
        return self._last() + 1

    def __iter__(self) -> Iterator[float]:
        return (self.time_of(k) for k in range(self._last() + 1))

    def _last(self) -> int:
        if self.steps is None:
            raise TypeError("StepGrid without steps has no end: give steps to iterate over it")
        return self.steps
