"""CPU burners beside the tests (`pytest --cpu-load N`): the suite must pass on a loaded machine.

Each burner is a child process at nice 0 spinning in pure Python. None can outlive the run: the kernel
kills it when pytest dies (PR_SET_PDEATHSIG), it stops itself when its parent changes or its wall-clock
limit passes, RLIMIT_CPU caps its CPU seconds at the same limit, and the session stops each by PID.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field

BURN = r"""
import ctypes, os, resource, signal, sys, time
limit, parent = float(sys.argv[1]), os.getppid()
try:
    ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)   # PR_SET_PDEATHSIG: die with pytest
except (OSError, AttributeError):
    pass
resource.setrlimit(resource.RLIMIT_CPU, (int(limit) + 1, int(limit) + 2))
end, x = time.monotonic() + limit, 0
while time.monotonic() < end and os.getppid() == parent:
    for _ in range(20000):
        x += 1
"""


def _nice_zero() -> None:
    """The burners run at nice 0, like the tests, whatever niceness pytest was started with."""
    try:
        os.setpriority(os.PRIO_PROCESS, 0, 0)
    except PermissionError:
        pass


def cpu_seconds(pid: int) -> float:
    """User + system CPU time of a live process (or of an unreaped zombie), from /proc."""
    fields = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


@dataclass
class CpuLoad:
    """`count` burners, each bounded by `limit` seconds of wall-clock (and CPU) time."""
    count: int
    limit: float
    procs: list[subprocess.Popen] = field(default_factory=list)
    started: float = 0.0

    def start(self) -> None:
        self.started = time.monotonic()
        for _ in range(self.count):
            self.procs.append(subprocess.Popen([sys.executable, "-c", BURN, str(self.limit)], preexec_fn=_nice_zero,
                                               stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL))

    def stop(self) -> tuple[str, str]:
        """Stop every burner (by PID: SIGTERM, then SIGKILL). (what they did, "") or (…, the failure if
        one had ended before the run did: then not every test ran under load)."""
        wall = time.monotonic() - self.started
        ended_early = [p.pid for p in self.procs if p.poll() is not None]
        burnt = []
        for p in self.procs:
            try:
                burnt.append(cpu_seconds(p.pid))
            except (OSError, IndexError):
                burnt.append(float("nan"))
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        for p in self.procs:
            try:
                p.wait(timeout=5)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(timeout=5)
        self.procs = []
        report = (f"cpu load: {self.count} burner(s) beside the tests for {wall:.0f} s; CPU seconds each: "
                  + ", ".join("ended" if b != b else f"{b:.0f}" for b in burnt))
        if ended_early:
            return report, (f"burner(s) {ended_early} ended before the run did (limit {self.limit:g} s is too "
                            "short, or a burner was killed): not every test ran under load")
        return report, ""
