"""plant_simulator: steps the scenario's plant (core/plants.py: its own LTI model exactly, ZOH and matrix
exponential, or a MuJoCo model) with u held over each step; owns /clock in lockstep.

Lockstep step k: publish plant/state = x_k and /clock = t_k, wait for plant/input stamped t_k,
then x_{k+1} = the plant's step from x_k under u_k (LTI: Φ x_k + Γ u_k, + Γ_w w_k under a declared
disturbance's signal; the worst_case signal needs x̂_k and û_k too, so the plant then also reads
abstract/state and abstract/input). Lockstep waits for u_k however long its peers stall (a WARN every
step_timeout); it ends the run at once, with an ERROR naming it, only when a peer of the run leaves the
graph (it exited, was killed, or was silent past the DDS participant lease, ros/dds.py) or a required
reader of plant/state is unmatched. Before t_0 (once active) it waits until every expected subscriber of
plant/state and the interface's plant/input publisher have matched, so no message is lost; the run's
start and end are its statuses' key `phase` on /diagnostics (ros/run_report.py).
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
from rclpy.clock import Clock as Clock_, ClockType
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from ..core.disturbance import Drive
from ..core.plants import PlantError, make_plant
from .compat.cdr import clock
from .gaas_node import GaasNode
from .names import ABSTRACT_INPUT, ABSTRACT_STATE, CLOCK, PLANT_INPUT, PLANT_STATE
from .node_main import run
from .stamps import buffered_index, next_index
from .messages import (ERROR, OK, WARN, MessageError, decode, diagnostics, input_labels, joint_state, parse_input,
                       stamp_ns, state_labels, status, topic_labels, vector)
from .run_report import ABORTED, COMPLETE, PHASE, RUNNING, latency_text
from .plant_realtime import PlantRealtime
from .plant_peers import STATUS, PlantPeers



def run_signal(scenario, scale: float | None):
    """The declared disturbance's signal, scaled by the run's disturbance_scale: w_k = w(t_k) held over the step
    with u_k, x_{k+1} = Φx_k + Γu_k + Γ_w w_k, as `gaas simulate --mode sampled` (docs/robustness.md)."""
    signal = scenario.disturbance_signal
    if signal is not None and scale:
        signal = dataclasses.replace(signal, scale=signal.scale * scale)
    return signal


class PlantSimulator(GaasNode):
    def __init__(self) -> None:
        super().__init__("plant_simulator")
        self.expected = self._param("expected_subscribers")
        self.ready_timeout = self._param("ready_timeout")
        self.step_timeout = self._param("step_timeout")
        self.stale_timeout = self._param("stale_timeout")
        self.disturbance_scale = self._param("disturbance_scale")

    def configure(self) -> None:
        super().configure()
        c = self.scenario.problem.concrete
        self.sys = c
        self.plant = make_plant(self.scenario)    # reset to the scenario's initial x
        self.signal = run_signal(self.scenario, self.disturbance_scale)
        self.drive = None if self.signal is None else Drive(self.scenario.problem, self.certified.cert, self.signal)
        # worst_case: w_k from e_k = x_k − P x̂_k − S û_k (the certificate's M, P, S), so step k waits for x̂_k, û_k
        self.reads_abstract = self.signal is not None and self.signal.state_dependent
        a = self.scenario.problem.abstract
        self.abstract_labels = {ABSTRACT_STATE: topic_labels(ABSTRACT_STATE, a.n), ABSTRACT_INPUT: input_labels(a.m)}
        self.abstract: dict[int, dict[str, np.ndarray]] = {}   # lockstep: step k → {topic: x̂_k or û_k}
        self.latest: dict[str, np.ndarray] = {}                # realtime: the newest x̂, û
        self.pending_u: np.ndarray | None = None               # lockstep: u_k, until x̂_k and û_k are in
        self.x = self.plant.state
        self.held: np.ndarray | None = None      # realtime: the u held over the step into x_k (plant/state's effort)
        self.k = 0
        self.labels = state_labels(self.scenario)
        self.input_labels = topic_labels(PLANT_INPUT, c.m)
        self.pub_state = self.loop_publisher(JointState, PLANT_STATE, self.qos)
        # /clock stays for recordings and replay; no node of the loop subscribes to it (they step on plant/state)
        self.pub_clock = self.loop_publisher(Clock, CLOCK, self.qos) if self.mode == "lockstep" else None
        self.last_step_wall = None
        self.started_wall: float | None = None  # monotonic time of the first step
        self.peers = PlantPeers(self)
        self.realtime = PlantRealtime(self, c.m)

    def activate(self) -> None:
        self.sub_input = self.create_loop_subscription(JointState, PLANT_INPUT, self.on_input, "interface")
        self.sub_abstract = [self.create_loop_subscription(JointState, t, lambda data, t=t: self.on_abstract(t, data),
                                                           "abstract_planner")
                             for t in (ABSTRACT_STATE, ABSTRACT_INPUT) if self.reads_abstract]
        self.started = self.peers.said = time.monotonic()
        self.steady = Clock_(clock_type=ClockType.STEADY_TIME)   # timers must not wait for /clock: we own it
        self.waiting = self.create_timer(0.02, self.wait_for_peers, clock=self.steady)

    # --- start-up -------------------------------------------------------------------------
    def wait_for_peers(self) -> None:
        """t0 once every expected reader of plant/state and the interface's plant/input have matched, and an
        interface on this certificate (its certificate_id parameter) publishes plant/input. The interface
        offers plant/input only once it has heard a planner on its certificate (a link the plant cannot
        see); a recorder subscribes to plant/state only once it hears every other topic."""
        subs = self.peers.ready_subscribers()
        pubs = self.sub_input.get_publisher_count()
        interfaces, wrong = self.peers.interfaces()
        planner = all(s.get_publisher_count() >= 1 for s in self.sub_abstract)   # worst_case: x̂ and û heard
        if subs >= self.expected and pubs >= 1 and interfaces and planner and not wrong:
            self.waiting.cancel()
            kind = "reliable subscribers" if self.mode == "lockstep" else "subscribers"   # PlantPeers
            self.get_logger().info(f"started: {subs} {kind} on {PLANT_STATE}, {self.steps} steps of {self.step:g} s")
            self.say(OK, f"running: {self.steps} steps of {self.step:g} s", {
                PHASE: RUNNING, "steps": self.steps, "step": self.step, "subscribers": subs,
                "certificate_id": self.certified.id})
            self.started_wall = time.monotonic()
            if self.mode == "lockstep":
                self.peers.known = self.peers.in_graph()
            self.publish_step()
            if self.mode == "lockstep":
                self.peers.watchdog = self.create_timer(0.5, self.peers.check_progress, clock=self.steady)
            else:
                self.create_timer(self.step, self.realtime.tick, clock=self.steady)
            return
        self.peers.still_waiting(subs, len(interfaces), planner)

    # --- stepping ---------------------------------------------------------------------------
    def publish_step(self) -> None:
        t = self.time_of(self.k)
        # first: the planner steps on it. Realtime: effort = the u held over the step into x_k (the interface
        # cannot know which input arrived in time), for the assumption test of that step (docs/robustness.md)
        self.pub_state.publish(joint_state(t, self.x, self.labels, effort=self.held))
        if self.pub_clock is not None:
            self.pub_clock.publish(clock(stamp_ns(t)))
        self.last_step_wall = time.monotonic()
        if self.mode == "realtime":
            self.realtime.sent_state(self.k)

    def on_input(self, data: bytes) -> None:
        try:
            msg = decode(data, PLANT_INPUT, self.input_labels)
            u = vector(msg, self.sys.m, PLANT_INPUT)
        except MessageError as exc:
            self.reject_input(str(exc))
            return
        if self.finished:
            return
        # realtime: newer than the input in force; lockstep: the input for the step awaited, t_k
        k, defect = next_index(self.grid, self.mode, PLANT_INPUT, msg.stamp,
                               self.realtime.u_k if self.mode == "realtime" else self.k - 1)
        if k is None:
            self.reject_input(defect)
            return
        if self.mode == "realtime":
            self.realtime.input(k, u)
            return
        if self.k >= self.steps:
            self.get_logger().info(f"run complete: {self.steps} steps, t = {self.time_of(self.k):g}")
            self.finish(0)
            return
        if self.pub_state.get_subscription_count() < self.expected:   # never step past a reader that left
            self.peers.check()
            return
        if self.pending_u is not None:
            self.reject_input(f"{PLANT_INPUT}: stamp t = {self.time_of(k):.9g} s repeats a sample already received "
                              "(duplicate or out of order)")
            return
        self.peers.input_came()
        self.pending_u = u
        self.try_step()

    def on_abstract(self, topic: str, data: bytes) -> None:
        """worst_case: x̂_k or û_k (lockstep: held until step k, the planner may be ahead; realtime: the newest)."""
        try:
            msg = decode(data, topic, self.abstract_labels[topic])
            value = (vector(msg, len(self.abstract_labels[topic]), topic) if topic == ABSTRACT_STATE
                     else parse_input(msg, self.scenario.problem.abstract.m, topic).uhat)
        except MessageError as exc:
            self.reject_input(str(exc))
            return
        if self.finished:
            return
        if self.mode == "realtime":
            self.latest[topic] = value
            return
        k, defect = buffered_index(self.grid, topic, msg.stamp, self.k, self.abstract)
        if k is None:
            self.reject_input(defect)
            return
        self.abstract.setdefault(k, {})[topic] = value
        self.try_step()

    def try_step(self) -> None:
        """Lockstep: step k once u_k is in, and x̂_k, û_k too when the signal needs them."""
        parts = self.abstract.get(self.k, {})
        if self.pending_u is None or len(parts) < len(self.sub_abstract):
            return
        u, self.pending_u = self.pending_u, None
        self.abstract.pop(self.k, None)
        if self.advance(u, parts):
            self.publish_step()

    def advance(self, u: np.ndarray, abstract: dict[str, np.ndarray]) -> bool:
        """x_{k+1}: the plant's step under u_k held (with w_k = w(t_k) under a disturbance signal; worst_case
        from e_k = x_k − P x̂_k − S û_k, as `gaas simulate --mode sampled`). False: the plant failed (a MuJoCo
        model diverged), said with an ERROR, and the run ends."""
        try:
            self.x = self.plant.step(u, self.step, None if self.signal is None else self.disturbance(abstract))
        except PlantError as exc:
            self.get_logger().error(f"{exc} (t = {self.time_of(self.k):g}); ending the run")
            self.say(ERROR, str(exc), {"steps": self.k})
            self.finish(1)
            return False
        self.k += 1
        return True

    def disturbance(self, abstract: dict[str, np.ndarray]) -> np.ndarray:
        """w_k as `gaas simulate --mode sampled` evaluates it (core/disturbance.Drive)."""
        if self.reads_abstract and len(abstract) < 2:   # realtime before the planner's first samples: w = 0
            return np.zeros(self.scenario.problem.disturbance.n_w)
        return self.drive.at(self.time_of(self.k), self.x, abstract.get(ABSTRACT_STATE), abstract.get(ABSTRACT_INPUT))

    def reject_input(self, reason: str) -> None:
        self.reject(reason, self.time_of(self.k))

    def report_sections(self) -> dict[str, dict[str, object]]:
        lat = self.realtime.latency(self.k, self.step) if self.mode == "realtime" else None
        return {} if lat is None else {"latency": lat}

    def stopped_early(self) -> None:
        """A stop asked for (SIGINT, SIGTERM) before the last step: said in the log and on /diagnostics."""
        text = f"run stopped by a signal at step {self.k} of {self.steps} (t = {self.time_of(self.k):g})"
        self.get_logger().warning(text)
        self.say(WARN, text, {"steps": self.k, "rejected": self.rejected, "stale_steps": self.realtime.stale_inputs})

    def say(self, level: int, text: str, values: dict[str, object]) -> None:
        """A status of the plant on /diagnostics at its current step (t_k; t0 before the first)."""
        self.pub_diag.publish(diagnostics(self.time_of(self.k), [status(STATUS, level, text, values)]))

    def finish(self, code: int) -> None:
        if self.started_wall is not None:
            self.loop_s = time.monotonic() - self.started_wall      # the launcher's real-time factor
        if self.mode == "realtime":
            self.realtime.sent.pop(self.k, None)        # the last state needs no answer
            self.get_logger().info(latency_text(self.realtime.latency(self.k, self.step)))
        self.say(OK if code == 0 else WARN, "run complete" if code == 0 else "run aborted",
                 {PHASE: COMPLETE if code == 0 else ABORTED, "steps": self.k, "rejected": self.rejected,
                  "stale_steps": self.realtime.stale_inputs})
        self.finished, self.exit_code = True, code


def main(argv: list[str] | None = None) -> int:
    return run(PlantSimulator, argv)


if __name__ == "__main__":
    raise SystemExit(main())
