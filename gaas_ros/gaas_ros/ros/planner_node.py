"""abstract_planner: the abstract closed loop x̂' = Â x̂ + B̂ û, integrated exactly (core/rollout.py).

Lockstep: on plant/state stamped t_k it advances to t_{k+L} (L = parameter lookahead, default 1),
publishing for each new step j abstract/jumps (every jump of û in (t_{j-1}, t_j], only when there is
one), abstract/state = x̂_j and abstract/input = û(t_j⁺) with dû/dt, the interval's sup ‖dû/dt‖, sup ‖x̂‖,
sup ‖û‖ (core/rollout.interval_bound) and the number of jumps (layout: ros/messages.py). The abstract loop is autonomous (it never
reads the plant), so step k+1's samples can be computed while the plant and the interface are
still at step k: with L = 1 the planner is off the loop's critical path (plant → interface → plant)
and the run is the same to the last bit. L = 0 is strict step-by-step lockstep.
Realtime: the same on a wall-clock timer at rate 1/step, at the step the wall clock has reached
since the plant's first plant/state (t0 is the plant's). The run is complete for the planner once it
has published the last step (lockstep: and seen the plant's last state); it then exits by itself.
Governor (parameter governor, default the scenario's): the planner publishes the applied
û = û_int − d of core/governor.py; every jump it limits is a WARN on /diagnostics. With margin
`measured` it computes V_g(t_k) from plant/state t_k and its own x̂_k, û_k (what the interface
computes) before it computes step k+1, so it looks ahead at most one step.
"""

from __future__ import annotations

import time

import numpy as np
from rclpy.clock import Clock, ClockType
from sensor_msgs.msg import JointState

from ..core import certificate as cf
from ..core.governor import Governor
from ..core.rollout import AbstractRollout, IntervalBound, interval_bound, step_jumps
from .gaas_node import GaasNode
from .names import ABSTRACT_INPUT, ABSTRACT_JUMPS, ABSTRACT_STATE, PLANT_STATE
from .node_main import run
from .stamps import next_index
from .messages import (WARN, MessageError, decode, diagnostics, input_message, joint_state, jumps_message, state_labels,
                       status, topic_labels, vector)

KEEP = 64             # published steps kept for measuring V_g (realtime samples may arrive late)


class AbstractPlanner(GaasNode):
    def __init__(self) -> None:
        super().__init__("abstract_planner")
        self.lookahead = self._param("lookahead")

    def configure(self) -> None:
        super().configure()
        sc = self.scenario
        a = sc.problem.abstract
        self.gov: Governor | None = None
        self.measured = self.governor.measures
        if self.governor.active:       # the gAAS certificate, also when the interface runs the baseline
            c = self.certified
            x0, xh0, uh0 = sc.initial_state()
            self.cert = c.cert
            self.gov = Governor(c.relation, self.step, self.governor, self.t0,
                                cf.simulation_function(c.cert, x0, xh0, uh0))
            self.get_logger().info(f"governor {self.governor.policy} ({self.governor.margin} margin), jump fraction "
                                   f"f = {self.gov.fraction:.6g}: {self.gov.note}")
        self.rollout = AbstractRollout(a, sc.controller, self.t0, sc.initial.xhat, self.gov)
        self.k = -1
        self.plant_k = -1                     # the last plant step seen
        if self.measured and self.lookahead > 1:
            self.get_logger().info(f"governor margin measured: lookahead {self.lookahead} reduced to 1")
            self.lookahead = 1
        self.sent: dict[int, tuple[np.ndarray, np.ndarray]] = {}   # k -> (x̂_k, û_k) published
        self.states: dict[int, np.ndarray] = {}                     # k -> x_k not yet measured
        self.limits_reported = 0
        self.xlabels = topic_labels(ABSTRACT_STATE, a.n)
        self.plant_labels = state_labels(sc)
        self.pub_state = self.loop_publisher(JointState, ABSTRACT_STATE, self.qos)
        self.pub_input = self.loop_publisher(JointState, ABSTRACT_INPUT, self.qos)
        self.pub_jumps = self.loop_publisher(JointState, ABSTRACT_JUMPS, self.qos)
        self.started: float | None = None     # realtime: wall time of t0, from the plant's first state

    def activate(self) -> None:
        self.create_loop_subscription(JointState, PLANT_STATE, self.on_plant_state, "plant_simulator")
        if self.mode == "realtime":
            self.create_timer(self.step, self.on_tick, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def run_complete(self) -> bool:
        """Every step published and, lockstep, the plant's last state seen (the interface has all it needs)."""
        return self.activated and self.k >= self.steps and (self.mode == "realtime" or self.plant_k >= self.steps)

    def on_tick(self) -> None:
        """Realtime: the step the wall clock has reached since t0 (after a stall, the missed steps in order)."""
        if self.started is not None:
            self.advance_to(min(int((time.monotonic() - self.started) / self.step + 1e-9), self.steps))

    def on_plant_state(self, data: bytes) -> None:
        """Only the stamp is used (x stays the plant's). Lockstep: the plant steps one at a time, so the only
        stamp accepted is the step after the last one; realtime: any newer one (a stalled reader may
        have lost older samples from its history)."""
        try:
            msg = decode(data, PLANT_STATE, self.plant_labels)
            x = vector(msg, self.scenario.problem.concrete.n, PLANT_STATE)
            k, defect = next_index(self.grid, self.mode, PLANT_STATE, msg.stamp, self.plant_k)
        except MessageError as exc:
            k, defect = None, str(exc)
        if k is None:
            return self.reject(defect, self.time_of(self.plant_k + 1))
        self.plant_k = k
        if self.measured:
            self.states[k] = x
            self.measure()
        if self.mode == "realtime":                         # the plant owns t0: align the wall clock to it
            if self.started is None:
                self.started = time.monotonic() - k * self.step
                self.advance_to(min(k, self.steps))
        elif k + self.lookahead > self.k:
            self.advance_to(min(k + self.lookahead, self.steps))

    def measure(self) -> None:
        """Margin measured: V_g(t_j) for every step j with both x_j and our x̂_j, û_j, in order."""
        for j in sorted(j for j in self.states if j in self.sent):
            self.gov.observe(self.time_of(j), cf.simulation_function(self.cert, self.states.pop(j), *self.sent[j]))
        for j in [j for j in self.states if j < self.k - KEEP]:
            del self.states[j]

    def advance_to(self, k: int) -> None:
        while self.k < k:                                   # every step in order, none skipped
            self.k += 1
            t = self.time_of(self.k)
            segments, events = self.rollout.advance(t)
            jumps = step_jumps(events)
            ro = self.rollout
            bound = interval_bound(ro.sys, segments) or IntervalBound.at(ro.xhat, ro.uhat, ro.rate())  # t0: the instant
            for e in jumps:
                self.get_logger().info(f"jump of û at τ = {e[0]:.9g}: δ = {(e[2] - e[1]).tolist()}")
            if jumps:                                       # only for a step with jumps (abstract/input counts them)
                self.pub_jumps.publish(jumps_message(t, jumps))
            self.pub_state.publish(joint_state(t, ro.xhat, self.xlabels))
            self.pub_input.publish(input_message(t, ro.uhat, ro.rate(), bound, len(jumps)))
            if self.gov is not None:
                self.report_limits(t)
                if self.measured:
                    self.sent[self.k] = (self.rollout.xhat.copy(), self.rollout.uhat.copy())
                    self.sent.pop(self.k - KEEP, None)
                    self.measure()

    def report_limits(self, t: float) -> None:
        """Each jump or ramp the governor limited since the last step: a WARN on /diagnostics."""
        for lim in self.gov.limits[self.limits_reported:]:
            text = lim.describe(self.governor.policy)
            self.get_logger().warning(text)
            values = {"governor": self.governor.policy, "wanted": lim.wanted, "applied": lim.applied,
                      "allowance": lim.allowance, "withheld": lim.withheld, "kind": lim.kind,
                      "limited": len(self.gov.limits)}
            self.pub_diag.publish(diagnostics(t, [status("gaas_ros: abstract_planner governor", WARN, text, values)]))
        self.limits_reported = len(self.gov.limits)

    def report_sections(self) -> dict[str, dict[str, object]]:
        gov = getattr(self, "gov", None)          # configured: the governor's report
        return {} if gov is None else {"governor": gov.summary(self.rollout.t)}


def main(argv: list[str] | None = None) -> int:
    return run(AbstractPlanner, argv)


if __name__ == "__main__":
    raise SystemExit(main())
