"""abstract_planner: the abstract closed loop x̂' = Â x̂ + B̂ û, integrated exactly (core/rollout.py).

Lockstep: on plant/state stamped t_k it advances to t_{k+L} (L = parameter lookahead, default 1),
publishing for each new step j abstract/jumps (every jump of û in (t_{j-1}, t_j]), abstract/state
= x̂_j and abstract/input = û(t_j⁺) with velocity dû/dt. The abstract loop is autonomous (it never
reads the plant), so step k+1's samples can be computed while the plant and the interface are
still at step k: with L = 1 the planner is off the loop's critical path (plant → interface → plant)
and the run is the same to the last bit. L = 0 is strict step-by-step lockstep.
Realtime: the same on a wall-clock timer at rate 1/step, at the step the wall clock has reached
since the plant's first plant/state (t0 is the plant's).
"""

from __future__ import annotations

from rclpy.clock import Clock, ClockType
import time

from rcl_interfaces.msg import ParameterType
from sensor_msgs.msg import JointState

from ..core.rollout import AbstractRollout
from .common import ABSTRACT_INPUT, ABSTRACT_JUMPS, ABSTRACT_STATE, PLANT_STATE, GaasNode, run
from .messages import MessageError, from_time, joint_state, jumps_message, labels, vector


class AbstractPlanner(GaasNode):
    def __init__(self) -> None:
        super().__init__("abstract_planner")
        a = self.scenario.problem.abstract
        self.rollout = AbstractRollout(a, self.scenario.controller, self.t0, self.scenario.initial.xhat)
        self.k = -1
        self.plant_k = -1                     # the last plant step seen
        self.lookahead = self._param("lookahead", 1, "lockstep: steps computed ahead of the plant's stamp",
                                     ParameterType.PARAMETER_INTEGER, integer=(0, 10))
        self.xlabels, self.ulabels = labels("xhat", a.n), labels("uhat", a.m)
        self.pub_state = self.create_publisher(JointState, ABSTRACT_STATE, self.qos)
        self.pub_input = self.create_publisher(JointState, ABSTRACT_INPUT, self.qos)
        self.pub_jumps = self.create_publisher(JointState, ABSTRACT_JUMPS, self.qos)
        self.started: float | None = None     # realtime: wall time of t0, from the plant's first state
        self.create_subscription(JointState, PLANT_STATE, self.on_plant_state, self.qos)
        if self.mode == "realtime":
            self.create_timer(self.step, self.on_tick, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.ready()

    def on_tick(self) -> None:
        """Realtime: the step the wall clock has reached since t0 (after a stall, the missed steps in order)."""
        if self.started is not None:
            self.advance_to(min(int((time.monotonic() - self.started) / self.step + 1e-9), self.steps))

    def on_plant_state(self, msg: JointState) -> None:
        """Only the stamp is used (x stays the plant's). Lockstep: the plant steps one at a time, so the only
        stamp accepted is the step after the last one; realtime: any newer one (a stalled reader may
        have lost older samples from its history)."""
        try:
            vector(msg, self.scenario.problem.concrete.n, PLANT_STATE)
            k, defect = self.next_index(PLANT_STATE, from_time(msg.header.stamp), self.plant_k)
        except MessageError as exc:
            k, defect = None, str(exc)
        if k is None:
            return self.reject(defect, self.time_of(self.plant_k + 1))
        self.plant_k = k
        if self.mode == "realtime":                         # the plant owns t0: align the wall clock to it
            if self.started is None:
                self.started = time.monotonic() - k * self.step
                self.advance_to(min(k, self.steps))
        elif k + self.lookahead > self.k:
            self.advance_to(min(k + self.lookahead, self.steps))

    def advance_to(self, k: int) -> None:
        while self.k < k:                                   # every step in order, none skipped
            self.k += 1
            t = self.time_of(self.k)
            _, events = self.rollout.advance(t)
            jumps = [(e.t, e.uhat_minus, e.uhat_plus, e.xhat) for e in events if e.is_jump]
            for e in jumps:
                self.get_logger().info(f"jump of û at τ = {e[0]:.9g}: δ = {(e[2] - e[1]).tolist()}")
            self.pub_jumps.publish(jumps_message(t, jumps))
            self.pub_state.publish(joint_state(t, self.rollout.xhat, self.xlabels))
            self.pub_input.publish(joint_state(t, self.rollout.uhat, self.ulabels, self.rollout.rate()))


def main(argv: list[str] | None = None) -> int:
    return run(AbstractPlanner, argv)


if __name__ == "__main__":
    raise SystemExit(main())
