"""The certificate handshake: a node asks each peer for its read-only `certificate_id` parameter before it uses
the peer's samples (one certificate per run: the plant and the interface start only with peers on theirs)."""

from __future__ import annotations

from rcl_interfaces.msg import ParameterType
from rcl_interfaces.srv import GetParameters
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from .names import node_of


class PeerCertificates:
    def __init__(self, node: Node) -> None:
        self.node = node
        self.ids: dict[str, str | None] = {}       # peer → its certificate_id; None: not answered yet; "": none

    def of_publishers(self, topic: str) -> dict[str, str | None]:
        """The certificate_id of every node that publishes `topic` (the graph), asked once through its
        parameter service: None while unanswered, "" when it has none (not a gaas_ros node: a replay, a
        test's injector)."""
        nodes = {node_of(i) for i in self.node.get_publishers_info_by_topic(self.node.resolve_topic_name(topic))}
        self.ask(nodes)
        return {p: self.ids[p] for p in nodes}

    def ask(self, nodes: set[str]) -> None:
        """Ask each node not asked yet for its certificate_id (the answers fill `ids`)."""
        for peer in nodes - set(self.ids):
            self.ids[peer] = None
            self._ask(peer)

    def _ask(self, peer: str) -> None:
        client = self.node.create_client(GetParameters, f"{peer}/get_parameters")

        def answered(future) -> None:
            values = future.result().values if future.result() is not None else []
            ok = values and values[0].type == ParameterType.PARAMETER_STRING
            self.ids[peer] = values[0].string_value if ok else ""

        def ask() -> None:
            if client.service_is_ready():
                timer.cancel()
                client.call_async(GetParameters.Request(names=["certificate_id"])).add_done_callback(answered)

        timer = self.node.create_timer(0.05, ask, clock=Clock(clock_type=ClockType.STEADY_TIME))
