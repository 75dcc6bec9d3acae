"""The options of a synthesis (scenario key `synthesis:`), apart from the solver code so that reading a
scenario never loads cvxpy (core/synthesis.py does)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from .errors import InputError

OBJECTIVES = ("max_rate", "min_epsilon", "max_disturbance")
RATE_OBJECTIVES = ("min_epsilon", "max_disturbance")    # those that need `rate`


@dataclass(frozen=True)
class SynthesisOptions:
    objective: str = "max_rate"
    rate: float | None = None                # for min_epsilon and max_disturbance: the ‖dû/dt‖ to admit
    drift_fraction: float = 1.0              # r̄max = fraction · a1 ε / 2; the rest of ε is left for jumps
    a1_range: tuple[float, float] = (1e-3, 1e2)
    a1_grid: int = 9                         # coarse log grid over a1_range
    a1_refine: int = 12                      # at most this many refinement steps on log a1 (0: a scan, every
                                             # grid value solved)
    solver: str | None = None                # None: Clarabel, SCS fallback

    def __post_init__(self) -> None:
        if self.objective not in OBJECTIVES:
            raise InputError(f"synthesis.objective: expected one of {OBJECTIVES}, got {self.objective!r}")
        if self.objective in RATE_OBJECTIVES and (self.rate is None or not self.rate > 0):
            raise InputError(f"synthesis.rate: {self.objective} needs a positive rate bound ‖dû/dt‖ to admit"
                             + (" (the largest w̄ is found at that rate)" if self.objective == "max_disturbance"
                                else ""))
        if not 0 < self.drift_fraction <= 1:
            raise InputError(f"synthesis.drift_fraction: expected a number in (0, 1], got {self.drift_fraction}")
        lo, hi = self.a1_range
        if not 0 < lo < hi or not math.isfinite(hi):
            raise InputError(f"synthesis.a1_range: expected 0 < low < high, got {list(self.a1_range)}")
        if self.a1_grid < 2 or self.a1_refine < 0:
            raise InputError("synthesis.a1_grid must be ≥ 2 and synthesis.a1_refine ≥ 0")
        if self.solver is not None and self.solver.upper() not in ("CLARABEL", "SCS"):
            raise InputError(f"synthesis.solver: expected clarabel or scs, got {self.solver!r}")

    @property
    def required_rate(self) -> float:
        """`rate`, for the RATE_OBJECTIVES (__post_init__ requires it there)."""
        if self.rate is None:
            raise InputError(f"synthesis.rate: {self.objective} takes no rate")
        return self.rate
