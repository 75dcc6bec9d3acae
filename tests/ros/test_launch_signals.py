"""Ctrl-C under `ros2 launch` at any moment, start-up included (issue 24, item 8.3).

gaas.launch.py's processes are started as launch_ros starts them (test_launch_file_live.node_command: the
Node's prefix, its console script, --ros-args), in this test's session and process group, not a new one.
launch's Shutdown sends SIGINT to each process by PID, then SIGTERM after sigterm_timeout (5 s), then
SIGKILL: each process must end by itself with 0, the SIGINT taken by our handler (not KeyboardInterrupt,
not the signal), without a wait for readers (the only wait of a stop that could outlast sigterm_timeout),
and the recorder, once it was recording, must leave a file that opens. How long the stop takes is printed,
not asserted: on a loaded machine the rest of an interrupted start-up (imports, DDS) can take seconds. The
moments: as soon as each process is the interpreter (before our handlers: Python's own start-up), 0.3 s,
1 s and 3 s after the spawn, and mid-run.
"""

from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path

import pytest

from paths import CONFIG
from rosproc import Process, Watch, shell_env, unique_domain
from test_launch_description import launch_file
from test_launch_file_live import node_command

HANG = 120.0           # s: a hang guard only (start-up on a loaded machine)
MOMENTS = ("start-up", 0.3, 1.0, 3.0, "mid-run")


def is_interpreter(pid: int) -> bool:
    """The process has exec'd Python (past the prefix), or is gone."""
    try:
        return "python" in os.path.basename(os.readlink(f"/proc/{pid}/exe"))
    except OSError:
        return True


def start(values: dict[str, str], tmp_path: Path, domain: int) -> dict[str, Process]:
    with pytest.MonkeyPatch.context() as mp:
        lf = launch_file(mp, values)
    env = {**shell_env(domain), **lf.environment}
    return {name: Process([], domain, command=node_command(node, tmp_path), base=env, process_group=os.getpgrp())
            for name, node in lf.nodes.items()}


def interrupt_at(moment: object, procs: dict[str, Process], domain: int) -> None:
    """SIGINT to each process by PID at `moment`."""
    if moment == "start-up":
        for p in procs.values():
            end = time.monotonic() + HANG
            while not is_interpreter(p.popen.pid) and time.monotonic() < end:
                time.sleep(0.0005)
            p.popen.send_signal(signal.SIGINT)
        return
    if moment == "mid-run":
        with Watch(domain) as watch:
            assert watch.wait_sim_time(1.0, HANG), {n: p.output for n, p in procs.items()}
    else:
        time.sleep(moment)           # a schedule, not a claim: how far start-up got is not asserted
    for p in procs.values():
        p.popen.send_signal(signal.SIGINT)


@pytest.mark.parametrize("moment", MOMENTS)
def test_sigint_at_any_moment_ends_every_process_cleanly(tmp_path, moment):
    bag = tmp_path / "run.mcap"
    domain = unique_domain()
    values = {"scenario": str(CONFIG / "case_study_1.yaml"), "duration": "100000", "record": str(bag)}
    procs = start(values, tmp_path, domain)
    codes: dict[str, int | None] = {}
    try:
        interrupt_at(moment, procs, domain)
        signalled = time.monotonic()
        for name, p in procs.items():
            try:
                codes[name] = p.wait(HANG)
            except subprocess.TimeoutExpired:
                codes[name] = None
            print(f"{moment}: {name} ended {time.monotonic() - signalled:.2f} s after SIGINT")
    finally:
        for p in procs.values():
            if p.popen.poll() is None:
                p.stop()
    out = {n: p.output for n, p in procs.items()}
    assert codes == {n: 0 for n in procs}, (codes, out)
    bad = ("Traceback", "Fatal Python error", "waiting for readers to acknowledge")
    assert not [n for n, text in out.items() if any(b in text for b in bad)], out
    if "ready: recording to" in out["recorder"]:
        from gaas_ros.bag.reader import summary

        assert summary(bag) is not None, out["recorder"]
