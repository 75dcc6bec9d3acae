"""The bounded teardown: a hang in rclpy/DDS shutdown after the run report does not hang the process."""

import signal
import subprocess
import sys
import time

from gaas_ros.launcher import Proc
from gaas_ros.ros.run_report import RunReport

HANG = """
import time
from gaas_ros.ros.compat.teardown import bounded_shutdown
print("reported", flush=True)
with bounded_shutdown("hanging_node", 3):
    time.sleep(60)            # stands in for a destroy_node() that never returns
"""


def test_a_hanging_teardown_exits_with_the_nodes_code_and_says_why():
    start = time.monotonic()
    r = subprocess.run([sys.executable, "-c", HANG], capture_output=True, text=True, timeout=30)
    assert r.returncode == 3
    assert time.monotonic() - start < 20
    assert "hanging_node: rclpy shutdown hung for 2 s after the run report; exiting" in r.stderr
    assert r.stdout == "reported\n"


def test_a_prompt_teardown_is_left_alone():
    r = subprocess.run([sys.executable, "-c", HANG.replace("time.sleep(60)", "pass") + "\nraise SystemExit(0)"],
                       capture_output=True, text=True, timeout=30)
    assert r.returncode == 0 and not r.stderr


def test_a_teardown_that_hangs_holding_the_gil_is_ended_with_its_stacks():
    """A hang that holds the GIL (a C call that never releases it, as FastDDS's participant destruction can:
    ros/compat/teardown.py) starves the timer thread: faulthandler's own thread prints every thread's stack
    after 2 × SHUTDOWN_GRACE, then libc's own timer thread ends the process with its announced code (no GIL,
    no signal: `ros2 launch` sees the code too)."""
    gil = HANG.replace("time.sleep(60)", "import re; re.match(r'(a+)+$', 'a' * 64 + 'b')   # holds the GIL")
    start = time.monotonic()
    r = subprocess.run([sys.executable, "-c", gil], capture_output=True, text=True, timeout=60)
    assert r.returncode == 3, r.stderr
    assert time.monotonic() - start < 30
    assert "Timeout (0:00:04)!" in r.stderr and "File \"<string>\"" in r.stderr, r.stderr
    assert r.stdout == "reported\n"          # nothing printed for a reader: the code is the report's


def test_an_exit_that_hangs_after_the_teardown_is_ended_too():
    """After the teardown the interpreter exits with SIGINT and SIGTERM ignored (stopping.leave); a hang there
    (here a non-daemon thread the exit waits for) is ended by the timer the teardown left armed, with the code."""
    after = HANG.replace("time.sleep(60)", "pass") + (
        "\nimport threading\nthreading.Thread(target=time.sleep, args=(60,)).start()   # the exit waits for it")
    start = time.monotonic()
    r = subprocess.run([sys.executable, "-c", after], capture_output=True, text=True, timeout=60)
    assert r.returncode == 3, r.stderr
    assert time.monotonic() - start < 30
    assert "Timeout (0:00:02)!" in r.stderr and "_shutdown" in r.stderr, r.stderr    # threading._shutdown
    assert r.stdout == "reported\n"          # nothing printed for a reader: the code is the report's


def test_the_launcher_counts_a_watchdog_ended_teardown_as_the_reported_code():
    """The launcher's view of a process (launcher.Proc.code): SIGALRM after its run report is the reported
    code; SIGALRM without one, or any other exit, is what it is."""
    die = "import os, signal; os.kill(os.getpid(), signal.SIGALRM)"
    for report, want in ((RunReport("node", 0), 0), (RunReport("node", 2), 2), (None, -signal.SIGALRM)):
        popen = subprocess.Popen([sys.executable, "-c", die])
        popen.wait(timeout=30)
        proc = Proc("node", popen, {} if report is None else {"node": report})
        assert popen.returncode == -signal.SIGALRM and proc.code() == want
    ok = subprocess.Popen([sys.executable, "-c", "raise SystemExit(4)"])
    ok.wait(timeout=30)
    assert Proc("node", ok, {"node": RunReport("node", 0)}).code() == 4
