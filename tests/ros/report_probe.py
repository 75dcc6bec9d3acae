"""Print one process's run report as JSON (one line), then exit: for tests whose nodes run where this test
process cannot listen (another network namespace). `python report_probe.py NODE [TIMEOUT]`; exit 1 without one."""

from __future__ import annotations

import dataclasses
import json
import sys
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticStatus

from gaas_ros.ros.run_report import REPORT_QOS, decode, report_topic


def main(node: str, timeout: float) -> int:
    rclpy.init()
    probe = rclpy.create_node("test_report_probe")
    got: list = []
    probe.create_subscription(DiagnosticStatus, report_topic(node), lambda m: got.append(decode(m)), REPORT_QOS)
    end = time.monotonic() + timeout
    while not got and time.monotonic() < end:
        rclpy.spin_once(probe, timeout_sec=0.1)
    if got:
        print(json.dumps(dataclasses.asdict(got[0])), flush=True)
    probe.destroy_node()
    rclpy.try_shutdown()
    return 0 if got else 1


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1], float(sys.argv[2]) if len(sys.argv) > 2 else 300.0))
