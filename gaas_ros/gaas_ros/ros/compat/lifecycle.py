"""What a lifecycle node needs of rclpy that rclpy keeps private.

Limitation: rclpy's lifecycle change_state service raises inside its callback (and so in the executor) for a
    transition the current state lacks, where rclcpp answers success = false; the only way in is the private
    `_service_change_state`, and the state's label is in the private `_state_machine`. A parameter that the
    descriptor refuses leaves only a generic exception: the value the user gave is in `_parameter_overrides`.
    Cleanup must keep the node's parameter-event publisher, which rclpy holds as `_parameter_event_publisher`,
    and take back the read-only `certificate_id` configure declared: rclpy's undeclare_parameter refuses a
    read-only parameter (ParameterImmutableException), so its private `_descriptors` entry is made writable first.
Upstream: rclpy's lifecycle (rclpy/lifecycle/node.py, Jazzy); no public accessor in Jazzy.
Remove when: rclpy answers an unavailable transition with success = false, exposes the overrides and lets
    a node undeclare its own read-only parameter.
Drift test: tests/ros/test_lifecycle.py
"""

from __future__ import annotations

from rclpy.lifecycle import LifecycleNode
from rclpy.node import Node

from .rcl_error import RCLError


def answer_unavailable_transitions(node: LifecycleNode) -> None:
    """A change_state request for a transition the current state lacks gets success = false (and a WARN)."""
    service = node._service_change_state
    callback = service.callback

    def change_state(request, response):
        try:
            return callback(request, response)
        except RCLError:
            label = node._state_machine.current_state[1]
            node.get_logger().warning(f"transition {request.transition.label or request.transition.id} "
                                      f"is not available from state {label}")
            response.success = False
            return response
    service.callback = change_state


def given_parameter(node: Node, name: str):
    """The value given for parameter `name` on the command line or in a parameters file, or None."""
    given = node._parameter_overrides.get(name)
    return None if given is None else given.value


def parameter_event_publisher(node: Node):
    """The node's own /parameter_events publisher (rclpy's, kept when a cleanup destroys the run's)."""
    return node._parameter_event_publisher


def undeclare_own(node: Node, name: str) -> None:
    """Undeclare `name`, read-only or not (read-only is against outside writers; the node takes back its own)."""
    node._descriptors[name].read_only = False
    node.undeclare_parameter(name)
