"""What the three nodes share: managed (lifecycle) node, typed read-only parameters, the certificate, `main`.

Lifecycle (rclpy.lifecycle, the standard services: `ros2 lifecycle get /interface`):
  unconfigured --configure--> inactive: load the scenario, resolve its certificate (core/certified.py: one
      synthesis per scenario content, cached) and verify it; a failing certificate leaves the node
      unconfigured with an ERROR naming the failed checks. The certificate's id is then the read-only
      parameter `certificate_id` and is on /diagnostics.
  inactive --activate--> active: the run (subscriptions and timers are created here).
  any --shutdown--> finalized: the node ends.
Parameter `autostart` (default true): configure and activate at once, so that a plain `ros2 run` works
alone; a configure that fails then ends the process with exit code 2. A node whose run completed (its
own step count reached) exits 0 by itself.
"""

from __future__ import annotations

import faulthandler
import os
import sys
import time
from collections import Counter
from pathlib import Path
from typing import Callable

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")   # DDS stays on loopback
from .dds import use_profile  # noqa: E402

use_profile()                      # the lockstep participant lease, before rclpy (ros/dds.py)

import rclpy  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType  # noqa: E402
from rclpy.clock import Clock, ClockType  # noqa: E402
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException  # noqa: E402
from rclpy.executors import ExternalShutdownException  # noqa: E402
from rclpy.duration import Duration  # noqa: E402
from rclpy.impl.implementation_singleton import rclpy_implementation  # noqa: E402
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn  # noqa: E402
from rclpy.qos import HistoryPolicy  # noqa: E402

from ..core.certified import Certified, Stopped, certify  # noqa: E402
from ..core.errors import GaasError, InputError  # noqa: E402
from ..core.scenario import Scenario  # noqa: E402
from ..core.steps import StepGrid  # noqa: E402
from .teardown import bounded_shutdown, rss_mb  # noqa: E402
from .lean import spin_loop  # noqa: E402
from .messages import ERROR, diagnostics, status  # noqa: E402
from .provenance import Guard, GuardedExecutor, gid_text  # noqa: E402
from .names import (ABSTRACT_INPUT, ABSTRACT_JUMPS, ABSTRACT_STATE, CLOCK, DIAGNOSTICS, OUTPUT_ERROR,  # noqa: E402,F401
                    PLANT_INPUT, PLANT_STATE, SIM_FUNCTION, node_of)
from .qos import control_qos  # noqa: E402
from .run_report import ReportPublisher, RunReport  # noqa: E402
from .stopping import HURRY, STOP  # noqa: E402
from .timeouts import ACK_TIMEOUT, DELIVER_TIMEOUT, LINGER  # noqa: E402
from .options import BY_NAME, LOOKAHEAD_MAX, Option, OptionError, governor_names  # noqa: E402

AHEAD_MAX = LOOKAHEAD_MAX    # lockstep: a stamp more steps ahead than the planner's largest lookahead is "from the future"
KINDS = {str: ParameterType.PARAMETER_STRING, float: ParameterType.PARAMETER_DOUBLE,
         int: ParameterType.PARAMETER_INTEGER, bool: ParameterType.PARAMETER_BOOL}
SUCCESS, FAILURE = TransitionCallbackReturn.SUCCESS, TransitionCallbackReturn.FAILURE


def descriptor(o: Option) -> ParameterDescriptor:
    """The read-only ParameterDescriptor of `o`: its type, range, accepted values and description. Typed
    dynamically where users write another type: a double as an integer (`-p duration:=2`), a string option
    that takes numbers as a double (`governor_fraction:=0.5`) and YAML words as a bool (`governor:=off`);
    Option.check takes the value."""
    desc = ParameterDescriptor(name=o.name, type=KINDS[o.kind], description=o.description, read_only=True,
                               additional_constraints=o.allowed(), dynamic_typing=o.kind is float or
                               (o.kind is str and bool(o.choices)))
    if o.bounds and o.kind is float:
        desc.floating_point_range = [FloatingPointRange(from_value=o.bounds[0], to_value=o.bounds[1])]
    elif o.bounds and o.kind is int:
        desc.integer_range = [IntegerRange(from_value=int(o.bounds[0]), to_value=int(o.bounds[1]), step=1)]
    return desc


class GaasNode(LifecycleNode):
    """A node of the hierarchical loop; its parameters are fixed for the whole run (read-only).

    Subclasses declare their own parameters in __init__, extend `configure` (checks first, then
    publishers) and `activate` (subscriptions, timers), and say when their run is complete.
    """

    def __init__(self, name: str) -> None:
        self.published: Counter[str] = Counter()      # per topic; printed at exit (the launcher checks the recording)
        super().__init__(name)
        self.report = ReportPublisher(self)           # ~/run_report, published as the node leaves (close)
        self._guard_change_state()
        self.finished = False                          # the run is over (complete, aborted or shut down)
        self.exit_code = 0
        self.loop_s: float | None = None               # the plant: wall time of its loop, in the run report
        self.configured_error = ""                     # why the last configure failed
        self.activated = False
        self.autostart = self._param("autostart")
        self.scenario_path = self._param("scenario")
        self.mode = self._param("mode")
        self.step = self._param("step")
        self.duration = self._param("duration")
        self.depth = self._param("qos_depth")
        self.executor_kind = self._param("executor")
        self.policy = self._param("governor")
        self.margin = self._param("governor_margin")
        self.fraction = self._param("governor_fraction")
        self.foreign = self._param("foreign_publishers")
        self.source_guards: list[Guard] = []
        self.rejected = 0

    # --- lifecycle ----------------------------------------------------------------------------
    def _guard_change_state(self) -> None:
        """A change_state request for a transition the current state lacks makes rclpy raise inside the
        service callback (and the executor would raise it here): answer success = false instead."""
        service = self._service_change_state
        callback = service.callback

        def change_state(request, response):
            try:
                return callback(request, response)
            except rclpy_implementation.RCLError:
                label = self._state_machine.current_state[1]
                self.get_logger().warning(f"transition {request.transition.label or request.transition.id} "
                                          f"is not available from state {label}")
                response.success = False
                return response
        service.callback = change_state

    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        try:
            self.configure()
        except Stopped as exc:
            self.configured_error = str(exc)
            self.get_logger().info(f"configure abandoned: {exc}")
            return FAILURE
        except GaasError as exc:
            self.configured_error = str(exc)
            self.get_logger().error(f"configure failed: {exc}")
            return FAILURE
        self.configured_error = ""
        return SUCCESS

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        if self.activated:
            self.get_logger().error("a run cannot be resumed once deactivated; shut the node down and start anew")
            return FAILURE
        self.activated = True
        self.rss_ready = rss_mb()
        self.activate()
        return super().on_activate(state)

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.get_logger().error("deactivate refused: a run cannot be paused (the peers step on this node); "
                                "shut it down instead")
        return FAILURE

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        if self.activated:
            self.get_logger().error("cleanup refused after a run began; shut the node down and start anew")
            return FAILURE
        for pub in list(self.publishers):
            if pub is not self._parameter_event_publisher:
                self.destroy_publisher(pub)
        self.undeclare_parameter("certificate_id")
        return SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.get_logger().info(f"shutdown from {state.label}")
        self.finished = True
        return SUCCESS

    def on_error(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.get_logger().error(f"error while {state.label}: back to unconfigured")
        return SUCCESS

    def configure(self) -> None:
        """Scenario, certificate (verified), governor, step grid and the /diagnostics publisher."""
        if not self.scenario_path:
            raise GaasError("parameter scenario: a scenario file is required (-p scenario:=FILE.yaml)")
        self.certified: Certified = certify(self.scenario_path, STOP.is_set, self.get_logger().info)
        v = self.certified.verification
        if not v.passed:
            raise GaasError(f"{self.scenario_path}: the certificate fails {v.failures()} (`gaas verify "
                            f"{self.scenario_path}` shows every check); not configured")
        self.scenario: Scenario = self.certified.scenario
        try:
            names = governor_names(lambda o: f"parameter {o.name}")
            self.governor = self.scenario.governor.overridden(self.policy, self.margin, self.fraction, names)
            self.governor.check_mode(self.mode, names["margin"] if self.margin else "governor.margin")
        except InputError as exc:
            raise GaasError(str(exc)) from None
        self.step = self.step or self.scenario.simulation.step
        self.duration = self.duration or self.scenario.simulation.duration
        self.t0 = self.scenario.initial.t0
        self.steps = int(round(self.duration / self.step))
        self.qos = control_qos(self.depth, self.mode)
        self.declare_parameter("certificate_id", self.certified.id, ParameterDescriptor(
            name="certificate_id", type=ParameterType.PARAMETER_STRING, read_only=True,
            description="hash of the certificate this node runs on (set by configure; core/certified.py)"))
        self.pub_diag = self.create_publisher(DiagnosticArray, DIAGNOSTICS, self.qos)
        self.get_logger().info(f"configured: certificate {self.certified.id} ({self.certified.path}), "
                               f"{self.steps} steps of {self.step:g} s, {self.mode}")

    def activate(self) -> None:
        """Subscriptions and timers of the run."""

    def run_complete(self) -> bool:
        """This node's part of the run is done (it exits by itself)."""
        return False

    def stopped_early(self) -> None:
        """Said when a signal ends the node's run before it completed (it still exits 0: a stop it was asked for)."""
        self.get_logger().warning("stopped by a signal before the run completed")

    def peer_certificates(self, topic: str) -> dict[str, str | None]:
        """The certificate_id of every node that publishes `topic` (the graph), asked once through its
        parameter service: None while unanswered, "" when it has none (not a gaas_ros node: a replay, a
        test's injector). One certificate per run: the plant and the interface start only with peers on
        theirs."""
        nodes = {node_of(i)
                 for i in self.get_publishers_info_by_topic(self.resolve_topic_name(topic))}
        self.ask_certificates(nodes)
        return {p: self.peer_ids[p] for p in nodes}

    def ask_certificates(self, nodes: set[str]) -> None:
        """Ask each node not asked yet for its certificate_id (the answers fill peer_ids)."""
        if not hasattr(self, "peer_ids"):
            self.peer_ids: dict[str, str | None] = {}
        for peer in nodes - set(self.peer_ids):
            self.peer_ids[peer] = None
            self._ask_certificate(peer)

    def _ask_certificate(self, peer: str) -> None:
        from rcl_interfaces.srv import GetParameters

        client = self.create_client(GetParameters, f"{peer}/get_parameters")

        def answered(future) -> None:
            values = future.result().values if future.result() is not None else []
            ok = values and values[0].type == ParameterType.PARAMETER_STRING
            self.peer_ids[peer] = values[0].string_value if ok else ""

        def ask() -> None:
            if client.service_is_ready():
                timer.cancel()
                client.call_async(GetParameters.Request(names=["certificate_id"])).add_done_callback(answered)

        timer = self.create_timer(0.05, ask, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _param(self, name: str) -> object:
        """Declare parameter `name` of ros/options.py (read-only, its range and description) and
        return its value as the Option checks it; a GaasError names the parameter."""
        o = BY_NAME[name]
        try:
            try:
                return o.check(self.declare_parameter(name, o.node_default, descriptor(o)).value)
            except (InvalidParameterTypeException, InvalidParameterValueException) as exc:
                # the descriptor refused the value given (-p): say why as Option.check says it (one wording)
                given = self._parameter_overrides.get(name)
                o.check(given.value if given is not None else o.node_default)
                raise GaasError(f"parameter {name}: {exc.args[0] if exc.args else exc}") from None
        except OptionError as exc:
            raise GaasError(f"parameter {name}: {exc}") from None

    def create_loop_subscription(self, msg_type: type, topic: str, callback: Callable[[bytes], None], publisher: str):
        """A subscription to a control-loop topic whose samples are used only from the node `publisher` of
        this namespace (ros/provenance.py), unless foreign_publishers is accept. The callback gets the
        sample's CDR bytes (messages.decode reads them)."""
        sub = self.create_subscription(msg_type, topic, callback, self.qos, raw=True)
        if self.foreign == "refuse":
            expected = f"{self.get_namespace().rstrip('/')}/{publisher}"
            sub.gaas_guard = Guard(sub, expected, self._report_foreign, self._drop, self._publisher_nodes)
            self.source_guards.append(sub.gaas_guard)
            if len(self.source_guards) == 1:     # what waits for the graph to name a publisher
                self.create_timer(0.05, lambda: [g.tick() for g in self.source_guards],
                                  clock=Clock(clock_type=ClockType.STEADY_TIME))
        return sub

    def _publisher_nodes(self, topic: str) -> dict[bytes, str]:
        """The publishers of `topic` the graph names (DDS knows an endpoint before its node's name arrives)."""
        return {bytes(i.endpoint_gid): node_of(i)
                for i in self.get_publishers_info_by_topic(topic) if i.node_name != "_NODE_NAME_UNKNOWN_"}

    def _drop(self) -> None:
        """A sample of a publisher that is not the expected node: counted as rejected, never used."""
        self.rejected += 1

    def _report_foreign(self, topic: str, node: str, gid: bytes) -> None:
        """A publisher that is not the expected node: reported once (ERROR, log and /diagnostics)."""
        who = f"node {node}" if node else "a publisher the ROS graph does not name"
        text = (f"{topic}: foreign publisher {who} (GID {gid_text(gid)}): its samples are refused; only the "
                "node that should publish them drives the loop")
        self.get_logger().error(text)
        self.pub_diag.publish(diagnostics(self.time_of(0), [status(f"gaas_ros: {self.get_name()}", ERROR, text, {
            "rejected": self.rejected, "foreign_node": node, "foreign_gid": gid_text(gid)})]))

    @property
    def grid(self) -> StepGrid:
        """The run's steps t_k = t0 + k h, as the offline simulator computes them (core/steps.py)."""
        return StepGrid(self.t0, self.step, self.steps)

    def time_of(self, k: int) -> float:
        return self.grid.time_of(k)

    def index_of(self, stamp_ns: int) -> int | None:
        """k with t_k = stamp (to 1 µs), or None."""
        return self.grid.index_of_stamp(stamp_ns)

    def create_publisher(self, *args, **kwargs):
        """rclpy's publisher, counting what it publishes, and waiting while a keep-all history is full."""
        pub = super().create_publisher(*args, **kwargs)
        send, topic, count = pub.publish, pub.topic_name, self.published
        keeps_all = pub.qos_profile.history == HistoryPolicy.KEEP_ALL

        def publish(msg) -> None:
            try:
                send(msg)
            except rclpy_implementation.RCLError:
                if not keeps_all:
                    raise
                if not self._send_when_acknowledged(send, topic, msg):
                    return                                  # stopping: not sent, so not counted
            count[topic] += 1
        pub.publish = publish
        return pub

    def _send_when_acknowledged(self, send: Callable[[object], None], topic: str, msg: object) -> bool:
        """Lockstep, keep-all (ros/qos.py): a reliable reader has not acknowledged a full history (FastDDS
        blocks 100 ms per attempt, then fails). Retry until it has; False if told to stop first."""
        blocked = time.monotonic()
        self.get_logger().warning(f"{topic}: a reliable reader (the recorder?) has not acknowledged a full "
                                  "history; waiting for it (lockstep loses nothing)")
        while True:
            if STOP.is_set() or not rclpy.ok():
                self.get_logger().error(f"{topic}: history still full at shutdown; message not sent")
                return False
            time.sleep(0.01)
            try:
                send(msg)
                break
            except rclpy_implementation.RCLError:
                pass
        self.get_logger().info(f"{topic}: the reader caught up after {time.monotonic() - blocked:.1f} s")
        return True

    def next_index(self, topic: str, stamp_ns: int, last: int) -> tuple[int | None, str]:
        """(k, "") when the stamp may follow step `last` on a topic one sender steps along (lockstep:
        exactly the next step; realtime: any newer one), else (None, the defect)."""
        k, t = self.index_of(stamp_ns), stamp_ns * 1e-9
        if k is None:
            return None, f"{topic}: stamp t = {t:.9g} s is not on the step grid t0 + k·h"
        if k <= last:
            return None, (f"{topic}: stamp t = {t:.9g} s is not after the last step taken (t = "
                          f"{self.time_of(last):.9g} s): duplicate or out of order")
        if self.mode == "lockstep" and k != last + 1:
            return None, (f"{topic}: stamp t = {t:.9g} s is from the future: the next step is "
                          f"t = {self.time_of(last + 1):.9g} s")
        return k, ""

    def buffered_index(self, topic: str, stamp_ns: int, done: int, held: dict[int, dict[str, object]]
                       ) -> tuple[int | None, str]:
        """Lockstep, a sample held until its step comes: (k, "") for a stamp on the grid, not before step
        `done`, not already in `held`, at most AHEAD_MAX steps ahead (the planner's lookahead); else (None,
        the defect)."""
        k, t = self.index_of(stamp_ns), stamp_ns * 1e-9
        if k is None:
            return None, f"{topic}: stamp t = {t:.9g} s is not on the step grid t0 + k·h (h = {self.step:g} s)"
        if k < done or topic in held.get(k, {}):
            return None, f"{topic}: stamp t = {t:.9g} s repeats a sample already received (duplicate or out of order)"
        if k > done + AHEAD_MAX:
            return None, (f"{topic}: stamp t = {t:.9g} s is from the future: more than {AHEAD_MAX} steps after the "
                          f"step awaited (t = {self.time_of(done):.9g} s)")
        return k, ""

    def reject(self, reason: str, t: float, label: str = "") -> None:
        """A message that cannot be used: logged and an ERROR on /diagnostics naming topic and defect."""
        self.rejected += 1
        self.get_logger().error(f"rejected: {reason}")
        self.pub_diag.publish(diagnostics(t, [status(f"gaas_ros: {self.get_name()}{label}", ERROR,
                                                     f"rejected message: {reason}", {"rejected": self.rejected})]))

    def unacknowledged(self) -> list[str]:
        """Wait until every reliable reader acknowledged what this node published (at most DELIVER_TIMEOUT, or
        ACK_TIMEOUT in a hurry); the topics still unacknowledged then. A writer destroyed with a sample in
        repair loses it (the last messages of a run would go unrecorded). A reader that died without
        leaving (kill -9) never acknowledges: its topic is named, after the wait."""
        start, late, said = time.monotonic(), [], False
        for pub in self.publishers:
            while True:
                left = start + (ACK_TIMEOUT if HURRY.is_set() else DELIVER_TIMEOUT) - time.monotonic()
                try:
                    if pub.wait_for_all_acked(Duration(nanoseconds=int(min(max(left, 0.0), 0.25) * 1e9))):
                        break
                except rclpy_implementation.RCLError:    # the context is shut down: nothing more can be delivered
                    left = 0.0
                if left <= 0.0:
                    late.append(pub.topic_name)
                    break
                if not said and time.monotonic() - start > 1.0:
                    said = True
                    self.get_logger().info(f"waiting for readers to acknowledge {pub.topic_name} "
                                           "(SIGTERM or a second Ctrl-C: stop waiting)")
        return late

    def report_sections(self) -> dict[str, dict[str, object]]:
        """What the node adds to its run report (the interface: its relation summary; the planner: its governor)."""
        return {}

    def close(self, code: int) -> None:
        """The run report (ros/run_report.py), once every reader acknowledged what the node published."""
        unacked = self.unacknowledged() if self.activated else []
        self.report.publish(RunReport(self.get_name(), code, dict(self.published), unacked,
                                      getattr(self, "rss_ready", None), rss_mb(), self.loop_s,
                                      **self.report_sections()))
        for guard in self.source_guards:
            guard.close()


def run(factory: Callable[[], GaasNode], argv: list[str] | None = None) -> int:
    """Spin a node until its run completes or it is stopped (ros2/demos talker style). Returns the exit code.

    With GAAS_PROFILE=DIR set, the run is profiled (cProfile) into DIR/<node>.prof (for benchmarks); with
    GAAS_PROFILE_CPU=1 too, by the main thread's CPU time instead of wall time (a wait for the CPU on a busy
    machine then counts for nothing).
    """
    target = os.environ.get("GAAS_PROFILE")
    if target:
        import cProfile

        profiler = cProfile.Profile(time.thread_time) if os.environ.get("GAAS_PROFILE_CPU") else cProfile.Profile()
        code = profiler.runcall(_run, factory, argv)
        Path(target).mkdir(parents=True, exist_ok=True)
        profiler.dump_stats(str(Path(target) / f"{factory.__name__}.prof"))
        return code
    return _run(factory, argv)


def _run(factory: Callable[[], GaasNode], argv: list[str] | None) -> int:
    # SIGINT/SIGTERM only set a flag (ros/stopping.py, installed by the entry point; again here for callers
    # that come in another way), seen between spins: an exception raised inside a callback (say right
    # after a publish, before its count) would leave the run report short of what was sent.
    from .stopping import install

    install()
    faulthandler.enable()      # a crash inside rclpy/DDS prints the Python stack it happened under
    rclpy.init(args=argv if argv is not None else sys.argv,
               signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    node = None
    code = 0
    # One executor for the whole run: rclpy.spin_once(node) would add and remove the node (and rebuild
    # its wait set) on every call.
    executor = GuardedExecutor()
    loop = None
    try:
        node = factory()
        if node.autostart and not STOP.is_set():
            if node.trigger_configure() != SUCCESS:
                if not STOP.is_set():
                    print(f"error: {node.configured_error}", file=sys.stderr, flush=True)
                    code = 2
                node.finished = True
            elif not STOP.is_set():
                node.trigger_activate()
        loop = spin_loop(node, executor, node.executor_kind)
        while rclpy.ok() and not node.finished and not node.run_complete() and not STOP.is_set():
            loop.spin_once(timeout_sec=0.1)
        if STOP.is_set() and node.activated and not (node.finished or node.run_complete()):
            node.stopped_early()
        code = code or node.exit_code
        # Realtime (best-effort: nothing to acknowledge) spins LINGER on, so that the last samples leave;
        # lockstep's reliable writers are waited on instead, until every reader acknowledged (close()).
        end = time.monotonic() + (LINGER if getattr(node, "mode", "") == "realtime" else 0.0)
        while rclpy.ok() and time.monotonic() < end and not STOP.is_set():
            executor.spin_once(timeout_sec=0.05)
    except ExternalShutdownException:
        pass
    except GaasError as exc:
        print(f"error: {exc}", file=sys.stderr, flush=True)
        code = 2
    finally:
        if loop is not None and loop is not executor:
            loop.close()
        if node is not None:
            node.close(code)
        with bounded_shutdown(node.get_name() if node is not None else "gaas node", code):
            if node is not None:
                node.destroy_node()
            executor.shutdown()
            rclpy.try_shutdown()
    return code
