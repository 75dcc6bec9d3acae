"""The recorder's command line (bag/recorder.py), without rclpy: `recorder --help` prints it before
anything starts (entry.py)."""

from __future__ import annotations

import argparse

from ..ros.options import BY_NAME, MODES


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="gaas bag record", description="record topics to a rosbag2-compatible MCAP "
                                "(ROS arguments after --ros-args)")
    p.add_argument("topics", nargs="*", help="topics (optionally TOPIC:pkg/msg/Type); default: every topic")
    p.add_argument("-o", "--output", required=True, help="output .mcap file")
    p.add_argument("--scenario", help="scenario file to embed (gaas bag plot reads C, Ĉ, ε, b from it)")
    p.add_argument("--meta", action="append", default=[], metavar="KEY=VALUE", help="extra metadata")
    executor = BY_NAME["executor"]
    p.add_argument(executor.flag, choices=executor.choices, default=executor.default, help=executor.help())
    p.add_argument("--expect", choices=MODES, default=MODES[0],
                   help="QoS to request on a topic before its publisher is known: what the nodes offer in this mode")
    p.add_argument("--last", metavar="TOPIC", help="subscribe to TOPIC only once every other topic has matched "
                   "its publishers (plant/state: the plant starts only once the recorder hears everything)")
    p.add_argument("--reports", default="", metavar="NODE,…", help="read these nodes' run reports (~/run_report): "
                   "at the stop, finalize as soon as what they published is recorded")
    return p
