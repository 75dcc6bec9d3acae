"""Recorder: raw CDR subscriptions written to rosbag2-compatible MCAP (the README, "Recordings").

The bytes are the ones raw subscriptions deliver (not re-serialized: in these wheels
serialize_message pads the buffer). publish_time = the publisher's source timestamp (wall clock), as
rosbag2 writes it. log_time = the receive time (wall clock); in lockstep (`--expect lockstep`) with /clock
recorded, the simulated time at receipt instead, as `ros2 bag record --use-sim-time` writes it: the latest
/clock received (0 before the first, as ROS time before any /clock), so that a recording's timeline is its
simulated run and its messages stay in non-decreasing log_time (MCAP readers rely on it). A message that
arrives before its step's /clock (the plant publishes plant/state first) is logged at the step before. Chunks are flushed every FLUSH_PERIOD, so a crash loses at most that much (`gaas bag recover`
salvages the rest). On SIGINT/SIGTERM the executor is drained of every message already received, then the
file is finalized (summary, statistics, indexes). The drain ends once nothing has arrived for RECORDER_QUIET;
with `--reports NODE,…` (the launcher's) it reads those nodes' run reports (ros/run_report.py): once every one
of them delivered all it published, it ends as soon as it has recorded that much (or, if some never comes,
after DRAIN of silence). It publishes its own run report (what it recorded) as it leaves.

Readiness is seen in the ROS graph: the recorder's subscriptions. With `--last TOPIC` it subscribes to
TOPIC only once every other wanted topic has matched each of its publishers in the graph: the plant
starts when plant/state has all its readers, so with `--last plant/state` nothing is published before
the recorder hears it (realtime is best-effort and volatile: a sample sent before the match is lost).
"""

from __future__ import annotations

import faulthandler
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
from ..ros.dds import use_profile  # noqa: E402
from .recorder_args import parser  # noqa: E402

use_profile()                      # the lockstep participant lease, before rclpy (ros/dds.py)

import rclpy  # noqa: E402
from mcap.well_known import MessageEncoding, Profile, SchemaEncoding  # noqa: E402
from mcap.writer import CompressionType, Writer  # noqa: E402
from rclpy.clock import Clock, ClockType  # noqa: E402
from rclpy.event_handler import SubscriptionEventCallbacks  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from diagnostic_msgs.msg import DiagnosticStatus  # noqa: E402
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402

from ..ros.compat.cdr import CdrError, decode_clock  # noqa: E402
from ..ros.message_types import message_class  # noqa: E402
from ..ros.names import CLOCK  # noqa: E402
from .definitions import full_definition  # noqa: E402
from ..ros.compat.teardown import bounded_shutdown  # noqa: E402
from ..ros.run_report import rss_mb  # noqa: E402
from ..ros.compat.lean import spin_loop  # noqa: E402
from ..ros.qos import offered_qos  # noqa: E402
from ..ros.run_report import REPORT_QOS, ReportPublisher, RunReport, decode, delivered_counts  # noqa: E402
from ..ros.stopping import STOP, install  # noqa: E402
from ..ros.timeouts import DRAIN, RECORDER_QUIET  # noqa: E402
from .reader import METADATA  # noqa: E402

BATCH_PERIOD = 0.005    # s: after a wake that recorded something, let samples gather (taken all at once, one
                        # wake instead of one per sample; the reception time is DDS's, so unchanged)
FLUSH_PERIOD = 0.25     # s: chunks are closed and written at least this often (see bag/recover.py)

DEFAULT_DEPTH = 1000
INFINITE = {"sec": 9223372036, "nsec": 854775807}


def qos_yaml(profiles: list[QoSProfile]) -> str:
    """`offered_qos_profiles` metadata as rosbag2 writes it (a YAML list)."""
    out = []
    for q in profiles:
        out.append(
            f"- history: {int(q.history)}\n  depth: {int(q.depth)}\n  reliability: {int(q.reliability)}\n"
            f"  durability: {int(q.durability)}\n"
            + "".join(f"  {k}:\n    sec: {INFINITE['sec']}\n    nsec: {INFINITE['nsec']}\n"
                      for k in ("deadline", "lifespan"))
            + f"  liveliness: {int(q.liveliness)}\n"
            + f"  liveliness_lease_duration:\n    sec: {INFINITE['sec']}\n    nsec: {INFINITE['nsec']}\n"
            + "  avoid_ros_namespace_conventions: false")
    return "\n".join(out)


class Recorder(Node):
    """Subscribes to the given topics (or every topic it discovers) and writes them to an MCAP file."""

    def __init__(self, output: Path, topics: dict[str, str | None], discover: bool,
                 meta: dict[str, str] | None = None, expect: str = "lockstep", last: str | None = None,
                 reports_from: tuple[str, ...] = ()) -> None:
        super().__init__("recorder")
        self.report = ReportPublisher(self)
        self.reports_from = reports_from
        self.reports: dict[str, RunReport] = {}       # the run reports of `reports_from`, as they come
        for name in reports_from:
            self.create_subscription(DiagnosticStatus, f"{name}/run_report", self.on_report, REPORT_QOS)
        self.last = self.resolve(last) if last else None     # subscribed once every other topic has matched
        self.expect = expect                      # the QoS our nodes offer in this mode (ros/qos.py)
        self.stream = open(output, "wb")
        self.writer = Writer(self.stream, chunk_size=1 << 20, compression=CompressionType.ZSTD)
        self.writer.start(profile=Profile.ROS2, library="gaas_ros recorder")
        if meta:
            self.writer.add_metadata(name=METADATA, data=meta)
        self.schemas: dict[str, int] = {}
        self.channels: dict[str, int] = {}
        self.subs = []
        self.counts: dict[str, int] = {}
        self.written = 0
        self.last_sn: dict[str, int] = {}          # per topic: the writer's sequence number of the last sample
        self.wanted = topics
        self.discover = discover
        self.output = output
        self.closed = False
        self.matched: set[str] = set()
        self.clock_topic = self.resolve(CLOCK)
        recorded = discover or self.clock_topic in {self.resolve(t) for t in topics}
        self.sim_time = expect == "lockstep" and recorded    # log_time from /clock (the module's docstring)
        self.sim_ns = 0                                       # the latest /clock received, ns
        steady = Clock(clock_type=ClockType.STEADY_TIME)   # with use_sim_time, ROS-clock timers wait for /clock
        # every 20 ms while a wanted topic is not subscribed (the plant waits for plant/state's last reader), then
        # no more; discovering every topic: every 100 ms for the whole run
        self.scanner = self.create_timer(0.1 if discover else 0.02, self.scan, clock=steady)
        self.scan()
        self.create_timer(0.02, self.report_matches, clock=steady)
        self.unflushed = 0
        self.create_timer(FLUSH_PERIOD, self.flush, clock=steady)
        self.rss_ready = rss_mb()
        self.get_logger().info(f"ready: recording to {output}")

    def resolve(self, topic: str) -> str:
        return self.resolve_topic_name(topic)

    def on_report(self, msg: DiagnosticStatus) -> None:
        try:
            report = decode(msg)
        except ValueError as exc:
            self.get_logger().warning(str(exc))
            return
        self.reports[report.node] = report

    def expected(self) -> dict[str, int] | None:
        """What the nodes of `--reports` published per topic, once every one of them delivered it all."""
        return delivered_counts(self.reports, self.reports_from) if self.reports_from else None

    def scan(self) -> None:
        graph = dict(self.get_topic_names_and_types())
        names = {self.resolve(t): ty for t, ty in self.wanted.items()}
        if self.discover:
            names.update({t: types[0] for t, types in graph.items() if t not in names})
        for topic, type_name in names.items():
            if topic in self.channels or (topic == self.last and not self.others_matched(names)):
                continue
            type_name = type_name or (graph.get(topic) or [None])[0]
            if type_name is None:
                continue                      # not typed yet: wait until a publisher appears
            self.subscribe(topic, type_name)
        if not self.discover and all(t in self.channels for t in names):
            self.scanner.cancel()             # every wanted topic is subscribed

    def subscribe(self, topic: str, type_name: str) -> None:
        infos = self.get_publishers_info_by_topic(topic)
        offered = [i.qos_profile for i in infos]
        # Request what every publisher offers: transient-local only if all offer it (else volatile).
        durable = all(q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offered)
        reliable = all(q.reliability == ReliabilityPolicy.RELIABLE for q in offered)
        if not offered:                           # what our nodes will offer in this mode
            ref = offered_qos(topic, self.expect)
            durable = ref.durability == DurabilityPolicy.TRANSIENT_LOCAL
            reliable = ref.reliability == ReliabilityPolicy.RELIABLE
        # KEEP_ALL, so nothing that arrived is dropped here. (A keep-last writer still overwrites what the
        # recorder has not acknowledged; the nodes' lockstep writers are keep-all: ros/qos.py.)
        qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=DEFAULT_DEPTH,
                         reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL if durable else DurabilityPolicy.VOLATILE)
        if type_name not in self.schemas:
            self.schemas[type_name] = self.writer.register_schema(
                name=type_name, encoding=SchemaEncoding.ROS2, data=full_definition(type_name).encode())
        channel = self.writer.register_channel(
            topic=topic, message_encoding=MessageEncoding.CDR, schema_id=self.schemas[type_name],
            metadata={"offered_qos_profiles": qos_yaml(offered or [qos])})
        self.channels[topic] = channel
        self.counts[topic] = 0
        self.subs.append(self.create_subscription(
            message_class(type_name), topic, lambda data, info, c=channel, t=topic: self.write(c, t, data, info),
            qos, raw=True, event_callbacks=SubscriptionEventCallbacks(message_lost=lambda e, t=topic: self.lost(t, e))))

    def others_matched(self, names: dict[str, str | None]) -> bool:
        """Every wanted topic but the last one is subscribed and has matched each publisher in the graph."""
        for sub in self.subs:
            if sub.topic_name != self.last:
                n = sub.get_publisher_count()
                if n < 1 or n < self.count_publishers(sub.topic_name):
                    return False
        return len(self.subs) >= len([t for t in names if t != self.last])

    def report_matches(self) -> None:
        """Log each topic once its subscription has a publisher (the launcher waits for these)."""
        for sub in self.subs:
            if sub.topic_name not in self.matched and sub.get_publisher_count() >= 1:
                self.matched.add(sub.topic_name)
                self.get_logger().info(f"matched {sub.topic_name}")

    def flush(self) -> None:
        """Close the chunk in progress and hand it to the OS: a kill -9 then loses at most FLUSH_PERIOD."""
        if self.unflushed and not self.closed:
            self.writer.flush()
            self.unflushed = 0

    def write(self, channel: int, topic: str, data: bytes, info: dict) -> None:
        if self.closed:
            return
        received = int(info.get("received_timestamp") or time.time_ns())
        source = int(info.get("source_timestamp") or received)
        if topic == self.clock_topic and self.sim_time:
            self.advance_clock(data)
        self.writer.add_message(channel_id=channel, log_time=self.sim_ns if self.sim_time else received,
                                data=bytes(data), publish_time=source, sequence=self.counts[topic])
        self.counts[topic] += 1
        self.written += 1
        self.unflushed += 1
        self.check_sequence(topic, int(info.get("publication_sequence_number") or 0))

    def advance_clock(self, data: bytes) -> None:
        """The simulated time from a /clock sample; never back (log_time stays non-decreasing)."""
        try:
            self.sim_ns = max(self.sim_ns, decode_clock(data))
        except CdrError as exc:
            self.get_logger().warning(f"{self.clock_topic}: a sample does not decode ({exc}); log_time keeps "
                                      f"{self.sim_ns} ns")

    def check_sequence(self, topic: str, sn: int) -> None:
        """A writer numbers its samples 1, 2, 3, ... (DDS sequence numbers). With one writer on the topic a
        jump means samples never reached this callback although the writer may count them as delivered
        (the reader's DDS layer acknowledges what it received, not what was taken); WARN at once with the
        range, so a loss is located in time, not only counted at exit."""
        if self.expect != "lockstep" or not 0 < sn < 1 << 62:   # realtime is best-effort; unnumbered
            return
        last = self.last_sn.get(topic, 0)
        self.last_sn[topic] = sn
        if sn != last + 1 and self.count_publishers(topic) == 1:
            what = (f"samples {last + 1}..{sn - 1} of its writer never arrived" if sn > last + 1 else
                    f"sample {sn} arrived again after {last}")
            self.get_logger().warning(f"{topic}: {what} (sample {self.counts[topic]} recorded on this topic)")

    def lost(self, topic: str, event) -> None:
        """The middleware's own sample-lost status (FastDDS raises it for samples it gave up on)."""
        self.get_logger().warning(f"{topic}: the DDS reader reports {event.total_count_change} samples lost "
                                  f"({event.total_count} in all)")

    def close(self) -> None:
        if not self.closed:
            self.closed = True
            self.writer.finish()
            self.stream.close()
            total = sum(self.counts.values())
            print(f"recorded {total} messages on {len(self.counts)} topics to {self.output}", flush=True)
            self.report.publish(RunReport("recorder", 0, dict(self.counts), [], self.rss_ready, rss_mb()))


def drain(node: Recorder, loop) -> None:
    """Take what already arrived: until every expected count is reached (then whatever is still queued), else
    until nothing has arrived for RECORDER_QUIET (DRAIN when counts are expected but some never came)."""
    def reached() -> bool:         # on the topics it records (the nodes' counts include /parameter_events)
        expected = node.expected()
        return expected is not None and all(node.counts[t] >= n for t, n in expected.items() if t in node.counts)

    quiet_since = time.monotonic()
    while not reached() and time.monotonic() - quiet_since < (RECORDER_QUIET if node.expected() is None else DRAIN):
        before = sum(node.counts.values())
        loop.spin_once(timeout_sec=0.02)
        if sum(node.counts.values()) != before:
            quiet_since = time.monotonic()
    while reached():                  # what is queued beyond (another publisher's), without waiting
        before = sum(node.counts.values())
        loop.spin_once(timeout_sec=0.0)
        if sum(node.counts.values()) == before:
            break


def main(argv: list[str] | None = None) -> int:
    faulthandler.enable()      # a crash inside rclpy/DDS prints the Python stack it happened under
    argv = list(sys.argv[1:] if argv is None else argv)
    ros_args = argv[argv.index("--ros-args"):] if "--ros-args" in argv else []
    own = argv[: len(argv) - len(ros_args)]
    install()                  # flags, not KeyboardInterrupt (ros/stopping.py); the entry point did so already
    args = parser().parse_args(own)
    meta = dict(kv.split("=", 1) for kv in args.meta if "=" in kv)
    if args.scenario:
        meta["scenario"] = Path(args.scenario).read_text()
    topics = {}
    for spec in args.topics:
        name, _, type_name = spec.partition(":")
        topics[name] = type_name or None
    rclpy.init(args=["gaas_recorder", *ros_args], signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    node = Recorder(Path(args.output), topics, discover=not topics, meta=meta, expect=args.expect, last=args.last,
                    reports_from=tuple(n for n in args.reports.split(",") if n))
    executor = SingleThreadedExecutor()
    loop = spin_loop(node, executor, args.executor, drain=True)
    try:
        while not STOP.is_set():
            before = node.written
            loop.spin_once(timeout_sec=0.05)
            if node.written != before:
                time.sleep(BATCH_PERIOD)
        drain(node, loop)
    finally:
        if loop is not executor:
            loop.close()
        executor.shutdown()
        node.close()
        with bounded_shutdown("recorder", 0):
            node.destroy_node()
            rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
