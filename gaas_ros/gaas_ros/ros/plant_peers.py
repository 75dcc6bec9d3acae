"""Who the plant runs with: the readers of plant/state that count before t0, the interface on its certificate,
and, in lockstep, the peers of the run in the graph, so that one that leaves ends the run with an ERROR
naming it (instead of a loop that waits forever)."""

from __future__ import annotations

import time

from rclpy.qos import ReliabilityPolicy

from .dds import lease_text
from .names import NODES, PLANT_INPUT, PLANT_STATE, node_of
from .timeouts import NAMING_GRACE


class PlantPeers:
    def __init__(self, node) -> None:
        self.node = node
        self.known: dict[str, str] = {}          # lockstep, from t0: peer node → the topic it is on
        self.short_since: float | None = None    # since when plant/state has had too few readers
        self.wrong: dict[str, str] | None = None  # the last certificate mismatch said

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
        """(publishers of plant/input on this plant's certificate, those on another: node → its certificate).
        An interface reading plant/state is asked at once, before it offers plant/input (it does so last)."""
        n = self.node
        n.certificates.ask({node_of(i) for i in n.get_subscriptions_info_by_topic(n.pub_state.topic_name)
                            if i.node_name == "interface"})
        ids = n.certificates.of_publishers(PLANT_INPUT)
        return ([p for p, i in ids.items() if i == n.certified.id],
                {p: i for p, i in ids.items() if i and i != n.certified.id})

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
