"""interface: applies u_g and checks the relation at every step (all formulas from core/).

Lockstep step k waits for plant/state, abstract/state and abstract/input stamped t_k, and for
abstract/jumps of t_k when abstract/input says the step has jumps; then core/monitor.RelationMonitor
judges the step (jumps a-priori at the run's jump fraction f and measured, undeclared jumps, r̄ on the
interval's sups, V_g, ‖y − ŷ‖, saturation, the counters) exactly as `gaas simulate --mode sampled` does
(u is held over each step in both modes, so f is the one the step is certified for, core/governor.py
jump_fraction, the planner's governor's too), and this node publishes u_k (saturated at
b), V_g, ‖y − ŷ‖ and /diagnostics. Realtime: the same on every plant/state with the latest abstract
samples and a staleness check; jumps are checked as they arrive (a-priori from the scenario's V_g(t0)
when no plant/state has come yet).
Peers: plant/input is offered only once the planner's topics have matched and the planner's
`certificate_id` parameter equals this node's (the plant starts on that); abstract samples from a
planner on another certificate are refused and reported. The run is complete at the last step.
"""

from __future__ import annotations

import time

import numpy as np
from rclpy.clock import Clock, ClockType
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from ..core import certificate as cf
from ..core.baseline import baseline_certificate, baseline_rbar_max
from ..core.governor import jump_fraction
from ..core.monitor import RelationMonitor
from ..core.relation import Relation
from .gaas_node import GaasNode
from .names import (ABSTRACT_INPUT, ABSTRACT_JUMPS, ABSTRACT_STATE, MODEL_MISMATCH, OUTPUT_ERROR, PLANT_INPUT,
                    PLANT_STATE, SIM_FUNCTION)
from .node_main import run
from .planner_watch import PlannerWatch
from .relation_status import RelationStatus, levels
from .stamps import buffered_index
from .compat.cdr import JointSample, float64
from .messages import (ERROR, AbstractInput, MessageError, decode, held_input, input_labels, joint_state,
                       parse_input, parse_jumps, state_labels, topic_labels, vector)



class Interface(GaasNode):
    def __init__(self) -> None:
        super().__init__("interface")
        self.method = self._param("method")
        self.stale_timeout = self._param("stale_timeout")
        self.stale_policy = self._param("stale_policy")

    def configure(self) -> None:
        super().configure()
        sc, c = self.scenario, self.certified
        problem, cert, rmax = c.problem, c.cert, c.rbar_max
        if self.method == "baseline":
            cert = baseline_certificate(problem, cert)
            rmax = baseline_rbar_max(problem, cert)
        self.problem, self.cert, self.rmax = problem, cert, rmax
        self.eps, self.b = problem.epsilon, problem.input_bound
        c, a = problem.concrete, problem.abstract
        self.n, self.m, self.nr, self.mr = c.n, c.m, a.n, a.m
        # u is held over each step (lockstep and realtime): jumps are judged at the run's jump fraction, the one
        # the planner's governor admits them at (computed as the planner computes it, on the gAAS certificate)
        run = self.certified
        self.judged_fraction, how = jump_fraction(run.relation, self.step, self.governor,
                                                  cf.simulation_function(run.cert, *sc.initial_state()))
        self.get_logger().info(f"jumps judged at jump fraction f = {self.judged_fraction:.6g} of the Corollary's "
                               f"allowance ({how})")
        self.monitor = RelationMonitor(Relation(problem, cert, rmax), self.step, saturate=True,   # every per-step check
                                       jump_fraction=self.judged_fraction)
        if self.mode == "realtime":      # jumps may come before the first plant/state: ω from the scenario's V_g(t0)
            self.monitor.start(self.t0, cf.simulation_function(cert, *sc.initial_state()))
        self.pending: dict[int, dict[str, object]] = {}
        self.latest: dict[str, tuple[float, object]] = {}
        self.last_stamp: dict[str, int] = {}              # realtime: newest stamp per topic
        self.previous: tuple[int | None, np.ndarray] | None = None   # realtime: (k, x_k) of the last plant/state
        self.last_state_wall: float | None = None         # wall time of the last plant/state
        self.last_u: np.ndarray | None = None
        self.done = False
        self.count = dict(rejected=0, stale=0)          # the node's own; the relation's are the monitor's
        self.relation_status = RelationStatus(self)      # its statuses on /diagnostics
        self.ulabels = topic_labels(PLANT_INPUT, self.m)
        self.names = {PLANT_STATE: state_labels(self.scenario),      # as published
                      ABSTRACT_STATE: topic_labels(ABSTRACT_STATE, self.nr), ABSTRACT_INPUT: input_labels(self.mr)}
        self.pub_u = None                                # offered once the planner is heard and agrees (PlannerWatch)
        self.pub_v = self.loop_publisher(Float64, SIM_FUNCTION, self.qos)
        self.pub_err = self.loop_publisher(Float64, OUTPUT_ERROR, self.qos)
        # the realized mismatch of each tested step, the smallest w̄ its residual is consistent with (docs/robustness.md);
        # offered always (a recorder matches every loop topic before the plant starts), written only with a disturbance
        self.pub_mismatch = self.loop_publisher(Float64, MODEL_MISMATCH, self.qos)
        self.assumed = problem.disturbance is not None
        self.planners = PlannerWatch(self)               # who may drive it, and what it holds until then

    def activate(self) -> None:
        self.subs = {topic: self.create_loop_subscription(
            JointState, topic, lambda data, t=topic: self.planners.receive(t, data),
            "plant_simulator" if topic == PLANT_STATE else "abstract_planner")
            for topic in (PLANT_STATE, ABSTRACT_STATE, ABSTRACT_INPUT, ABSTRACT_JUMPS)}
        # The plant starts once plant/input is offered: that waits here until the planner's topics have
        # matched (the plant cannot see this link; discovery may take a FastDDS re-announcement, ~3 s)
        # and the planner runs the same certificate.
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.planners.timer = self.create_timer(0.02, self.planners.check, clock=steady)
        self.create_timer(self.stale_timeout / 2, self.relation_status.check_plant_alive, clock=steady)

    def run_complete(self) -> bool:
        return self.activated and self.done

    # --- input -----------------------------------------------------------------------------
    def on_message(self, topic: str, data: bytes) -> None:
        try:
            msg = decode(data, topic, self.names.get(topic))
            value = self.parse(topic, msg)
            held = held_input(msg, self.m, topic) if topic == PLANT_STATE else None
        except MessageError as exc:
            self.reject(str(exc))
            return
        stamp = msg.stamp
        if topic == PLANT_STATE:
            self.last_state_wall = time.monotonic()
        if self.mode == "realtime":
            if stamp <= self.last_stamp.get(topic, -1):
                self.reject(f"{topic}: stamp t = {stamp * 1e-9:.9g} s is not newer than the last one "
                            f"({self.last_stamp[topic] * 1e-9:.9g} s): duplicate or out of order")
                return
            self.last_stamp[topic] = stamp
            self.latest[topic] = (time.monotonic(), value)
            if topic == ABSTRACT_JUMPS and value:
                x = self.latest.get(PLANT_STATE, (0.0, None))[1]      # measured with the latest x, if any
                found = levels(self.monitor.check_jumps(value, None if x is None else lambda _t: x))
                if found:               # said at once: the next plant/state may be long in coming, or never come
                    self.relation_status.say(stamp * 1e-9, found)
            if topic == PLANT_STATE:
                self.realtime_step(stamp, value, held)
            return
        k, defect = buffered_index(self.grid, topic, stamp, self.monitor.count["steps"], self.pending)
        if k is None:
            self.reject(defect)
        else:
            self.pending.setdefault(k, {})[topic] = value
        while (k := self.monitor.count["steps"]) in self.pending and self.complete(k, self.pending[k]):
            self.lockstep_step(k, self.pending.pop(k))

    def complete(self, k: int, parts: dict[str, object]) -> bool:
        """Step k has its samples, and its jumps if abstract/input declares any (a jumps message that
        contradicts the count is rejected and awaited again)."""
        if not all(t in parts for t in (PLANT_STATE, ABSTRACT_STATE, ABSTRACT_INPUT)):
            return False
        declared = parts[ABSTRACT_INPUT].jumps
        jumps = parts.get(ABSTRACT_JUMPS)
        if jumps is not None and len(jumps) != declared:
            del parts[ABSTRACT_JUMPS]
            self.reject(f"{ABSTRACT_JUMPS}: t = {self.time_of(k):.9g} s holds {len(jumps)} jumps, {ABSTRACT_INPUT} "
                        f"declares {declared}")
            return False
        return declared == 0 or jumps is not None

    def parse(self, topic: str, msg: JointSample) -> object:
        if topic == PLANT_STATE:
            return vector(msg, self.n, topic)
        if topic == ABSTRACT_STATE:
            return vector(msg, self.nr, topic)
        if topic == ABSTRACT_INPUT:
            return parse_input(msg, self.mr, topic)
        return parse_jumps(msg, self.mr, self.nr, topic)

    # --- one step ----------------------------------------------------------------------------
    def lockstep_step(self, k: int, parts: dict[str, object]) -> None:
        inp: AbstractInput = parts[ABSTRACT_INPUT]
        self.apply(self.time_of(k), parts[PLANT_STATE], parts[ABSTRACT_STATE], inp, parts.get(ABSTRACT_JUMPS, []),
                   [], final=k >= self.steps)
        if k >= self.steps:
            self.done = True

    def realtime_step(self, stamp: int, x: np.ndarray, held: np.ndarray | None) -> None:
        """Step k as it comes: x_{k−1} → x_k tested against ‖w‖ ≤ w̄ under the u the plant held (its effort)
        when x_{k−1} came too; then u_k from the newest abstract samples, or the stale policy."""
        now = time.monotonic()
        t = stamp * 1e-9
        k = self.grid.index_of_stamp(stamp)
        previous, self.previous = self.previous, (k, x)
        if self.assumed and held is not None and k is not None and previous and previous[0] == k - 1:
            found = levels(self.monitor.assume(t, x, (self.step, previous[1], held), k))
            self.publish_mismatch(t)
            if found:
                self.relation_status.say(t, found)
        if ABSTRACT_STATE not in self.latest or ABSTRACT_INPUT not in self.latest:
            return
        self.done = k is not None and k >= self.steps
        age = now - min(self.latest[ABSTRACT_STATE][0], self.latest[ABSTRACT_INPUT][0])
        if age > self.stale_timeout:                 # never extrapolate: the configured safe input instead
            self.count["stale"] += 1
            hold = self.stale_policy == "hold" and self.last_u is not None
            u = self.last_u if hold else np.zeros(self.m)
            self.pub_u.publish(joint_state(t, u, self.ulabels))
            text = (f"abstract samples are stale: {age:.3f} s old > stale_timeout {self.stale_timeout:g} s; "
                    + ("holding the last valid u" if hold else "applying u = 0"))
            self.relation_status.say(t, [(ERROR, text)])
            return
        self.apply(t, x, self.latest[ABSTRACT_STATE][1], self.latest[ABSTRACT_INPUT][1], None, [])

    def apply(self, t: float, x, xhat, inp: AbstractInput, jumps, faults: list[tuple[int, str]],
              final: bool = False) -> None:
        """u_k first (the plant waits for it), then the monitor's judgement of the step, V_g, ‖y − ŷ‖, status.
        `jumps` None: realtime (jumps were checked as they came)."""
        u, clipped = self.monitor.input(x, xhat, inp.uhat)
        finite = bool(np.all(np.isfinite(u)))
        if finite:                    # first: the plant waits for u; the checks below are off its critical path
            self.pub_u.publish(joint_state(t, u, self.ulabels))
        else:                                                # never publish a non-finite input
            faults.append((ERROR, "u_g is not finite; input withheld"))
        r = self.monitor.step(t, x, xhat, inp.uhat, inp.rate, inp.bound, jumps, (u, clipped))
        self.pub_v.publish(float64(r.V))
        self.pub_err.publish(float64(r.output_error))
        if jumps is not None:            # lockstep: the step was tested in monitor.step (realtime: as it came)
            self.publish_mismatch(t)
        if finite:
            self.last_u = u
        self.relation_status.publish(t, r.V, r.output_error, faults + levels(r.findings), final)

    def publish_mismatch(self, t: float) -> None:
        """The realized mismatch of the step to t, if it was tested (docs/robustness.md, (R6))."""
        a = self.monitor.last_assumption() if self.assumed else None
        if a is not None and a.t == t:
            self.pub_mismatch.publish(float64(a.mismatch))

    def reject(self, reason: str) -> None:
        self.relation_status.published += 1      # GaasNode.reject publishes one
        super().reject(reason, self.time_of(self.monitor.count["steps"]), " input")
        self.count["rejected"] = self.rejected

    def _drop(self) -> None:
        super()._drop()
        self.count["rejected"] = self.rejected

    def summary(self) -> dict[str, object]:
        return {"method": self.method, "epsilon": self.eps, "input_bound": self.b,
                "statuses": self.relation_status.published,
                **self.monitor.summary(), **self.count}

    def report_sections(self) -> dict[str, dict[str, object]]:
        return {"relation": self.summary()} if self.activated else {}


def main(argv: list[str] | None = None) -> int:
    return run(Interface, argv)


if __name__ == "__main__":
    raise SystemExit(main())
