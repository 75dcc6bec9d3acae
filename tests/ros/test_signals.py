"""Issue 11 (5): SIGINT/SIGTERM, once or repeatedly, at any moment of a node's life (start-up, run,
teardown after the exit report) never ends a node or the recorder by the signal; each exits by itself.

The nodes are started as `ros2 run` starts them (console scripts, --ros-args only), in one process group
(as a terminal's Ctrl-C or launch reaches them). What Python code cannot cover is the interpreter's own
start-up before the entry point installs the handlers: the random start-up schedules begin once the
handler is installed (SigCgt in /proc), except for processes started the way `gaas launch` starts them
(signals blocked until the handler is installed), which get signals from their first instant.
"""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from gaas_ros.ros.stopping import blocked

from paths import CONFIG
from rosproc import Process, Watch, ros2_run, unique_domain

LOOP = ("plant_simulator", "interface", "abstract_planner")
SCHEDULE = (0.005, 0.05, 0.3, 0.8, 1.5, 2.5, 4.0)      # s after the group's SIGINT: each process again
PARAMS = {"scenario": CONFIG / "case_study_1.yaml", "duration": 100000.0}
RECORDED = ["plant/state:sensor_msgs/msg/JointState", "plant/input:sensor_msgs/msg/JointState",
            "/diagnostics:diagnostic_msgs/msg/DiagnosticArray"]


def start_group(domain: int, tmp_path: Path) -> dict[str, Process]:
    """Recorder and the three nodes in one new process group (the recorder leads it)."""
    procs = {"recorder": ros2_run("recorder", {}, domain, process_group=0,
                                  args=[*RECORDED, "-o", str(tmp_path / "run.mcap")])}
    pgid = procs["recorder"].popen.pid
    for name in LOOP:
        procs[name] = ros2_run(name, PARAMS, domain, process_group=pgid)
    return procs


def handler_installed(pid: int) -> bool:
    """Our SIGTERM handler is installed (Python installs none of its own for SIGTERM)."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return True                                   # gone: nothing left to wait for
    caught = int(next(line for line in status.splitlines() if line.startswith("SigCgt")).split()[1], 16)
    return bool(caught & (1 << (signal.SIGTERM - 1)))


def send(proc, sig) -> None:
    if proc.popen.poll() is None:
        try:
            os.kill(proc.popen.pid, sig)                 # a process we started, by PID
        except ProcessLookupError:
            pass


def finish(procs) -> dict[str, int]:
    codes = {}
    for name, p in procs.items():
        try:
            codes[name] = p.wait(120)                   # hang guard only: they exit by themselves
        except subprocess.TimeoutExpired:
            codes[name] = p.stop()
            raise AssertionError(f"{name} did not exit by itself:\n{p.output}")
    return codes


def assert_no_death_by_signal(codes, procs) -> None:
    dead = {n: c for n, c in codes.items() if c < 0}
    assert not dead, {n: procs[n].output[-3000:] for n in dead}


def test_sigint_the_group_then_each_node_again_through_the_teardown(tmp_path):
    domain = unique_domain()
    watch = Watch(domain)
    procs = start_group(domain, tmp_path)
    try:
        assert procs["plant_simulator"].wait_for("started:", 120), procs["plant_simulator"].output
        time.sleep(0.5)
        os.killpg(procs["recorder"].popen.pid, signal.SIGINT)
        t0 = time.monotonic()
        for at in SCHEDULE:
            time.sleep(max(0.0, t0 + at - time.monotonic()))
            for p in procs.values():
                send(p, signal.SIGINT)
        codes = finish(procs)
        reports = {name: watch.report(name, 30) for name in LOOP}
    finally:
        watch.close()
        for p in procs.values():
            if p.popen.poll() is None:
                p.stop()
    assert_no_death_by_signal(codes, procs)
    assert codes == {n: 0 for n in procs}, {n: p.output[-2000:] for n, p in procs.items()}
    for name in LOOP:
        assert reports[name] is not None and reports[name].exit_code == 0   # each sent its run report before leaving
    # the stop is said, not passed off as a completed run: in the log, and on /diagnostics in the recording
    assert "run stopped by a signal at step" in procs["plant_simulator"].output
    from gaas_ros.bag.reader import records

    statuses = [st.message for m in records(tmp_path / "run.mcap", ["/diagnostics"]) for st in m.message().status]
    assert any(m.startswith("run stopped by a signal at step") for m in statuses), statuses


@pytest.mark.parametrize("seed", [11, 12, 13])
def test_random_signal_schedules_from_start_up_to_teardown(tmp_path, seed):
    rng = random.Random(seed)
    plan = {name: [(rng.uniform(0.0, 4.0) if i == 0 else rng.uniform(0.0, 5.0), rng.choice(["SIGINT", "SIGTERM"]))
                   for i in range(rng.randint(1, 5))] for name in ("recorder", *LOOP)}
    for name in plan:
        first = plan[name][0][0]
        plan[name] = sorted([plan[name][0]] + [(first + t, s) for t, s in plan[name][1:]])
    print(f"seed {seed}: {plan}")                       # the schedule, to reproduce a failure
    procs = start_group(unique_domain(), tmp_path)
    try:
        ready = {}
        end = time.monotonic() + 60
        while len(ready) < len(procs) and time.monotonic() < end:
            for name, p in procs.items():
                if name not in ready and handler_installed(p.popen.pid):
                    ready[name] = time.monotonic()
            time.sleep(0.001)
        events = sorted((ready[n] + t, n, s) for n, sched in plan.items() for t, s in sched)
        for at, name, sig in events:
            time.sleep(max(0.0, at - time.monotonic()))
            send(procs[name], getattr(signal, sig))
        codes = finish(procs)
    finally:
        for p in procs.values():
            if p.popen.poll() is None:
                p.stop()
    assert_no_death_by_signal(codes, procs)
    assert set(codes.values()) <= {0}, {n: procs[n].output[-2000:] for n, c in codes.items() if c}


@pytest.mark.parametrize("seed", [21, 22])
def test_signals_from_the_first_instant_when_started_with_signals_blocked(seed):
    """gaas launch starts each node with SIGINT/SIGTERM blocked until its handler is installed: then even
    the interpreter's start-up is covered."""
    rng = random.Random(seed)
    delays = [rng.choice([0.0, 0.001, 0.01, 0.03, 0.1, 0.3, 1.0, 2.0]) for _ in range(6)]
    print(f"seed {seed}: delays {delays}")
    domain = unique_domain()
    codes = []
    for delay in delays:
        with blocked():
            p = Process([], domain, command=[str(Path(sys.executable).parent / "interface"), "--ros-args", "-p",
                                             f"scenario:={PARAMS['scenario']}"])
        time.sleep(delay)
        send(p, rng.choice([signal.SIGINT, signal.SIGTERM]))
        codes.append(p.wait(120))
        assert codes[-1] >= 0, p.output
    assert set(codes) == {0}, codes


STORM_CHILD = """
import sys, time
from gaas_ros.ros import stopping
stopping.install()
sys.setrecursionlimit(60)          # handlers nested without end would soon overflow it (RecursionError)
print("ready", flush=True)
end = time.monotonic() + 4.0
while time.monotonic() < end:
    stopping.STOP.is_set()
stopping.leave(0)
print("stopped", stopping.STOP.is_set(), "hurried", stopping.HURRY.is_set(), flush=True)
"""


@pytest.mark.load
def test_a_storm_of_signals_neither_kills_nor_hangs_the_handlers():
    """SIGINT and SIGTERM as fast as one process can send them, for 2 s, at a process with the stop handlers
    installed: each lands inside the previous handler sooner or later. The process keeps running and exits
    0 by itself. (With threading.Event flags a signal inside Event.set() waited on its lock forever, or the
    nested handlers overflowed the stack: exit -2 after ~10⁶ signals. A launcher's death sends one
    parent-death signal per exiting launcher thread.)"""
    p = subprocess.Popen([sys.executable, "-c", STORM_CHILD], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                         text=True)
    try:
        assert p.stdout.readline().strip() == "ready"
        sent, end = 0, time.monotonic() + 2.0
        while time.monotonic() < end and p.poll() is None:
            os.kill(p.pid, (signal.SIGINT, signal.SIGTERM)[sent % 2])
            sent += 1
        out = p.communicate(timeout=30)[0]
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    assert p.returncode == 0, f"exit {p.returncode} after {sent} signals: {out[-2000:]}"
    assert "stopped True hurried True" in out
