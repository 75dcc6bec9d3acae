"""Start-up to exit (issue 14.1): a 10-step recorded `gaas launch`, command to exit, against the floor of four
bare rclpy processes that start, match one reliable transient-local topic, exchange a message and exit
(started together, as the launcher starts its four). Both are run alternately, best and median of N."""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

from .common import Row, domain, pct, ros_env

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "gaas_ros" / "config" / "case_study_1.yaml"

# One bare process: a reliable transient-local publisher and subscriber on /floor; it publishes once, and
# exits when it has heard all four (including itself) and its message is acknowledged by every reader.
BARE = r"""
import sys, time, rclpy
from rclpy.qos import QoSProfile, DurabilityPolicy, ReliabilityPolicy, HistoryPolicy
from std_msgs.msg import String
from rclpy.duration import Duration
rclpy.init()
node = rclpy.create_node(f"bare{sys.argv[1]}")
q = QoSProfile(depth=10, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.RELIABLE,
               durability=DurabilityPolicy.TRANSIENT_LOCAL)
heard = set()
node.create_subscription(String, "/floor", lambda m: heard.add(m.data), q)
pub = node.create_publisher(String, "/floor", q)
pub.publish(String(data=sys.argv[1]))
end = time.monotonic() + 60
while len(heard) < 4 and time.monotonic() < end:
    rclpy.spin_once(node, timeout_sec=0.05)
pub.wait_for_all_acked(Duration(seconds=10))
node.destroy_node()
rclpy.shutdown()
sys.exit(0 if len(heard) == 4 else 1)
"""


HUNG = 30.0      # s: a bare process still running then is stuck in FastDDS's participant destruction (it
                 # busy-spins in set_listener, eProsima/Fast-DDS#6513; ros/compat/teardown.py): killed, sample redone


def _bare(env: dict[str, str], hung: list[list[int]]) -> float:
    """One sample of the floor; a set in which a process hung in its teardown is counted in `hung` and redone."""
    while True:
        start = time.perf_counter()
        procs = [subprocess.Popen([sys.executable, "-c", BARE, str(i)], env=env) for i in range(4)]
        try:
            codes = [p.wait(max(0.0, start + HUNG - time.perf_counter())) for p in procs]
        except subprocess.TimeoutExpired:
            hung.append([p.pid for p in procs if p.poll() is None])
            for p in procs:
                p.kill()
                p.wait()
            continue
        if any(codes):
            raise RuntimeError(f"bare processes exited with {codes}")
        return time.perf_counter() - start


def _launch(env: dict[str, str], out: Path) -> float:
    start = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "gaas_ros.cli", "launch", str(SCENARIO), "--duration", "1",
                        "--record", str(out), "--quiet"], env=env, capture_output=True, text=True, timeout=300)
    took = time.perf_counter() - start
    if r.returncode != 0 or "(none lost)" not in r.stdout:
        raise RuntimeError(f"gaas launch failed ({r.returncode}): {r.stdout[-2000:]}{r.stderr[-2000:]}")
    return took


def bench(quick: bool) -> list[Row]:
    n = 3 if quick else 5
    env = ros_env(domain())
    with tempfile.TemporaryDirectory() as tmp:
        _launch(env, Path(tmp) / "warm.mcap")     # the certificate cache and the OS file cache warm
        bare, launch, hung = [], [], []
        for i in range(n):
            bare.append(_bare(env, hung))
            launch.append(_launch(env, Path(tmp) / f"run{i}.mcap"))
    ratio = min(launch) / min(bare)
    return [Row("start-up to exit: `gaas launch case_study_1.yaml --duration 1 --record` (10 steps), command to "
                f"exit (s, best / median of {n})", f"{min(launch):.2f} / {pct(launch, 50):.2f}",
                f"4 bare rclpy processes: start, match one reliable transient-local topic, exchange, exit: "
                f"{min(bare):.2f} / {pct(bare, 50):.2f}" + (f" ({len(hung)} set(s) redone: a process hung > "
                                                             f"{HUNG:g} s in FastDDS's participant destruction)"
                                                             if hung else ""),
                f"{ratio:.1f}× (best), {pct(launch, 50) / pct(bare, 50):.1f}× (median)", "≤ 3× the floor")]
