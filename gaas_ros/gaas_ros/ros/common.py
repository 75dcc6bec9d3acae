"""What the three nodes share: typed read-only parameters, the scenario, topic names, `main`."""

from __future__ import annotations

import faulthandler
import os
import signal
import sys
import threading
import time
from collections import Counter
from pathlib import Path
from typing import Callable

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")   # DDS stays on loopback

import rclpy  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType  # noqa: E402
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException  # noqa: E402
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor  # noqa: E402
from rclpy.duration import Duration  # noqa: E402
from rclpy.impl.implementation_singleton import rclpy_implementation  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.qos import HistoryPolicy  # noqa: E402

from ..core.errors import GaasError, InputError  # noqa: E402
from ..core.governor import GovernorOptions  # noqa: E402
from ..core.scenario import Scenario, load_scenario  # noqa: E402
from .exit_report import ACK_TIMEOUT, DELIVER_TIMEOUT, bounded_shutdown, exit_line, rss_mb  # noqa: E402
from .lean import EXECUTORS, spin_loop  # noqa: E402
from .messages import ERROR, diagnostics, status  # noqa: E402
from .qos import control_qos  # noqa: E402

MODES = ("lockstep", "realtime")
ABSTRACT_STATE, ABSTRACT_INPUT, ABSTRACT_JUMPS = "abstract/state", "abstract/input", "abstract/jumps"
PLANT_STATE, PLANT_INPUT = "plant/state", "plant/input"
SIM_FUNCTION, OUTPUT_ERROR = "interface/simulation_function", "interface/output_error"
DIAGNOSTICS, CLOCK = "/diagnostics", "/clock"
LINGER = 0.5          # seconds a finished node keeps spinning before it exits
STOP = threading.Event()    # SIGINT or SIGTERM: leave the spin loop
HURRY = threading.Event()   # SIGTERM, or a second signal: do not wait long for readers at exit


class GaasNode(Node):
    """A node of the hierarchical loop; its parameters are fixed for the whole run (read-only)."""

    def __init__(self, name: str) -> None:
        self.published: Counter[str] = Counter()      # per topic; printed at exit (the launcher checks the recording)
        super().__init__(name)
        self.scenario_path = self._param("scenario", "", "scenario YAML file", ParameterType.PARAMETER_STRING)
        self.mode = self._param("mode", "lockstep", "lockstep | realtime", ParameterType.PARAMETER_STRING)
        self.step = self._param("step", 0.0, "control step h [s] (0: the scenario's simulation.step)",
                                ParameterType.PARAMETER_DOUBLE, floating=(0.0, 10.0))
        self.duration = self._param("duration", 0.0, "run length [s] (0: the scenario's simulation.duration)",
                                    ParameterType.PARAMETER_DOUBLE, floating=(0.0, 1e7))
        self.depth = self._param("qos_depth", 100, "history depth of the control-loop topics in realtime "
                                 "(lockstep keeps all: ros/qos.py)",
                                 ParameterType.PARAMETER_INTEGER, integer=(1, 100000))
        self.executor_kind = self._param("executor", "lean", "lean (ros/lean.py) | standard (rclpy's executor)",
                                         ParameterType.PARAMETER_STRING)
        if self.executor_kind not in EXECUTORS:
            raise GaasError(f"parameter executor: expected one of {EXECUTORS}, got {self.executor_kind!r}")
        if self.mode not in MODES:
            raise GaasError(f"parameter mode: expected one of {MODES}, got {self.mode!r}")
        if not self.scenario_path:
            raise GaasError("parameter scenario: a scenario file is required (-p scenario:=FILE.yaml)")
        self.scenario: Scenario = load_scenario(self.scenario_path)
        policy = self._param("governor", "", "off | clip | spread (empty: the scenario's governor)",
                             ParameterType.PARAMETER_STRING, dynamic=True)
        policy = "off" if policy is False else str(policy)      # `governor:=off` arrives as YAML false
        margin = self._param("governor_margin", "", "apriori | measured (empty: the scenario's)",
                             ParameterType.PARAMETER_STRING)
        fraction = self._param("governor_fraction", "", "auto | a number in [0, 1] (empty: the scenario's)",
                               ParameterType.PARAMETER_STRING, dynamic=True)   # `:=0.5` arrives as a double
        fraction = "" if fraction == "" else (repr(fraction) if isinstance(fraction, bool) else str(fraction))
        try:
            self.governor = self.scenario.governor.overridden(policy, margin, fraction, "governor_fraction")
        except InputError as exc:
            raise GaasError(f"parameter {exc}") from None
        if self.mode == "realtime" and self.governor.margin == "measured":
            # The measured margin leaves no slack, and in realtime u follows û a sample late: measured
            # 48 of 192 jumps failed and V_g reached 0.60 > ε on config/step_commands.yaml. Lockstep only.
            self.get_logger().warning("governor margin measured needs lockstep (û applied at its stamp); "
                                      "realtime uses the a-priori margin")
            self.governor = GovernorOptions(self.governor.policy, "apriori", self.governor.jump_fraction)
        self.step = self.step or self.scenario.simulation.step
        self.duration = self.duration or self.scenario.simulation.duration
        self.t0 = self.scenario.initial.t0
        self.steps = int(round(self.duration / self.step))
        self.qos = control_qos(self.depth, self.mode)
        self.rejected = 0
        self.pub_diag = self.create_publisher(DiagnosticArray, DIAGNOSTICS, self.qos)

    def _param(self, name: str, default: object, text: str, kind: int,
               floating: tuple[float, float] | None = None, integer: tuple[int, int] | None = None,
               read_only: bool = True, dynamic: bool = False) -> object:
        desc = ParameterDescriptor(name=name, type=kind, description=text, read_only=read_only, dynamic_typing=dynamic)
        if floating:
            desc.floating_point_range = [FloatingPointRange(from_value=floating[0], to_value=floating[1])]
        if integer:
            desc.integer_range = [IntegerRange(from_value=integer[0], to_value=integer[1], step=1)]
        try:
            return self.declare_parameter(name, default, desc).value
        except (InvalidParameterTypeException, InvalidParameterValueException) as exc:
            reason = exc.args[0] if exc.args else str(exc)
            raise GaasError(f"parameter {name} ({text}): {reason}") from None

    def time_of(self, k: int) -> float:
        """t_k = t0 + k h, computed as the offline simulator does."""
        return self.t0 + k * self.step

    def index_of(self, stamp_ns: int) -> int | None:
        """k with t_k = stamp (to 1 µs), or None."""
        k = int(round((stamp_ns * 1e-9 - self.t0) / self.step))
        return k if abs(self.time_of(k) - stamp_ns * 1e-9) < 1e-6 else None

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

    def reject(self, reason: str, t: float, label: str = "") -> None:
        """A message that cannot be used: logged and an ERROR on /diagnostics naming topic and defect."""
        self.rejected += 1
        self.get_logger().error(f"rejected: {reason}")
        self.pub_diag.publish(diagnostics(t, [status(f"gaas_ros: {self.get_name()}{label}", ERROR,
                                                     f"rejected message: {reason}", {"rejected": self.rejected})]))

    def ready(self) -> None:
        self.rss_ready = rss_mb()
        self.get_logger().info("ready")

    def unacknowledged(self) -> list[str]:
        """Wait until every reliable reader acknowledged what this node published (at most DELIVER_TIMEOUT, or
        ACK_TIMEOUT in a hurry); the topics still unacknowledged then. A writer destroyed with a sample in
        repair loses it: the interface's last V_g and ‖y − ŷ‖ went unrecorded in 1 of 8 kill -9s of the plant
        before this wait, in none of 48 since. A reader that died without leaving (kill -9) never
        acknowledges: its topic is named, after the wait."""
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

    def close(self) -> None:
        print(exit_line(dict(self.published), getattr(self, "rss_ready", None), self.unacknowledged()), flush=True)


def run(factory: Callable[[], Node], argv: list[str] | None = None) -> int:
    """Spin a node until it finishes or is interrupted (ros2/demos talker style). Returns the exit code.

    With GAAS_PROFILE=DIR set, the run is profiled (cProfile) into DIR/<node>.prof (for benchmarks).
    """
    target = os.environ.get("GAAS_PROFILE")
    if target:
        import cProfile

        profiler = cProfile.Profile()
        code = profiler.runcall(_run, factory, argv)
        Path(target).mkdir(parents=True, exist_ok=True)
        profiler.dump_stats(str(Path(target) / f"{factory.__name__}.prof"))
        return code
    return _run(factory, argv)


def _run(factory: Callable[[], Node], argv: list[str] | None) -> int:
    # SIGINT/SIGTERM only set a flag, seen between spins: an exception raised inside a callback (say
    # right after a publish, before its count) would leave the exit report short of what was sent.
    faulthandler.enable()      # a crash inside rclpy/DDS prints the Python stack it happened under

    def on_signal(signum, frame) -> None:  # noqa: ARG001
        if signum == signal.SIGTERM or STOP.is_set():
            HURRY.set()
        STOP.set()

    rclpy.init(args=argv if argv is not None else sys.argv,
               signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    node = None
    code = 0
    # One executor for the whole run: rclpy.spin_once(node) would add and remove the node (and rebuild
    # its wait set) on every call.
    executor = SingleThreadedExecutor()
    loop = None
    try:
        node = factory()
        loop = spin_loop(node, executor, getattr(node, "executor_kind", "lean"))
        while rclpy.ok() and not getattr(node, "finished", False) and not STOP.is_set():
            loop.spin_once(timeout_sec=0.1)
        code = getattr(node, "exit_code", 0)
        end = time.monotonic() + LINGER
        while rclpy.ok() and time.monotonic() < end and not STOP.is_set():   # reliable DDS delivers the last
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
            close = getattr(node, "close", None)
            if close:
                close()
        with bounded_shutdown(node.get_name() if node is not None else "gaas node", code):
            if node is not None:
                node.destroy_node()
            executor.shutdown()
            rclpy.try_shutdown()
    return code
