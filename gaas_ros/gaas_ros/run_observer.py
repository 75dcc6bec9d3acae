"""The launcher's view of a run through ROS itself: lifecycle states (the nodes' transition events, and
their get_state services for an event that came before we listened), the graph (the recorder's subscriptions), the plant's run phase on /diagnostics (the run's start and end) and
every process's run report (ros/run_report.py).

An rclpy node in its own context, spun by a background thread; the launcher's main thread asks it.
"""

from __future__ import annotations

import sys
import threading
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from lifecycle_msgs.msg import TransitionEvent
from lifecycle_msgs.srv import GetState
from rclpy.executors import SingleThreadedExecutor

from .ros.dds import use_profile
from .ros.qos import diagnostics_qos
from .ros.names import DIAGNOSTICS
from .ros.run_report import ENDED, PHASE, REPORT_QOS, RUNNING, RunReport, decode, report_topic, status_name
from .ros.timeouts import THREAD_JOIN

PLANT_STATUS = status_name("plant_simulator")
ASK_EVERY = 1.0     # s: a node's lifecycle state is asked (get_state) when no transition event said it this long


class RunObserver:
    def __init__(self, mode: str, namespace: str, nodes: tuple[str, ...], reporters: tuple[str, ...]) -> None:
        self.namespace = namespace
        use_profile()                             # this process's participant has the nodes' lease (ros/dds.py)
        self.context = rclpy.Context()
        rclpy.init(context=self.context, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
        self.node = rclpy.create_node("gaas_launch", context=self.context, namespace=namespace or None,
                                      start_parameter_services=False)
        self.started: float | None = None            # monotonic time the plant's phase became running (t0)
        self.ended: str | None = None                # the plant's last phase: complete / aborted
        self.reports: dict[str, RunReport] = {}      # process → its run report
        self.states: dict[str, str] = {}             # node → the goal state of its last transition event
        self.asked: dict[str, float] = {}            # node → when its get_state was last asked
        self.created = time.monotonic()
        self.certificates: dict[str, str] = {}       # node → certificate_id, from their statuses
        # every entity before the spin thread starts: rclpy's executor is not safe against entities added
        # from another thread while it waits (the spin thread can die of it, and readiness would never be seen)
        self.clients = {n: self.node.create_client(GetState, f"{n}/get_state") for n in nodes}
        self.node.create_subscription(DiagnosticArray, DIAGNOSTICS, self.on_diagnostics, diagnostics_qos(100, mode))
        for name in nodes:      # rcl_lifecycle's publisher: reliable, volatile, depth 10
            self.node.create_subscription(TransitionEvent, f"{name}/transition_event",
                                          lambda m, n=name: self.states.__setitem__(n, m.goal_state.label), 10)
        for name in reporters:
            self.node.create_subscription(DiagnosticStatus, report_topic(name, namespace), self.on_report, REPORT_QOS)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.running = True
        self.thread.start()

    def _spin(self) -> None:
        while self.running and self.context.ok():
            try:
                self.executor.spin_once(timeout_sec=0.05)
            except Exception as exc:        # noqa: BLE001  the context went down under us at close, or a fault
                if not (self.running and self.context.ok()):
                    break
                print(f"gaas launch: observer: {type(exc).__name__}: {exc}", file=sys.stderr, flush=True)

    def on_diagnostics(self, msg: DiagnosticArray) -> None:
        for st in msg.status:
            values = {v.key: v.value for v in st.values}
            if "certificate_id" in values:
                self.certificates[st.name.removeprefix("gaas_ros: ")] = values["certificate_id"]
            if st.name != PLANT_STATUS:
                continue
            phase = values.get(PHASE)
            if phase == RUNNING and self.started is None:
                self.started = time.monotonic()
            elif phase in ENDED:
                self.ended = phase

    def on_report(self, msg: DiagnosticStatus) -> None:
        try:
            report = decode(msg)
        except ValueError as exc:
            print(f"gaas launch: observer: {exc}", file=sys.stderr, flush=True)
            return
        self.reports[report.node] = report

    def readiness(self, name: str, recorder_topics: list[str]) -> str | None:
        """"active" once `name` is ready: a loop node by its transition events (get_state where none said it for
        ASK_EVERY), the recorder by its subscriptions to `recorder_topics` in the graph; else its state, if known."""
        if name == "recorder":
            return "active" if self.subscribed("recorder", recorder_topics) else None
        state = self.states.get(name)
        if state != "active" and time.monotonic() - self.asked.get(name, self.created) > ASK_EVERY:
            self.asked[name] = time.monotonic()
            state = self.lifecycle_state(name) or state
        return state

    def lifecycle_state(self, node: str, timeout: float = 1.0) -> str | None:
        """The node's lifecycle state label ('unconfigured', 'active', …), None if its service does not
        answer within `timeout`."""
        client = self.clients[node]
        if not client.service_is_ready():
            return None
        future = client.call_async(GetState.Request())
        end = time.monotonic() + timeout
        while not future.done() and time.monotonic() < end and self.started is None and self.ended is None:
            time.sleep(0.01)              # (once the plant steps or ended, the launcher no longer asks)
        if not future.done() or future.result() is None:
            future.cancel()
            return None
        return future.result().current_state.label

    def subscribed(self, node: str, topics: list[str]) -> bool:
        """Every topic has a subscription of `node` in the graph."""
        for topic in topics:
            full = self.node.resolve_topic_name(topic)
            if not any(i.node_name == node for i in self.node.get_subscriptions_info_by_topic(full)):
                return False
        return True

    def close(self) -> None:
        self.running = False
        self.thread.join(timeout=THREAD_JOIN)
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
