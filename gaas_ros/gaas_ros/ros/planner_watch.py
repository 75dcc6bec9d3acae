"""The planner an interface takes x̂ and û from: one certificate per run. plant/input is offered only once a
planner on this certificate is heard on all three abstract topics (the plant starts once it is offered, and
cannot see this link); while any publisher of them runs another certificate, their samples are refused (an
ERROR on /diagnostics naming both ids). A publisher without a certificate_id is reported (WARN), not refused."""

from __future__ import annotations

from rclpy.clock import Clock, ClockType
from sensor_msgs.msg import JointState

from .messages import ERROR, WARN
from .names import ABSTRACT_INPUT, ABSTRACT_JUMPS, ABSTRACT_STATE, PLANT_INPUT, PLANT_STATE, node_of

PEER_PERIOD = 1.0       # s (wall): how often a running interface looks for abstract publishers that joined


class PlannerWatch:
    def __init__(self, node) -> None:
        self.node = node
        self.unnamed: set[str] = set()                   # abstract publishers without a certificate_id (reported)
        self.refusing = ""                               # why abstract samples are refused ("" : accepted)
        self.held: list[tuple[str, bytes]] = []          # samples that came before plant/input was offered
        self.timer = None                                # the fast look, until plant/input is offered

    def check(self) -> None:
        n = self.node
        ids = n.certificates.of_publishers(ABSTRACT_STATE)
        t = n.time_of(n.monitor.count["steps"])
        for peer, i in ids.items():
            if i == "" and peer not in self.unnamed:
                self.unnamed.add(peer)
                n.relation_status.say(t, [(WARN, f"{peer} publishes {ABSTRACT_STATE} without a certificate_id "
                                                 "parameter: its certificate cannot be compared")])
        wrong = {p: i for p, i in ids.items() if i and i != n.certified.id}
        reason = "; ".join(f"{p} runs certificate {i}, this interface {n.certified.id}" for p, i in wrong.items())
        if reason and reason != self.refusing:
            n.get_logger().error(f"refusing the abstract samples: {reason}")
            n.relation_status.say(t, [(ERROR, f"certificate mismatch: {reason}; abstract samples refused")])
        self.refusing = reason
        if n.pub_u is not None or wrong:
            return
        planners = {p for p, i in ids.items() if i == n.certified.id}
        heard = planners and all(n.subs[topic].get_publisher_count() >= 1 and planners <= {
            node_of(i) for i in n.get_publishers_info_by_topic(n.resolve_topic_name(topic))}
            for topic in (ABSTRACT_STATE, ABSTRACT_INPUT, ABSTRACT_JUMPS))
        if heard:
            n.pub_u = n.loop_publisher(JointState, PLANT_INPUT, n.qos)
            self.timer.cancel()          # from now on a slower look for planners that join later
            n.create_timer(PEER_PERIOD, self.check, clock=Clock(clock_type=ClockType.STEADY_TIME))
            n.get_logger().info(f"abstract inputs matched: {', '.join(sorted(planners))} on certificate "
                                f"{n.certified.id}; offering {PLANT_INPUT}")
            held, self.held = self.held, []
            for topic, data in held:
                self.receive(topic, data)

    def receive(self, topic: str, data: bytes) -> None:
        """A loop sample: refused while a publisher runs another certificate, held until plant/input is offered."""
        if topic != PLANT_STATE and self.refusing:
            self.node.reject(f"{topic}: sample refused: {self.refusing}")
        elif self.node.pub_u is None:
            self.held.append((topic, data))
        else:
            self.node.on_message(topic, data)
