"""The interface's statuses on /diagnostics: the relation's margin and counts, a status on every fault, on every
change of level, at the last step and every STATUS_PERIOD; each fault also logged at its level. And the watch on
plant/state's silence."""

from __future__ import annotations

import time

from ..core.monitor import Finding, Level
from .messages import ERROR, OK, WARN, diagnostics, status
from .run_report import status_name

STATUS_PERIOD = 0.25    # s (wall): an unchanged OK status is repeated at this period; faults go out at once
STALE_REPEAT = 5.0      # s (wall): lockstep repeats its "plant/state is stale" WARN at this period
NAME = status_name("interface")


def levels(findings: list[Finding]) -> list[tuple[int, str]]:
    """The monitor's findings as diagnostic levels."""
    return [(ERROR if f.level is Level.ERROR else WARN, f.text) for f in findings]


class RelationStatus:
    def __init__(self, node) -> None:
        self.node = node
        self.published = 0                       # /diagnostics messages published
        self.due, self.last_level = 0.0, None
        self.stale_said = -STALE_REPEAT          # wall time of the last lockstep staleness WARN

    def say(self, t: float, faults: list[tuple[int, str]]) -> None:
        """Faults found outside a step (V_g and ‖y − ŷ‖ not known then), said at once."""
        self.publish(t, float("nan"), float("nan"), faults, True)

    def publish(self, t: float, V: float, err: float, faults: list[tuple[int, str]], force: bool) -> None:
        n = self.node
        level = max([OK] + [f[0] for f in faults])
        for lvl, text in faults:        # one call site per severity: rclpy refuses a severity change at a site
            if lvl == ERROR:
                n.get_logger().error(text)
            else:
                n.get_logger().warning(text)
        now = time.monotonic()
        if not (faults or force or level != self.last_level or now >= self.due):
            return
        self.due, self.last_level = now + STATUS_PERIOD, level
        self.published += 1
        message = "; ".join(f[1] for f in faults) or f"relation holds: margin ε − V_g = {n.eps - V:.6g}"
        values = {"method": n.method, "t": t, "V_g": V, "output_error": err, "epsilon": n.eps,
                  "input_bound": n.b, "margin": n.eps - V, **n.monitor.count, **n.count}
        if n.assumed:                       # the assumption test beside its bound (docs/robustness.md, (R6))
            last = n.monitor.last_assumption()
            values.update(w_bar=n.problem.w_bar, model_mismatch=last.mismatch if last else 0.0,
                          mismatch_steps=n.monitor.mismatch_steps)
        n.pub_diag.publish(diagnostics(t, [status(f"{NAME} relation", level, message, values)]))

    def check_plant_alive(self) -> None:
        """plant/state silent for longer than stale_timeout once the run has begun: say so."""
        n = self.node
        if n.done or n.last_state_wall is None:
            return
        now = time.monotonic()
        age = now - n.last_state_wall
        if age > n.stale_timeout:
            n.count["stale"] += 1
            # lockstep waits as long as the plant takes (a stall is not a fault there): said every STALE_REPEAT
            if n.mode == "lockstep" and now - self.stale_said < STALE_REPEAT:
                return
            self.stale_said = now
            level = ERROR if n.mode == "realtime" else WARN
            done = n.monitor.count["steps"]
            text = (f"plant/state is stale: no sample for {age:.3f} s > stale_timeout {n.stale_timeout:g} s"
                    + ("" if n.mode == "realtime" else f" (lockstep: waiting for t = {n.time_of(done):.9g} s)"))
            self.say(n.time_of(done), [(level, text)])
