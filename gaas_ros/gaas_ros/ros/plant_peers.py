"""Who the plant runs with: the readers of plant/state that count before t0, the interface on its certificate,
and, in lockstep, the peers of the run in the graph, so that one that leaves ends the run with an ERROR
naming it (instead of a loop that waits forever)."""

from __future__ import annotations

import time

from rclpy.qos import ReliabilityPolicy

from .dds import lease_text
from .messages import ERROR, WARN, diagnostics, status
from .names import ABSTRACT_INPUT, ABSTRACT_STATE, NODES, PLANT_INPUT, PLANT_STATE, node_of
from .run_report import status_name
from .timeouts import NAMING_GRACE

STATUS = status_name("plant_simulator")


class PlantPeers:
    def __init__(self, node) -> None:
        self.node = node
        self.known: dict[str, str] = {}          # lockstep, from t0: peer node → the topic it is on
        self.short_since: float | None = None    # since when plant/state has had too few readers
        self.wrong: dict[str, str] | None = None  # the last certificate mismatch said
        self.watchdog = None                      # lockstep, from t0: check_progress's timer
        self.wait_said = 0.0                      # lockstep: when the wait for u_k was last reported
        self.said = time.monotonic()              # before t0: when what is missing was last said

    def ready_subscribers(self) -> int:
        """The plant/state readers that count towards `expected` before t0. Lockstep: the reliable ones in
        the graph, and only once this writer has matched every reader the graph shows. A best-effort probe
        (a test's Watch, `ros2 topic echo`) is no peer: counted, it could let the plant start before the
        recorder had matched, and the keep-all writers do not hold for a late reader the samples written
        before it matched."""
        n = self.node
        matched = n.pub_state.get_subscription_count()
        if n.mode != "lockstep":
            return matched
        infos = n.get_subscriptions_info_by_topic(n.pub_state.topic_name)
        if matched < len(infos):
            return 0
        return sum(1 for i in infos if i.qos_profile.reliability == ReliabilityPolicy.RELIABLE)

    def interfaces(self) -> tuple[list[str], dict[str, str]]:
        """(publishers of plant/input on this plant's certificate, those on another: node → its certificate;
        an ERROR names them). An interface reading plant/state is asked at once, before it offers plant/input
        (it does so last)."""
        n = self.node
        n.certificates.ask({node_of(i) for i in n.get_subscriptions_info_by_topic(n.pub_state.topic_name)
                            if i.node_name == "interface"})
        ids = n.certificates.of_publishers(PLANT_INPUT)
        wrong = {p: i for p, i in ids.items() if i and i != n.certified.id}
        if wrong and wrong != self.wrong:          # said once per change: an ERROR naming both ids
            self.wrong = wrong
            text = "; ".join(f"{p} runs certificate {i}, this plant {n.certified.id}" for p, i in wrong.items())
            n.get_logger().error(f"not starting with {PLANT_INPUT} from another certificate: {text}")
            n.pub_diag.publish(diagnostics(n.time_of(0), [status(STATUS, ERROR, f"certificate mismatch: {text}",
                                                                 {"steps": 0})]))
        return [p for p, i in ids.items() if i == n.certified.id], wrong

    def still_waiting(self, subs: int, interfaces: int, planner: bool) -> None:
        """Before t0: what is missing, said every 5 s; past ready_timeout (if set) the run ends (exit 1)."""
        n = self.node
        missing = (f"{subs}/{n.expected} subscribers on {PLANT_STATE}, {interfaces}/1 interface on this "
                   f"certificate publishing {PLANT_INPUT} (it offers it once it hears the planner)"
                   + ("" if planner else f", the planner on {ABSTRACT_STATE} and {ABSTRACT_INPUT} (worst_case)"))
        if n.ready_timeout and time.monotonic() - n.started > n.ready_timeout:
            n.waiting.cancel()
            n.get_logger().error(f"timed out after {n.ready_timeout:g} s waiting for the peers ({missing})")
            n.finish(1)
        elif time.monotonic() - self.said > 5.0:
            self.said = time.monotonic()
            n.get_logger().info(f"waiting for the peers: {missing}")

    def in_graph(self) -> dict[str, str]:
        """The processes of the run on the plant's loop topics (the graph): node → the topic it is on."""
        n, peers = self.node, {}
        for topic, infos in ((PLANT_STATE, n.get_subscriptions_info_by_topic(n.pub_state.topic_name)),
                             (PLANT_INPUT, n.get_publishers_info_by_topic(n.sub_input.topic_name))):
            for i in infos:
                if i.node_name in NODES and i.node_name != n.get_name():
                    peers.setdefault(node_of(i), topic)
        return peers

    def left(self) -> tuple[str, dict[str, str]] | None:
        """Lockstep: (why the run must end, the peers that left) once peers left the graph or plant/state has
        fewer readers than expected (a reader DDS unmatched is named once the graph drops its node, or after
        NAMING_GRACE), else None."""
        n = self.node
        now = self.in_graph()
        self.known.update(now)
        gone = {p: t for p, t in self.known.items() if p not in now}
        subs = n.pub_state.get_subscription_count()
        if not gone and subs >= n.expected:
            self.short_since = None
            return None
        if not gone:       # DDS unmatched a reader before the graph dropped its node: wait to name it
            self.short_since = self.short_since or time.monotonic()
            if time.monotonic() - self.short_since < NAMING_GRACE:
                return None
        who = ("; ".join(f"{p} (on {t})" for p, t in gone.items())
               or f"a reader (the ROS graph still lists {', '.join(sorted(now)) or 'none'})")
        return (f"{who} left the run at t = {n.time_of(n.k):g} ({subs}/{n.expected} readers of {PLANT_STATE} "
                f"matched): it exited, was killed, or was silent for longer than the DDS participant lease "
                f"({lease_text()}); ending the run"), gone

    def check(self) -> None:
        """Lockstep: end the run, ERROR naming them, if peers left the graph or plant/state has fewer readers
        than expected."""
        left = self.left()
        if left is None:
            return
        n, (text, gone) = self.node, left
        n.get_logger().error(text)
        n.pub_diag.publish(diagnostics(n.time_of(n.k), [status(STATUS, ERROR, text, {"steps": n.k,
                                                                                     "left": ", ".join(gone)})]))
        if self.watchdog is not None:
            self.watchdog.cancel()
        n.finish(1)

    def input_came(self) -> None:
        """Lockstep: u_k came; after a wait that was reported, say it came."""
        n = self.node
        if self.wait_said:
            n.get_logger().info(f"{PLANT_INPUT} for t = {n.time_of(n.k):g} came after "
                                f"{time.monotonic() - n.last_step_wall:.1f} s; going on")
            self.wait_said = 0.0

    def check_progress(self) -> None:
        """Lockstep watchdog: a peer that left ends the run; a wait for u_k is reported every step_timeout."""
        n = self.node
        if n.finished:
            return
        self.check()
        waited = time.monotonic() - n.last_step_wall
        if n.finished or waited <= n.step_timeout or time.monotonic() - self.wait_said < n.step_timeout:
            return
        self.wait_said = time.monotonic()
        text = (f"waiting for {PLANT_INPUT} for t = {n.time_of(n.k):g}: none for {waited:.0f} s (the interface "
                f"or the planner stalls); lockstep waits while they are in the graph")
        n.get_logger().warning(text)
        n.pub_diag.publish(diagnostics(n.time_of(n.k), [status(STATUS, WARN, text,
                                                              {"steps": n.k, "waited": round(waited, 1)})]))
