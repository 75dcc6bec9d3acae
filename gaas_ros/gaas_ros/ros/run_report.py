"""The run's contract between processes, in the ROS graph: the plant's run phase and each process's run report.

* **Run phase.** The plant's statuses on /diagnostics (`STATUS_NAME`) carry the key `PHASE`: `RUNNING` from
  its first step, then `COMPLETE` or `ABORTED`. Whoever watches a run (the launcher's RunObserver, a test, a
  user's tool) reads that key, never a status's wording.
* **Run report.** Before it leaves, every node and the recorder publish one `diagnostic_msgs/DiagnosticStatus`
  on `~/run_report` (`/interface/run_report`, …; reliable, transient-local, depth 1: `REPORT_QOS`). Its
  values are the keys below, each a JSON value (so `ros2 topic echo /interface/run_report` shows them as
  written, and `decode` reads them back exactly). Level OK for exit code 0, ERROR otherwise.

  | key | value |
  |---|---|
  | `exit_code` | the code the process exits with |
  | `rss_ready_mb`, `rss_end_mb` | resident memory [MiB] when it was ready and when it left (ready: null if never) |
  | `unacknowledged` | the topics some reliable reader had not acknowledged when it left |
  | `loop_s` | the plant: wall time of its loop, first step to last |
  | `count:TOPIC` | messages it published on TOPIC (the recorder: recorded) |
  | `relation:KEY` | the interface: its summary of the relation (max ‖y − ŷ‖, jumps, r̄, mismatch, …) |
  | `governor:KEY` | the planner: its jump governor's report |
  | `latency:KEY` | the plant, realtime: loop latency `p50_ms`, `p99_ms`, `max_ms`, deadline `misses` of `steps` |

The launcher builds its summary, loss check and `--json` from these reports; the recorder takes the loop
nodes' reports for the counts it must have recorded before it finalizes.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass, field

from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from .compat.rcl_error import RCLError
from .stopping import LAUNCHER
from .timeouts import REPORT_WAIT

REPORT_TOPIC = "~/run_report"
REPORT_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.TRANSIENT_LOCAL)

PHASE = "phase"                                   # key of the plant's statuses on /diagnostics
RUNNING, COMPLETE, ABORTED = "running", "complete", "aborted"
ENDED = (COMPLETE, ABORTED)

EXIT_CODE, RSS_READY, RSS_END, UNACKNOWLEDGED, LOOP_S = "exit_code", "rss_ready_mb", "rss_end_mb", "unacknowledged", \
    "loop_s"
SCALARS = (EXIT_CODE, RSS_READY, RSS_END, UNACKNOWLEDGED, LOOP_S)
SECTIONS = ("count", "relation", "governor", "latency")      # `section:KEY` keys


def status_name(node: str) -> str:
    """The name of a node's statuses on /diagnostics and of its run report ("gaas_ros: interface")."""
    return f"gaas_ros: {node}"


def node_of_status(name: str) -> str:
    return name.removeprefix("gaas_ros: ")


@dataclass(frozen=True)
class RunReport:
    node: str
    exit_code: int
    counts: dict[str, int] = field(default_factory=dict)
    unacknowledged: list[str] = field(default_factory=list)
    rss_ready_mb: float | None = None
    rss_end_mb: float | None = None
    loop_s: float | None = None
    relation: dict[str, object] | None = None
    governor: dict[str, object] | None = None
    latency: dict[str, object] | None = None

    @property
    def delivered(self) -> bool:
        """It exited 0 and every reader acknowledged what it published: its counts are what its readers have."""
        return self.exit_code == 0 and not self.unacknowledged


def encode(report: RunReport) -> DiagnosticStatus:
    values = {EXIT_CODE: report.exit_code, RSS_READY: report.rss_ready_mb, RSS_END: report.rss_end_mb,
              UNACKNOWLEDGED: list(report.unacknowledged)}
    if report.loop_s is not None:
        values[LOOP_S] = report.loop_s
    for section, content in (("count", report.counts), ("relation", report.relation), ("governor", report.governor),
                             ("latency", report.latency)):
        for key, value in (content or {}).items():
            values[f"{section}:{key}"] = value
    level = DiagnosticStatus.OK if report.exit_code == 0 else DiagnosticStatus.ERROR
    return DiagnosticStatus(level=level, name=status_name(report.node), hardware_id="gaas_ros",
                            message=f"run report: exit code {report.exit_code}",
                            values=[KeyValue(key=k, value=json.dumps(v, ensure_ascii=False)) for k, v in values.items()])


def decode(msg: DiagnosticStatus) -> RunReport:
    """The report a status carries; ValueError naming the key for an undeclared key or a value that is not JSON."""
    scalars: dict[str, object] = {}
    sections: dict[str, dict[str, object]] = {}
    for kv in msg.values:
        try:
            value = json.loads(kv.value)
        except ValueError:
            raise ValueError(f"run report of {msg.name}: {kv.key} is not JSON: {kv.value!r}") from None
        section, sep, key = kv.key.partition(":")
        if sep and section in SECTIONS:
            sections.setdefault(section, {})[key] = value
        elif kv.key in SCALARS:
            scalars[kv.key] = value
        else:
            raise ValueError(f"run report of {msg.name}: undeclared key {kv.key!r}")
    if EXIT_CODE not in scalars:
        raise ValueError(f"run report of {msg.name}: no {EXIT_CODE}")
    return RunReport(node=node_of_status(msg.name), exit_code=int(scalars[EXIT_CODE]),
                     counts={t: int(n) for t, n in sections.get("count", {}).items()},
                     unacknowledged=list(scalars.get(UNACKNOWLEDGED) or []), rss_ready_mb=scalars.get(RSS_READY),
                     rss_end_mb=scalars.get(RSS_END), loop_s=scalars.get(LOOP_S),
                     relation=sections.get("relation"), governor=sections.get("governor"),
                     latency=sections.get("latency"))


def latency_text(latency: dict[str, object] | None) -> str:
    if latency is None:
        return "latency: no input matched a published state"
    return (f"latency p50 {latency['p50_ms']:.3f} ms, p99 {latency['p99_ms']:.3f} ms, max {latency['max_ms']:.3f} ms; "
            f"deadline misses {latency['misses']} of {latency['steps']}")


def rss_mb() -> float:
    """Resident memory of this process [MiB] (Linux /proc)."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def report_topic(node: str, namespace: str = "") -> str:
    """The absolute name of `node`'s run report in `namespace`."""
    ns = namespace.strip("/")
    return f"/{ns}/{node}/run_report" if ns else f"/{node}/run_report"


def delivered_counts(reports: dict[str, RunReport], nodes: tuple[str, ...]) -> dict[str, int] | None:
    """What `nodes` published per topic, when every one of them reported and delivered it all; else None."""
    if any(n not in reports or not reports[n].delivered for n in nodes):
        return None
    out: dict[str, int] = {}
    for n in nodes:
        for topic, count in reports[n].counts.items():
            out[topic] = out.get(topic, 0) + count
    return out


class ReportPublisher:
    """A node's `~/run_report` writer (rclpy's own publisher: not counted among what the node published)."""

    def __init__(self, node: Node) -> None:
        self.node = node
        self.pub = Node.create_publisher(node, DiagnosticStatus, REPORT_TOPIC, REPORT_QOS)

    def publish(self, report: RunReport) -> None:
        """Publish it, then wait (at most REPORT_WAIT) until its readers acknowledged it; a process `gaas launch`
        started first waits (within the same bound) for the launcher's reader to match."""
        end = time.monotonic() + REPORT_WAIT
        try:
            while os.environ.get(LAUNCHER) and self.pub.get_subscription_count() == 0 and time.monotonic() < end:
                time.sleep(0.01)
            self.pub.publish(encode(report))
            self.pub.wait_for_all_acked(Duration(nanoseconds=int(max(end - time.monotonic(), 0.0) * 1e9)))
        except RCLError:       # the context is down (rclpy shut down under us): nothing to send
            return
        self.node.get_logger().info(f"run report: exit code {report.exit_code}, published "
                                    f"{sum(report.counts.values())} messages on {len(report.counts)} topics")
