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

NODES = {"abstract_planner": "gaas_ros.ros.planner_node", "interface": "gaas_ros.ros.interface_node",
         "plant_simulator": "gaas_ros.ros.plant_node", "recorder": "gaas_ros.bag.recorder"}
RECORDED = ["abstract/state:sensor_msgs/msg/JointState", "abstract/input:sensor_msgs/msg/JointState",
            "abstract/jumps:sensor_msgs/msg/JointState", "plant/state:sensor_msgs/msg/JointState",
            "plant/input:sensor_msgs/msg/JointState", "interface/simulation_function:std_msgs/msg/Float64",
            "interface/output_error:std_msgs/msg/Float64", "/diagnostics:diagnostic_msgs/msg/DiagnosticArray",
            "/clock:rosgraph_msgs/msg/Clock"]
GRACE = (5.0, 3.0)          # seconds after SIGINT, then after SIGTERM, before SIGKILL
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


class Launch:
    def __init__(self, scenario: str, mode: str = "lockstep", duration: float | None = None,
                 step: float | None = None, record: str | None = None, namespace: str | None = None,
                 method: str = "gaas", ready_timeout: float = 60.0, quiet: bool = False,
                 executor: str = "lean", lookahead: int = 1) -> None:
        self.scenario_path, self.mode, self.duration, self.step = scenario, mode, duration, step
        self.record, self.namespace, self.method = record, namespace, method
        self.ready_timeout, self.quiet, self.executor, self.lookahead = ready_timeout, quiet, executor, lookahead
        self.procs: list[Proc] = []
        self.summary: dict[str, object] | None = None
        self.stopping = False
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
        threading.Thread(target=self._pump, args=(proc,), daemon=True).start()
        return proc

    def _pump(self, proc: Proc) -> None:
        for line in proc.popen.stdout:
            line = line.rstrip("\n")
            proc.lines.append(line)
            if line.startswith("gaas-summary "):
                self.summary = json.loads(line.split(" ", 1)[1])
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
        """SIGINT, then SIGTERM, then SIGKILL, to each process we started (by PID)."""
        alive = [p for p in self.procs if p.popen.poll() is None]
        for sig, grace in ((signal.SIGINT, GRACE[0]), (signal.SIGTERM, GRACE[1]), (signal.SIGKILL, 0.0)):
            for p in alive:
                try:
                    p.popen.send_signal(sig)
                except ProcessLookupError:
                    pass
            end = time.monotonic() + grace
            while time.monotonic() < end and any(p.popen.poll() is None for p in alive):
                time.sleep(0.02)
            alive = [p for p in alive if p.popen.poll() is None]
            if not alive:
                break
        for p in self.procs:
            p.popen.wait()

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
        if sc.certificate is not None:
            return str(Path(self.scenario_path).resolve())
        path = Path(directory) / "certified.yaml"
        write_certified(self.scenario_path, problem, cert, path)
        return str(path)

    def run(self) -> int:
        previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}

        def on_signal(signum, frame):  # noqa: ARG001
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
                common = {"scenario": scenario, "mode": self.mode, "step": float(step), "duration": float(duration),
                          "use_sim_time": str(self.mode == "lockstep").lower(), "executor": self.executor}
                if self.record:
                    Path(self.record).parent.mkdir(parents=True, exist_ok=True)
                    rec = self.start("recorder", [*RECORDED, "-o", self.record, "--scenario", scenario,
                                                  "--meta", f"method={self.method}", "--meta", f"mode={self.mode}",
                                                  "--meta", f"step={step}", "--executor", self.executor,
                                                  *self._ros_args({"use_sim_time": common["use_sim_time"]})])
                    self.wait_ready(rec)
                interface = self.start("interface", self._ros_args({**common, "method": self.method}))
                self.wait_ready(interface)
                self.wait_ready(self.start("abstract_planner", self._ros_args({**common, "lookahead": self.lookahead})))
                self.wait_line(interface, "abstract inputs matched")
                if self.record:      # the recorder, too, must hear the planner and the interface before t0
                    for topic in ("abstract/state", "abstract/input", "abstract/jumps", "plant/input",
                                  "interface/simulation_function", "interface/output_error", "/diagnostics"):
                        self.wait_line(rec, f"matched {self._resolved(topic)}")
                plant = self.start("plant_simulator", self._ros_args(
                    {**common, "use_sim_time": "false",
                     # plant/state feeds the interface, the recorder and, in lockstep, the planner
                     "expected_subscribers": 1 + (self.mode == "lockstep") + bool(self.record)}))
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
        return code

    def supervise(self, plant: Proc) -> int:
        while True:
            if self.stopping:
                return 130
            if plant.popen.poll() is not None:
                return 0 if plant.popen.returncode == 0 else 1
            for p in self.procs:
                if p is not plant and p.popen.poll() is not None:
                    print(f"gaas launch: {p.name} stopped early (code {p.popen.returncode})", file=sys.stderr)
                    return 1
            time.sleep(0.02)

    def print_summary(self, wall: float, duration: float | None, code: int) -> None:
        s = self.summary or {}
        rows = [("method", s.get("method", self.method)), ("mode", self.mode), ("exit status", code)]
        if s:
            rows += [("max ‖y − ŷ‖", f"{s['max_output_error']:.6g} against ε = {s['epsilon']:g} "
                      f"({'within' if s['max_output_error'] <= s['epsilon'] else 'EXCEEDS'} ε)"),
                     ("min margin ε − V_g", f"{s['min_margin']:.6g}" if s.get("min_margin") is not None else "-"),
                     ("jumps checked / passed / failed", f"{s['jumps']} / {s['jumps'] - s['jumps_failed']} / "
                      f"{s['jumps_failed']} (measured failures: {s['jumps_measured_failed']})"),
                     ("r̄ > r̄max at steps", s["rbar_violations"]), ("saturated steps", s["saturated"]),
                     ("rejected messages", s["rejected"]), ("steps", s["steps"]),
                     ("diagnostics published", s["statuses"])]
        rows += [("wall time", f"{wall:.3f} s")]
        if duration and wall > 0:
            rows += [("real-time factor", f"{duration / wall:.3g}")]
        if self.record:
            rows += [("recording", self.record)]
        width = max(len(k) for k, _ in rows)
        print("\n".join(["gaas launch summary:"] + [f"  {k.ljust(width)}  {v}" for k, v in rows]), flush=True)
