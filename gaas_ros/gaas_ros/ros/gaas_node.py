"""The base of the three nodes: a managed (lifecycle) node with typed read-only parameters and the certificate.

Lifecycle (rclpy.lifecycle, the standard services: `ros2 lifecycle get /interface`):
  unconfigured --configure--> inactive: load the scenario, resolve its certificate (core/certified.py: one
      synthesis per scenario content, cached) and verify it; a failing certificate leaves the node
      unconfigured with an ERROR naming the failed checks. The certificate's id is then the read-only
      parameter `certificate_id` and is on /diagnostics.
  inactive --cleanup--> unconfigured: the publishers and certificate_id are removed; configure may follow again.
  inactive --activate--> active: the run (subscriptions and timers are created here).
  active --deactivate--> inactive: the run ends (its subscriptions, timers and clients are destroyed; the
      peers wait for it). It is not resumed: activate is refused until cleanup and configure start a new run
      (a lifecycle manager cycles all three nodes, the plant first).
  any --shutdown--> finalized: the node ends.
Parameter `autostart` (default true): configure and activate at once, so that a plain `ros2 run` works
alone; a configure that fails then ends the process with exit code 2. A node whose run completed (its
own step count reached) exits 0 by itself (ros/node_main.py runs it).
"""

from __future__ import annotations

import traceback
from collections import Counter
from typing import Callable

from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import ParameterDescriptor, ParameterType
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from rclpy.qos import QoSProfile

from ..core.certified import Certified, Stopped, certify
from ..core.errors import GaasError, InputError
from ..core.scenario import Scenario
from ..core.steps import StepGrid
from .compat.lifecycle import answer_unavailable_transitions, undeclare_own
from .loop_publisher import LoopPublisher, unacknowledged
from .messages import ERROR, diagnostics, status
from .names import DIAGNOSTICS
from .options import governor_names
from .parameters import declare
from .peer_certificates import PeerCertificates
from .provenance import SourceGuards
from .qos import control_qos, diagnostics_qos
from .run_report import ReportPublisher, RunReport, rss_mb, status_name
from .stopping import HURRY, STOP, Flag

SUCCESS, FAILURE = TransitionCallbackReturn.SUCCESS, TransitionCallbackReturn.FAILURE


class GaasNode(LifecycleNode):
    """A node of the hierarchical loop; its parameters are fixed for the whole run (read-only).

    Subclasses declare their own parameters in __init__, extend `configure` (checks first, then
    publishers) and `activate` (subscriptions, timers), and say when their run is complete.
    """

    def __init__(self, name: str, stop: Flag = STOP, hurry: Flag = HURRY) -> None:
        self.published: Counter[str] = Counter()      # per topic, in the run report (the launcher checks the recording)
        super().__init__(name)
        self.stop, self.hurry = stop, hurry            # asked to stop; asked again (do not wait for slow readers)
        self.report = ReportPublisher(self)           # ~/run_report, published as the node leaves (close)
        self.certificates = PeerCertificates(self)    # the peers' certificate_ids, asked once each
        answer_unavailable_transitions(self)
        self.finished = False                          # the run is over (complete, aborted or shut down)
        self.exit_code = 0
        self.loop_s: float | None = None               # the plant: wall time of its loop, in the run report
        self.configured_error = ""                     # why the last configure failed
        self.activated = False                         # activated at least once (close() reports the runs)
        self.before_configure: set[object] = set(self.publishers)   # the publishers before configure
        self.before_run: set[object] | None = None     # active: the entities that existed before activate
        self.run_ended = False                         # deactivated: configure must come before activate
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
        self.source_guards = SourceGuards(self, self._drop)
        self.rejected = 0

    # --- lifecycle ----------------------------------------------------------------------------
    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.before_configure = set(self.publishers)
        try:
            self.configure()
        except Stopped as exc:
            self.configured_error = str(exc)
            self.get_logger().info(f"configure abandoned: {exc}")
            self._unconfigure()
            return FAILURE
        except GaasError as exc:
            self.configured_error = str(exc)
            self.get_logger().error(f"configure failed: {exc}")
            self._unconfigure()
            return FAILURE
        except Exception as exc:      # a bug: rclpy would swallow it (its transition callbacks log nothing)
            self.configured_error = f"{type(exc).__name__}: {exc} (a bug in gaas_ros; its traceback is in the log)"
            self.get_logger().error(f"configure failed:\n{traceback.format_exc()}")
            self._unconfigure()
            return FAILURE
        self.configured_error, self.run_ended = "", False
        return SUCCESS

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        if self.run_ended:
            self.get_logger().error("activate refused: this node's run ended at deactivate (a run is not "
                                    "paused and resumed); cleanup and configure start a new one")
            return FAILURE
        self.activated = True
        self.rss_ready = rss_mb()
        self.before_run = self._entities()
        try:
            self.activate()
        except Exception:             # a bug: said, and the node ends (exit 1) instead of idling inactive
            self.get_logger().error(f"activate failed:\n{traceback.format_exc()}")
            self.exit_code, self.finished = 1, True
            return FAILURE
        return super().on_activate(state)

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.get_logger().warning("deactivated: this run ends here (its peers wait for it); cleanup and "
                                  "configure start a new one")
        self._end_run()
        return super().on_deactivate(state)

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._unconfigure()
        return SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.get_logger().info(f"shutdown from {state.label}")
        self.finished = True
        return SUCCESS

    def on_error(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.get_logger().error(f"error while {state.label}: back to unconfigured")
        self._end_run()
        self._unconfigure()
        return SUCCESS

    def _entities(self) -> set[object]:
        return {*self.subscriptions, *self.timers, *self.clients}

    def _end_run(self) -> None:
        """Undo activate: the subscriptions, timers and clients the run created (the publishers stay until
        cleanup), its source guards and the peers' certificate answers. The run cannot be activated again
        (run_ended); a configure starts a new one."""
        if self.before_run is None:
            return
        self.source_guards.close()
        self.source_guards = SourceGuards(self, self._drop)
        self.certificates = PeerCertificates(self)
        subs, timers = set(self.subscriptions), set(self.timers)
        for entity in self._entities() - self.before_run:
            destroy = (self.destroy_subscription if entity in subs else
                       self.destroy_timer if entity in timers else self.destroy_client)
            destroy(entity)
        self.before_run, self.run_ended = None, True

    def _unconfigure(self) -> None:
        """Undo configure: the publishers it and the run created, and the certificate_id parameter (a later
        configure declares them anew)."""
        for pub in set(self.publishers) - self.before_configure:
            self.destroy_publisher(pub)
        if self.has_parameter("certificate_id"):
            undeclare_own(self, "certificate_id")

    def configure(self) -> None:
        """Scenario, certificate (verified), governor, step grid and the /diagnostics publisher."""
        if not self.scenario_path:
            raise GaasError("parameter scenario: a scenario file is required (-p scenario:=FILE.yaml)")
        self.certified: Certified = certify(self.scenario_path, self.stop.is_set, self.get_logger().info)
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
        self.grid = StepGrid(self.t0, self.step, self.steps)   # t_k = t0 + k h, as offline (core/steps.py)
        self.qos = control_qos(self.depth, self.mode)
        self.declare_parameter("certificate_id", self.certified.id, ParameterDescriptor(
            name="certificate_id", type=ParameterType.PARAMETER_STRING, read_only=True,
            description="hash of the certificate this node runs on (set by configure; core/certified.py)"))
        self.pub_diag = self.loop_publisher(DiagnosticArray, DIAGNOSTICS, diagnostics_qos(self.depth, self.mode))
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

    def _param(self, name: str) -> object:
        return declare(self, name)

    def create_loop_subscription(self, msg_type: type, topic: str, callback: Callable[[bytes], None], publisher: str):
        """A loop topic's subscription (CDR bytes to `callback`), used only from the node `publisher` unless
        foreign_publishers is accept (ros/provenance.py)."""
        return self.source_guards.subscribe(msg_type, topic, callback, self.qos, publisher, self.foreign == "refuse")

    def _drop(self) -> None:
        """A sample of a publisher that is not the expected node: counted as rejected, never used."""
        self.rejected += 1

    def time_of(self, k: int) -> float:
        return self.grid.time_of(k)

    def reject(self, reason: str, t: float, label: str = "") -> None:
        """A message that cannot be used: logged and an ERROR on /diagnostics naming topic and defect."""
        self.rejected += 1
        self.get_logger().error(f"rejected: {reason}")
        self.pub_diag.publish(diagnostics(t, [status(status_name(self.get_name()) + label, ERROR,
                                                     f"rejected message: {reason}", {"rejected": self.rejected})]))

    def loop_publisher(self, msg_type: type, topic: str, qos: QoSProfile) -> LoopPublisher:
        """A publisher whose messages count in the run report (ros/loop_publisher.py)."""
        return LoopPublisher(self, msg_type, topic, qos, self.published, self.stop.is_set)

    def report_sections(self) -> dict[str, dict[str, object]]:
        """What the node adds to its run report (the interface: its relation summary; the planner: its governor)."""
        return {}

    def close(self, code: int) -> None:
        """The run report (ros/run_report.py), once every reader acknowledged what the node published."""
        unacked = unacknowledged(self, self.hurry.is_set) if self.activated else []
        self.report.publish(RunReport(self.get_name(), code, dict(self.published), unacked,
                                      getattr(self, "rss_ready", None), rss_mb(), self.loop_s,
                                      **self.report_sections()))
        self.source_guards.close()
