"""launch_testing-style helpers without the launch package: real processes, unique domains, SIGINT."""

from __future__ import annotations

import fcntl
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

from gaas_ros.ros.dds import use_profile

use_profile()       # the probes of this process (Watch) get the nodes' participant lease too

DOMAINS = range(1, 101)       # valid ROS_DOMAIN_IDs with the default ports
HELD = 4                      # domains a test process holds at once (the newest; a stopped test frees its own)
_held: list[tuple[int, int]] = []   # (domain, fd of its lock file), oldest first


def unique_domain() -> int:
    """A ROS_DOMAIN_ID that no concurrent test process holds: each ID is claimed by an exclusive flock on
    /tmp/gaas_ros-domain-ID.lock, kept until this process claims HELD newer ones or exits."""
    start = os.getpid() % len(DOMAINS)
    for i in range(len(DOMAINS)):
        domain = DOMAINS[(start + i) % len(DOMAINS)]
        if any(d == domain for d, _ in _held):
            continue
        fd = os.open(f"/tmp/gaas_ros-domain-{domain}.lock", os.O_CREAT | os.O_RDWR, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            continue
        _held.append((domain, fd))
        if len(_held) > HELD:
            os.close(_held.pop(0)[1])        # closing the descriptor releases its lock
        return domain
    raise RuntimeError("every ROS_DOMAIN_ID 1..100 is held by another test process")


def ros_env(domain: int) -> dict[str, str]:
    """The environment of a process this test process starts in its own way (`python -m …`, the launcher)."""
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(domain)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = env.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    env["PYTHONUNBUFFERED"] = "1"
    return use_profile(env)            # the nodes' FastDDS profile (ros/dds.py)


def shell_env(domain: int) -> dict[str, str]:
    """What a user's shell gives `ros2 run`: the environment this test process was started with (its initial
    block, /proc/self/environ: without what this process set in os.environ since, such as use_profile()'s
    FastDDS profile above), with the run's ROS_DOMAIN_ID and ROS_AUTOMATIC_DISCOVERY_RANGE (LOCALHOST unless
    set). No FastDDS profile: the nodes load the package's when none is chosen (gaas_ros/entry.py,
    dds.use_profile). No PYTHONUNBUFFERED: every line the nodes print for a reader is flushed (print(...,
    flush=True)) and their logs go through rcutils to stderr, unbuffered, so none waits in a pipe's buffer."""
    raw = Path("/proc/self/environ").read_bytes()
    env = dict(os.fsdecode(item).split("=", 1) for item in raw.split(b"\0") if b"=" in item)
    env["ROS_DOMAIN_ID"] = str(domain)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    return env


class Process:
    """A child process whose merged output is collected line by line (`args` after the Python interpreter,
    or the whole command line with `command`), in the environment `base` (default: ros_env) updated by `env`."""

    def __init__(self, args: list[str], domain: int, cwd: Path | None = None, command: list[str] | None = None,
                 env: dict[str, str] | None = None, process_group: int | None = None,
                 base: dict[str, str] | None = None) -> None:
        group = {"start_new_session": True} if process_group is None else {"process_group": process_group}
        self.popen = subprocess.Popen(command or [sys.executable, *args], stdout=subprocess.PIPE,
                                      stderr=subprocess.STDOUT, text=True, bufsize=1,
                                      env={**(ros_env(domain) if base is None else base), **(env or {})},
                                      cwd=cwd, **group)
        self.lines: list[str] = []
        self._thread = threading.Thread(target=self._pump, daemon=True)
        self._thread.start()

    def _pump(self) -> None:
        for line in self.popen.stdout:
            self.lines.append(line.rstrip("\n"))

    @property
    def output(self) -> str:
        return "\n".join(self.lines)

    def wait_for(self, text: str, timeout: float) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if any(text in line for line in self.lines):
                return True
            if self.popen.poll() is not None:
                self._thread.join(timeout=30)           # its last lines, however slowly they are read
                return any(text in line for line in self.lines)
            time.sleep(0.05)
        return False

    def wait(self, timeout: float) -> int:
        code = self.popen.wait(timeout=timeout)
        self._thread.join(timeout=5)
        return code

    def interrupt(self, timeout: float) -> int | None:
        """SIGINT only (by PID), as launch sends it on Shutdown; the exit code, or None if the process still
        runs `timeout` s later (a hang guard: the caller stops it)."""
        if self.popen.poll() is None:
            self.popen.send_signal(signal.SIGINT)
        try:
            return self.wait(timeout)
        except subprocess.TimeoutExpired:
            return None

    def stop(self, timeout: float = 10.0) -> int:
        """SIGINT, then SIGTERM, then SIGKILL (by PID, only this process)."""
        for sig, grace in ((signal.SIGINT, timeout), (signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0)):
            if self.popen.poll() is not None:
                break
            self.popen.send_signal(sig)
            try:
                self.popen.wait(timeout=grace)
            except subprocess.TimeoutExpired:
                continue
        return self.wait(5.0)


def ros2_run(node: str, params: dict[str, object], domain: int, env: dict[str, str] | None = None,
             process_group: int | None = None, args: list[str] | None = None) -> Process:
    """A node started as `ros2 run gaas_ros NODE --ros-args -p k:=v …` starts it: its console script, beside
    the interpreter (.venv/bin), with --ros-args only (the recorder: `args` before them), in a user's shell
    environment (shell_env; `env` on top)."""
    command = [str(Path(sys.executable).parent / node), *(args or []), "--ros-args"]
    for k, v in params.items():
        command += ["-p", f"{k}:={v}"]
    return Process([], domain, command=command, env=env, process_group=process_group, base=shell_env(domain))


def pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:  # a zombie is gone for our purposes
        return Path(f"/proc/{pid}/stat").read_text().split()[2] != "Z"
    except OSError:
        return False


def gaas(args: list[str], domain: int, timeout: float = 600.0) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "gaas_ros.cli", *args], capture_output=True, text=True,
                          env=ros_env(domain), timeout=timeout)


class Watch:
    """A probe node on a run's domain, spun in a background thread: the newest plant/state stamp (a
    best-effort reader, so it never holds a lockstep writer back), every /diagnostics status, every process's
    run report (ros/run_report.py; start the Watch before the processes end: a report lives as long as its
    writer), and the graph. Tests wait on these events instead of sleeping for a wall-clock time that load
    can stretch."""

    def __init__(self, domain: int, plant_state: str = "/plant/state", namespace: str = "") -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
        from gaas_ros.ros.names import NODES
        from gaas_ros.ros.run_report import REPORT_QOS, report_topic
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import JointState

        self.t = -1.0                                    # newest plant/state stamp seen, s
        self.statuses: list = []                          # every DiagnosticStatus seen
        self.reports: dict = {}                           # process → its RunReport
        self._ctx = rclpy.Context()
        rclpy.init(context=self._ctx, domain_id=domain)
        self.node = rclpy.create_node("test_watch", context=self._ctx)
        def best_effort(depth: int) -> QoSProfile:    # compatible with every writer; for waiting only
            return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=ReliabilityPolicy.BEST_EFFORT,
                              durability=DurabilityPolicy.VOLATILE)

        self.node.create_subscription(JointState, plant_state, self._on_state, best_effort(10))
        self.diagnostics = self.node.create_subscription(DiagnosticArray, "/diagnostics",
                                                         lambda m: self.statuses.extend(m.status), best_effort(1000))
        for name in NODES:
            self.node.create_subscription(DiagnosticStatus, report_topic(name, namespace), self._on_report, REPORT_QOS)
        self._executor = SingleThreadedExecutor(context=self._ctx)
        self._executor.add_node(self.node)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        from rclpy.executors import ExternalShutdownException

        from gaas_ros.ros.compat.rcl_error import RCLError

        try:
            self._executor.spin()
        except ExternalShutdownException:
            pass
        except RCLError:                # close() shut the context down while the executor built its wait set
            if self._ctx.ok():
                raise

    def _on_state(self, msg) -> None:
        self.t = max(self.t, msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9)

    def _on_report(self, msg) -> None:
        from gaas_ros.ros.run_report import decode

        report = decode(msg)
        self.reports[report.node] = report

    def report(self, name: str, timeout: float = 60.0):
        """`name`'s run report (gaas_ros.ros.run_report.RunReport), once it came; None after `timeout` s."""
        return self.reports[name] if self.until(lambda: name in self.reports, timeout) else None

    def until(self, condition, timeout: float, poll: float = 0.05) -> bool:
        """True once condition() holds; False after `timeout` s (a hang guard, not a timing claim)."""
        end = time.monotonic() + timeout
        while not condition():
            if time.monotonic() > end:
                return False
            time.sleep(poll)
        return True

    def wait_sim_time(self, t: float, timeout: float) -> bool:
        """True once the plant has published its state at simulated time t or later."""
        return self.until(lambda: self.t >= t - 1e-9, timeout)

    def node_names(self) -> set[str]:
        return {name for name, _ in self.node.get_node_names_and_namespaces()}

    def close(self) -> None:
        import rclpy

        self._executor.shutdown(timeout_sec=5)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self._ctx)
        self._thread.join(timeout=5)

    def __enter__(self) -> "Watch":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
