"""Workarounds of upstream limits, each in its own module: what it works around (Limitation), the upstream
issue, when it can go (Remove when) and the test that fails if upstream changes under it (Drift test).
Nothing outside this package touches rclpy's private attributes (tests/ros/test_compat.py)."""
