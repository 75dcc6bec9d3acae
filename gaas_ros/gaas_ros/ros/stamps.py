"""Where a sample's stamp falls on the run's step grid (core/steps.py): the checks a loop node makes before it
uses a sample. Each returns (k, "") for a usable stamp, else (None, the defect naming the topic)."""

from __future__ import annotations

from ..core.steps import StepGrid
from .options import LOOKAHEAD_MAX

AHEAD_MAX = LOOKAHEAD_MAX    # lockstep: a stamp more steps ahead than the planner's largest lookahead is "from the future"


def next_index(grid: StepGrid, mode: str, topic: str, stamp_ns: int, last: int) -> tuple[int | None, str]:
    """A topic one sender steps along: the stamp may follow step `last` (lockstep: exactly the next step;
    realtime: any newer one)."""
    k, t = grid.index_of_stamp(stamp_ns), stamp_ns * 1e-9
    if k is None:
        return None, f"{topic}: stamp t = {t:.9g} s is not on the step grid t0 + k·h"
    if k <= last:
        return None, (f"{topic}: stamp t = {t:.9g} s is not after the last step taken (t = "
                      f"{grid.time_of(last):.9g} s): duplicate or out of order")
    if mode == "lockstep" and k != last + 1:
        return None, (f"{topic}: stamp t = {t:.9g} s is from the future: the next step is "
                      f"t = {grid.time_of(last + 1):.9g} s")
    return k, ""


def buffered_index(grid: StepGrid, topic: str, stamp_ns: int, done: int, held: dict[int, dict[str, object]]
                   ) -> tuple[int | None, str]:
    """Lockstep, a sample held until its step comes: on the grid, not before step `done`, not already in `held`,
    at most AHEAD_MAX steps ahead (the planner's lookahead)."""
    k, t = grid.index_of_stamp(stamp_ns), stamp_ns * 1e-9
    if k is None:
        return None, f"{topic}: stamp t = {t:.9g} s is not on the step grid t0 + k·h (h = {grid.h:g} s)"
    if k < done or topic in held.get(k, {}):
        return None, f"{topic}: stamp t = {t:.9g} s repeats a sample already received (duplicate or out of order)"
    if k > done + AHEAD_MAX:
        return None, (f"{topic}: stamp t = {t:.9g} s is from the future: more than {AHEAD_MAX} steps after the "
                      f"step awaited (t = {grid.time_of(done):.9g} s)")
    return k, ""
