"""`gaas launch`: the planner, interface, plant and recorder as separate processes (like ros2 launch).

Prefixes their output, waits for readiness, ends the run when the plant finishes (or on
SIGINT/SIGTERM) by sending SIGINT, then SIGTERM, then SIGKILL, and prints a summary.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from .core.errors import GaasError
from .core.scenario import load_scenario, write_certified
from .core.verification import verify
from .ros.exit_report import DELIVER_TIMEOUT
from .ros.exit_report import PREFIX as EXIT_PREFIX

NODES = {"abstract_planner": "gaas_ros.ros.planner_node", "interface": "gaas_ros.ros.interface_node",
         "plant_simulator": "gaas_ros.ros.plant_node", "recorder": "gaas_ros.bag.recorder"}
RECORDED = ["abstract/state:sensor_msgs/msg/JointState", "abstract/input:sensor_msgs/msg/JointState",
            "abstract/jumps:sensor_msgs/msg/JointState", "plant/state:sensor_msgs/msg/JointState",
            "plant/input:sensor_msgs/msg/JointState", "interface/simulation_function:std_msgs/msg/Float64",
            "interface/output_error:std_msgs/msg/Float64", "/diagnostics:diagnostic_msgs/msg/DiagnosticArray",
            "/clock:rosgraph_msgs/msg/Clock"]
PUBLISHES = {"abstract_planner": ("abstract/state", "abstract/input", "abstract/jumps", "/diagnostics"),
             "interface": ("plant/input", "interface/simulation_function", "interface/output_error", "/diagnostics"),
             "plant_simulator": ("plant/state", "/clock", "/diagnostics")}
GRACE = (5.0, 3.0)          # seconds after the first signal, then after SIGTERM, before SIGKILL
DELIVER_GRACE = DELIVER_TIMEOUT + GRACE[0]   # after SIGINT: the nodes may wait that long for a slow recorder
STOP_ORDER = (("plant_simulator",), ("abstract_planner", "interface"), ("recorder",))
SETTLE = 0.3                # seconds between stop stages: reliable writers repair what is still in flight
DRAIN = 1.0                 # seconds the recorder keeps listening after the plant finished


def ros_env(extra: dict[str, str] | None = None) -> dict[str, str]:
    env = dict(os.environ)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    env["PYTHONUNBUFFERED"] = "1"
    env.setdefault("RCUTILS_COLORIZED_OUTPUT", "0")
    env.update(extra or {})
    return env


@dataclass
class Proc:
    name: str
    popen: subprocess.Popen
    ready: threading.Event = field(default_factory=threading.Event)
    lines: list[str] = field(default_factory=list)
    exit: dict[str, object] | None = None    # its exit report (ros/exit_report.py): counts, memory
    pump: threading.Thread | None = None      # reads its output until EOF


class Launch:
    def __init__(self, scenario: str, mode: str = "lockstep", duration: float | None = None,
                 step: float | None = None, record: str | None = None, namespace: str | None = None,
                 method: str = "gaas", ready_timeout: float = 60.0, quiet: bool = False,
                 executor: str = "lean", lookahead: int = 1, stale_policy: str = "hold",
                 stale_timeout: float = 0.5, governor: str | None = None, governor_margin: str | None = None,
                 governor_fraction: str | None = None, fail_on_violation: bool = False) -> None:
        self.scenario_path, self.mode, self.duration, self.step = scenario, mode, duration, step
        self.record, self.namespace, self.method = record, namespace, method
        self.ready_timeout, self.quiet, self.executor, self.lookahead = ready_timeout, quiet, executor, lookahead
        self.stale = {"stale_policy": stale_policy, "stale_timeout": float(stale_timeout)}
        self.governor = {k: v for k, v in (("governor", governor), ("governor_margin", governor_margin),
                                           ("governor_fraction", governor_fraction)) if v}
        self.governor_summary: dict[str, object] | None = None
        self.fail_on_violation = fail_on_violation
        self.procs: list[Proc] = []
        self.summary: dict[str, object] | None = None
        self.stopping = False
        self.hurry = False
        self.run_started: float | None = None
        self.lock = threading.Lock()

    # --- processes -------------------------------------------------------------------------
    def _ros_args(self, params: dict[str, object]) -> list[str]:
        args = ["--ros-args"]
        for k, v in params.items():
            args += ["-p", f"{k}:={v}"]
        if self.namespace:
            args += ["-r", f"__ns:=/{self.namespace.strip('/')}"]
        return args

    def start(self, name: str, args: list[str]) -> Proc:
        popen = subprocess.Popen([sys.executable, "-m", NODES[name], *args], stdout=subprocess.PIPE,
                                 stderr=subprocess.STDOUT, text=True, bufsize=1, env=ros_env(),
                                 start_new_session=True)
        proc = Proc(name, popen)
        self.procs.append(proc)
        if not self.quiet:
            print(f"[launch] started {name} (pid {popen.pid})", flush=True)
        proc.pump = threading.Thread(target=self._pump, args=(proc,), daemon=True)
        proc.pump.start()
        return proc

    def _pump(self, proc: Proc) -> None:
        for line in proc.popen.stdout:
            line = line.rstrip("\n")
            proc.lines.append(line)
            if line.startswith("gaas-summary "):
                self.summary = json.loads(line.split(" ", 1)[1])
                continue
            if line.startswith("gaas-governor "):
                self.governor_summary = json.loads(line.split(" ", 1)[1])
                continue
            if line.startswith(EXIT_PREFIX):
                proc.exit = json.loads(line[len(EXIT_PREFIX):])
                continue
            if proc.name == "plant_simulator" and "started:" in line and self.run_started is None:
                self.run_started = time.monotonic()        # t0: every peer matched, stepping begins
            if "ready" in line and not proc.ready.is_set():
                proc.ready.set()
            if not self.quiet:
                with self.lock:
                    print(f"[{proc.name}] {line}", flush=True)

    def wait_ready(self, proc: Proc) -> None:
        end = time.monotonic() + self.ready_timeout
        while not proc.ready.wait(0.05):
            if proc.popen.poll() is not None:
                raise RuntimeError(f"{proc.name} exited with code {proc.popen.returncode} before it was ready")
            if time.monotonic() > end or self.stopping:
                raise RuntimeError(f"{proc.name} not ready within {self.ready_timeout:g} s")

    def _resolved(self, topic: str) -> str:
        if topic.startswith("/") or not self.namespace:
            return topic if topic.startswith("/") else "/" + topic
        return f"/{self.namespace.strip('/')}/{topic}"

    def wait_line(self, proc: Proc, text: str) -> None:
        end = time.monotonic() + self.ready_timeout
        while not any(text in line for line in list(proc.lines)):
            if proc.popen.poll() is not None or time.monotonic() > end or self.stopping:
                raise RuntimeError(f"{proc.name}: no '{text}' within {self.ready_timeout:g} s")
            time.sleep(0.02)

    def stop_all(self) -> None:
        """Signal each process we started (by PID), in stages: the plant first (the loop stops), then the
        planner and the interface once what they sent is delivered, the recorder last, so that it has
        received everything the others published. SIGINT lets the nodes wait for a slow reader (the
        recorder's backlog); once a process died, or on a second Ctrl-C, SIGTERM (a dead reader never
        acknowledges, so they wait only ACK_TIMEOUT). Then SIGTERM, then SIGKILL, if they do not end."""
        deliver = not self.hurry and all(p.popen.poll() in (None, 0) for p in self.procs)
        for stage in STOP_ORDER:
            group = [p for p in self.procs if p.name in stage]
            if any(p.popen.poll() is None for p in group):
                self._stop(group, deliver)
                if stage is not STOP_ORDER[-1]:
                    time.sleep(SETTLE)
        for p in self.procs:
            p.popen.wait()
            if p.pump is not None:
                p.pump.join(timeout=5)            # its last lines (counts, summary) are read

    def _stop(self, procs: list[Proc], deliver: bool) -> None:
        alive = [p for p in procs if p.popen.poll() is None]
        first = (signal.SIGINT, DELIVER_GRACE) if deliver else (signal.SIGTERM, GRACE[0])
        for sig, grace in (first, (signal.SIGTERM, GRACE[1]), (signal.SIGKILL, 0.0)):
            for p in alive:
                try:
                    p.popen.send_signal(sig)
                except ProcessLookupError:
                    pass
            end = time.monotonic() + grace
            while time.monotonic() < end and any(p.popen.poll() is None for p in alive):
                if sig == signal.SIGINT and self.hurry:        # a second Ctrl-C: stop waiting for readers
                    break
                time.sleep(0.02)
            alive = [p for p in alive if p.popen.poll() is None]
            if not alive:
                break

    # --- the run -----------------------------------------------------------------------------
    def certified_scenario(self, directory: str) -> str:
        """Resolve synthesis once and check the certificate; the nodes get a scenario with it in.

        Raises (InputError, InfeasibleError, GaasError for a failed verdict) before any node starts.
        """
        sc = load_scenario(self.scenario_path)
        problem, cert, rmax, _ = sc.resolve()
        v = verify(problem, cert, rbar_max=rmax, input_form=sc.input_form, initial=sc.initial_state())
        if not v.passed:
            raise GaasError(f"{self.scenario_path}: the certificate fails {v.failures()} "
                            f"(`gaas verify {self.scenario_path}` shows every check); no node started")
        self.step_check = (problem, cert, rmax, v.bounds.initial_value)    # for warn_step, before nodes start
        o = self.governor
        self.governor_options = sc.governor.overridden(o.get("governor"), o.get("governor_margin"),
                                                       o.get("governor_fraction"))
        if sc.certificate is not None:
            return str(Path(self.scenario_path).resolve())
        path = Path(directory) / "certified.yaml"
        write_certified(self.scenario_path, problem, cert, path)
        return str(path)

    def run(self) -> int:
        previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}

        def on_signal(signum, frame):  # noqa: ARG001
            self.hurry = self.stopping           # a second signal: do not wait for slow readers
            self.stopping = True

        for s in previous:
            signal.signal(s, on_signal)
        code = 1
        started = time.monotonic()
        try:
            with tempfile.TemporaryDirectory(prefix="gaas-launch-") as tmp:
                scenario = self.certified_scenario(tmp)
                sc = load_scenario(scenario)
                step = self.step or sc.simulation.step
                duration = self.duration or sc.simulation.duration
                self.warn_step(float(step))
                common = {"scenario": scenario, "mode": self.mode, "step": float(step), "duration": float(duration),
                          "use_sim_time": str(self.mode == "lockstep").lower(), "executor": self.executor,
                          **self.governor}
                if self.record:
                    Path(self.record).parent.mkdir(parents=True, exist_ok=True)
                    rec = self.start("recorder", [*RECORDED, "-o", self.record, "--scenario", scenario,
                                                  "--meta", f"method={self.method}", "--meta", f"mode={self.mode}",
                                                  "--meta", f"step={step}", "--executor", self.executor,
                                                  "--expect", self.mode,
                                                  *self._ros_args({"use_sim_time": common["use_sim_time"]})])
                    self.wait_ready(rec)
                interface = self.start("interface", self._ros_args({**common, "method": self.method, **self.stale}))
                self.wait_ready(interface)
                self.wait_ready(self.start("abstract_planner", self._ros_args({**common, "lookahead": self.lookahead})))
                self.wait_line(interface, "abstract inputs matched")
                if self.record:      # the recorder, too, must hear the planner and the interface before t0
                    for topic in PUBLISHES["abstract_planner"] + PUBLISHES["interface"]:
                        self.wait_line(rec, f"matched {self._resolved(topic)}")
                plant = self.start("plant_simulator", self._ros_args(
                    {**common, "use_sim_time": "false",
                     # plant/state feeds the interface, the planner (its steps or its t0) and the recorder
                     "expected_subscribers": 2 + bool(self.record), "stale_timeout": self.stale["stale_timeout"]}))
                launched = time.monotonic()
                code = self.supervise(plant)
                wall = time.monotonic() - (self.run_started or launched)
                if code == 0 and self.record:
                    time.sleep(DRAIN)
        except RuntimeError as exc:
            print(f"gaas launch: {exc}", file=sys.stderr, flush=True)
            code = 1
            wall = time.monotonic() - started
        finally:
            self.stop_all()
            for s, h in previous.items():
                signal.signal(s, h)
        failed = [p for p in self.procs if p.popen.returncode not in (0, -signal.SIGINT)]
        for p in failed:
            print(f"gaas launch: {p.name} exited with code {p.popen.returncode}", file=sys.stderr, flush=True)
        if failed and code == 0:
            code = 1
        if self.stopping and code == 0:
            code = 130
        self.print_summary(wall, duration if "duration" in locals() else None, code)
        if self.fail_on_violation and code == 0 and (why := self.violations()):
            print(f"gaas launch: --fail-on-violation: {why}; exit status 1", file=sys.stderr, flush=True)
            code = 1
        return code

    def violations(self) -> str:
        """What the interface's summary reports against the guarantee (empty: nothing), as `gaas simulate` judges
        it: ε exceeded, a jump failed Cor. 4.3, r̄ > r̄max; no summary at all is one too."""
        s = self.summary
        if not s:
            return "the interface reported no summary"
        out = []
        if s["max_V"] > s["epsilon"] or s["max_output_error"] > s["epsilon"]:
            out.append(f"ε = {s['epsilon']:g} exceeded (max V_g {s['max_V']:.6g}, max ‖y − ŷ‖ "
                       f"{s['max_output_error']:.6g})")
        if s["jumps_failed"]:
            out.append(f"{s['jumps_failed']} jumps failed Cor. 4.3")
        if s["rbar_violations"]:
            out.append(f"r̄ > r̄max at {s['rbar_violations']} steps")
        return "; ".join(out)

    def warn_step(self, step: float) -> None:
        """Warn (stderr, not refuse) when the step is larger than the sampled-data certificate admits."""
        from .core.sampled import step_warning

        text = step_warning(*self.step_check, step, self.governor_options.fraction_to_certify())
        if text:
            print(f"gaas launch: warning: {text}", file=sys.stderr, flush=True)

    def supervise(self, plant: Proc) -> int:
        """Until the plant completes: any process that ends before is named, and the run stops (exit 1)."""
        while True:
            if self.stopping:
                return 130
            for p in self.procs:
                code = p.popen.poll()
                if code is None or (p is plant and code == 0):
                    continue
                how = f"was killed by {signal.Signals(-code).name}" if code < 0 else f"exited with code {code}"
                print(f"gaas launch: {p.name} (pid {p.popen.pid}) {how} during the run; stopping the others",
                      file=sys.stderr, flush=True)
                return 1
            if plant.popen.poll() == 0:
                return 0
            time.sleep(0.02)

    def loss_report(self) -> str:
        """Recorded against published, per topic, for every topic whose publishers all exited cleanly."""
        rec = next((p for p in self.procs if p.name == "recorder"), None)
        if rec is None or rec.exit is None:
            return "no recorder count (the recorder did not finish)"
        recorded: dict[str, int] = rec.exit["counts"]
        published: dict[str, int] = {}
        unknown: set[str] = set()
        unclean: list[str] = []
        for p in self.procs:
            if p is rec:
                continue
            if p.exit is None or p.popen.returncode not in (0, -signal.SIGINT):
                # died, or crashed after its report (a segfault in the DDS teardown was seen once): what it
                # sent last may not have left the process, so its topics cannot be checked
                unknown |= {self._resolved(t) for t in PUBLISHES.get(p.name, ())}
                unclean.append(p.name)
                continue
            for topic, n in p.exit["counts"].items():
                published[topic] = published.get(topic, 0) + n
        late = sorted(f"{t} ({p.name})" for p in self.procs if p.exit for t in p.exit.get("unacknowledged", ()))
        checked = {t: n for t, n in published.items() if t not in unknown and t in recorded}
        lost = {t: n - recorded[t] for t, n in checked.items() if recorded[t] != n}
        head = f"{sum(recorded[t] for t in checked)} / {sum(checked.values())} on {len(checked)} topics"
        out = head + (" (none lost)" if not lost else " (LOST " + ", ".join(f"{n} on {t}" for t, n in lost.items())
                      + ")")
        out += (f"; not checked: {', '.join(sorted(unknown))} ({', '.join(unclean)} did not exit cleanly)"
                if unknown else "")
        return out + (f"; a reader had not acknowledged at exit: {', '.join(late)}" if late else "")

    def print_summary(self, wall: float, duration: float | None, code: int) -> None:
        s = self.summary or {}
        rows = [("method", s.get("method", self.method)), ("mode", self.mode), ("exit status", code)]
        if s:
            rows += [("max ‖y − ŷ‖", f"{s['max_output_error']:.6g} against ε = {s['epsilon']:g} "
                      f"({'within' if s['max_output_error'] <= s['epsilon'] else 'EXCEEDS'} ε)"),
                     ("min margin ε − V_g", f"{s['min_margin']:.6g}" if s.get("min_margin") is not None else "-"),
                     ("jumps checked / passed / failed", f"{s['jumps']} / {s['jumps'] - s['jumps_failed']} / "
                      f"{s['jumps_failed']} (measured failures: {s['jumps_measured_failed']})"),
                     ("undeclared jumps", s.get("undeclared_jumps", 0)),
                     ("r̄ > r̄max at steps", s["rbar_violations"]), ("saturated steps", s["saturated"]),
                     ("rejected messages", s["rejected"]), ("steps", s["steps"]),
                     ("diagnostics published", s["statuses"])]
        g = self.governor_summary
        rows += [("governor", "off" if g is None else
                  f"{g['governor']} ({g['governor_margin']} margin, f = {g['jump_fraction']:.3g}): "
                  f"{g['jumps_limited']} jumps limited, "
                  + (f"{g['rates_limited']} ramps limited, " if g.get("rates_limited") else "") +
                  f"{g['releases']} releases, ‖d‖ withheld at the end {g['withheld_at_end']:.6g}")]
        memory = [f"{p.name} {p.exit['rss_start_mb']:.0f} → {p.exit['rss_end_mb']:.0f}" for p in self.procs
                  if p.exit and p.exit.get("rss_start_mb") is not None]
        if memory:
            rows += [("memory (RSS MiB, ready → end)", ", ".join(memory))]
        rows += [("wall time", f"{wall:.3f} s")]
        if duration and wall > 0:
            rows += [("real-time factor", f"{duration / wall:.3g}")]
        if self.record:
            rows += [("recording", self.record), ("recorded / published", self.loss_report())]
        width = max(len(k) for k, _ in rows)
        print("\n".join(["gaas launch summary:"] + [f"  {k.ljust(width)}  {v}" for k, v in rows]), flush=True)
