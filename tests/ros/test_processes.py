"""The `processes` factory of tests/ros/conftest.py: after the test it stops every survivor by PID and
names each process whose exit code is not the one expected."""

from __future__ import annotations

import sys

from processes import Processes
from rosproc import pid_alive

STUBBORN = "import signal, time; signal.signal(signal.SIGINT, signal.SIG_IGN); " \
           "signal.signal(signal.SIGTERM, signal.SIG_IGN); print('up', flush=True); time.sleep(600)"


def test_a_survivor_deaf_to_sigint_and_sigterm_is_killed_and_named(ros_domain):
    procs = Processes(ros_domain)
    run = procs(["-c", STUBBORN], stop_timeout=1.0)
    assert run.wait_for("up", 60), run.output
    wrong = procs.stop_all()
    assert not pid_alive(run.popen.pid)
    assert len(wrong) == 1 and f"{sys.executable} -c" in wrong[0] and "exited with -9, not 0" in wrong[0], wrong


def test_processes_that_end_with_their_expected_codes_pass(ros_domain):
    procs = Processes(ros_domain)
    ended = procs(["-c", "raise SystemExit(3)"], expect=3)
    running = procs(["-c", "import time; print('up', flush=True); time.sleep(600)"], expect=-2)   # SIGINT's
    assert ended.wait(60) == 3 and running.wait_for("up", 60)
    assert procs.stop_all() == []
    assert not pid_alive(running.popen.pid)
