"""The processes of a run: started by PID in their own sessions with the entry point's signal handling
(ros/stopping.py), their output echoed with a prefix, and stopped in stages (SIGINT, SIGTERM, SIGKILL)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field

from .ros.dds import use_profile
from .ros.run_report import RunReport
from .ros.stopping import LAUNCHER, blocked
from .ros.timeouts import DELIVER_GRACE, SETTLE, STOP_GRACE, THREAD_JOIN

STOP_ORDER = (("plant_simulator",), ("abstract_planner", "interface"), ("recorder",))


def ros_env(extra: dict[str, str] | None = None) -> dict[str, str]:
    env = dict(os.environ)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    env["PYTHONUNBUFFERED"] = "1"
    env.setdefault("RCUTILS_COLORIZED_OUTPUT", "0")
    use_profile(env)                       # the lockstep participant lease (ros/dds.py)
    env.update(extra or {})
    return env


@dataclass
class Proc:
    name: str
    popen: subprocess.Popen
    reports: dict[str, RunReport] = field(default_factory=dict)   # the observer's: its run report once it came
    pump: threading.Thread | None = None      # echoes its output until EOF

    @property
    def report(self) -> RunReport | None:
        return self.reports.get(self.name)

    def code(self) -> int | None:
        """Its exit code, None while it runs. SIGALRM after its run report is its watchdog: the DDS teardown
        or the interpreter's exit hung after everything was done (ros/compat/teardown.py), so the code is the
        reported one."""
        rc = self.popen.poll()
        return self.report.exit_code if rc == -signal.SIGALRM and self.report is not None else rc


class ProcessGroup:
    """The processes `gaas launch` started; `reports` is the RunObserver's (each process's run report)."""

    def __init__(self, reports: dict[str, RunReport], quiet: bool = False, to_stderr: bool = False) -> None:
        self.reports, self.quiet, self.to_stderr = reports, quiet, to_stderr
        self.procs: list[Proc] = []
        self.hurry = False              # a second Ctrl-C: stop waiting for readers
        self.lock = threading.Lock()

    def __iter__(self):
        return iter(self.procs)

    def get(self, name: str) -> Proc:
        return next(p for p in self.procs if p.name == name)

    def start(self, name: str, args: list[str]) -> Proc:
        # python -m gaas_ros.entry NODE: the entry point's signal handlers come before any heavy import,
        # and the node starts with SIGINT/SIGTERM blocked until they are installed (ros/stopping.py)
        with blocked():
            popen = subprocess.Popen([sys.executable, "-m", "gaas_ros.entry", name, *args],
                                     stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, bufsize=1,
                                     stdin=subprocess.DEVNULL, env=ros_env({LAUNCHER: str(os.getpid())}),
                                     start_new_session=True)
        proc = Proc(name, popen, self.reports)
        self.procs.append(proc)
        self.say(f"[launch] started {name} (pid {popen.pid})")
        proc.pump = threading.Thread(target=self._pump, args=(proc,), daemon=True)
        proc.pump.start()
        return proc

    def say(self, line: str) -> None:
        """Our and the nodes' output: stdout, or stderr when stdout carries the JSON summary."""
        if not self.quiet:
            with self.lock:
                print(line, file=sys.stderr if self.to_stderr else sys.stdout, flush=True)

    def _pump(self, proc: Proc) -> None:
        for line in proc.popen.stdout:
            self.say(f"[{proc.name}] {line.rstrip()}")

    def stop_all(self, deliver: bool) -> None:
        """Signal each process we started (by PID), in stages: the plant first (the loop stops), then the
        planner and the interface once what they sent is delivered, the recorder last, so that it has
        received everything the others published. SIGINT lets the nodes wait for a slow reader (the
        recorder's backlog); once a process died, or on a second Ctrl-C, SIGTERM (a dead reader never
        acknowledges, so they wait only ACK_TIMEOUT; `deliver` false). Then SIGTERM, then SIGKILL, if they do not end. The
        recorder has the loop nodes' run reports: it finalizes as soon as it has recorded what they published
        (bag/recorder.py)."""
        for stage in STOP_ORDER:
            # a loop node that sent its run report publishes nothing more: it is left to its teardown
            group = [p for p in self.procs if p.name in stage and (p.report is None or p.name == "recorder")]
            if any(p.popen.poll() is None for p in group):
                self._stop(group, deliver)
                if stage is not STOP_ORDER[-1]:
                    time.sleep(SETTLE)
        rest = [p for p in self.procs if p.popen.poll() is None]     # a teardown that does not end
        if rest:
            self._stop(rest, deliver)
        for p in self.procs:
            p.popen.wait()
            if p.pump is not None:
                p.pump.join(timeout=THREAD_JOIN)  # its last lines are echoed

    def _stop(self, procs: list[Proc], deliver: bool) -> None:
        alive = [p for p in procs if p.popen.poll() is None]
        first = (signal.SIGINT, DELIVER_GRACE) if deliver else (signal.SIGTERM, STOP_GRACE[0])
        for sig, grace in (first, (signal.SIGTERM, STOP_GRACE[1]), (signal.SIGKILL, 0.0)):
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
