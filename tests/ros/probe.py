"""A ROS probe for tests (its own context): lifecycle services, parameters, the graph, a topic's messages."""

from __future__ import annotations

import threading
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor


class Probe:
    def __init__(self, domain: int, name: str = "test_probe") -> None:
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.running = True
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self) -> None:
        while self.running and self.context.ok():
            self.executor.spin_once(timeout_sec=0.05)

    def call(self, srv_type, name: str, request, timeout: float = 60.0, resend: float | None = None):
        """The response; with `resend` (idempotent requests only) the request goes out again every `resend`
        seconds: a response sent before the server matched the client's response reader is lost (a DDS
        race seen on a loaded machine: one get_state stayed unanswered for 60 s)."""
        client = self.node.create_client(srv_type, name)
        assert client.wait_for_service(timeout_sec=timeout), f"service {name} not available"
        future, sent = client.call_async(request), time.monotonic()
        end = time.monotonic() + timeout
        while not future.done():
            assert time.monotonic() < end, f"no answer from {name}"
            if resend is not None and time.monotonic() - sent > resend:
                future.cancel()
                future, sent = client.call_async(request), time.monotonic()
            time.sleep(0.01)
        return future.result()

    def state(self, node: str) -> str:
        from lifecycle_msgs.srv import GetState

        return self.call(GetState, f"/{node}/get_state", GetState.Request(), resend=2.0).current_state.label

    def transition(self, node: str, label: str) -> bool:
        from lifecycle_msgs.msg import Transition
        from lifecycle_msgs.srv import ChangeState

        ids = {"configure": Transition.TRANSITION_CONFIGURE, "activate": Transition.TRANSITION_ACTIVATE,
               "deactivate": Transition.TRANSITION_DEACTIVATE, "cleanup": Transition.TRANSITION_CLEANUP}
        req = ChangeState.Request()
        if label == "shutdown":          # one label, three transitions (from each primary state)
            req.transition.label = label
        else:
            req.transition.id = ids[label]
        return self.call(ChangeState, f"/{node}/change_state", req, timeout=300).success

    def parameter(self, node: str, name: str):
        from rcl_interfaces.srv import GetParameters
        from rclpy.parameter import parameter_value_to_python

        values = self.call(GetParameters, f"/{node}/get_parameters", GetParameters.Request(names=[name])).values
        return parameter_value_to_python(values[0]) if values else None

    def parameter_names(self, node: str) -> list[str]:
        from rcl_interfaces.srv import ListParameters

        return list(self.call(ListParameters, f"/{node}/list_parameters", ListParameters.Request()).result.names)

    def collect(self, msg_type, topic: str, qos) -> list:
        got: list = []
        self.node.create_subscription(msg_type, topic, got.append, qos)
        return got

    def close(self) -> None:
        self.running = False
        self.thread.join(timeout=5)
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
