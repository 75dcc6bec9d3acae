"""rclpy's error type for a failed rcl call.

Limitation: rclpy raises `RCLError` (from its C extension) where a publish fails on a full keep-all history or a
    wait runs on a shut-down context, but exports it only from the private `rclpy.impl` package.
Upstream: rclpy (Jazzy) has no public name for it.
Remove when: rclpy exports it (e.g. from rclpy.exceptions).
Drift test: tests/ros/test_compat.py
"""

from rclpy.impl.implementation_singleton import rclpy_implementation

RCLError: type[Exception] = rclpy_implementation.RCLError
