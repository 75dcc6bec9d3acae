"""kill -9 of each node in turn mid-run: the launcher names the dead node, stops the others, exits
non-zero; the recording is finalized with every message the surviving nodes published (or, when the
recorder itself was killed, `gaas bag recover` salvages it)."""

from __future__ import annotations

import os
import re
import signal
import time

import numpy as np
import pytest

from gaas_ros.bag.reader import records
from gaas_ros.bag.recover import recover, scan

from paths import CONFIG, ROOT
from rosproc import Process, Watch, pid_alive

NODES = ("abstract_planner", "interface", "plant_simulator", "recorder")


def _launch(processes, bag, expect: int) -> Process:
    """Case study 1 in lockstep, recorded, for longer than any test waits; its exit code must be `expect`."""
    return processes(["-m", "gaas_ros.cli", "launch", str(CONFIG / "case_study_1.yaml"), "--duration", "100000",
                      "--record", str(bag)], expect=expect, cwd=ROOT)


def _started(run: Process) -> dict[str, int]:
    """Once the plant steps: the PID of every process the launcher started."""
    assert run.wait_for("started:", 90), run.output
    pids = {name: int(pid) for name, pid in re.findall(r"\[launch\] started (\w+) \(pid (\d+)\)", run.output)}
    assert set(pids) == set(NODES), run.output
    return pids


def _flushed(bag, topic: str, n: int, timeout: float) -> bool:
    """The recorder's file on disk holds more than n complete messages on topic (it flushes every 0.25 s: a
    kill -9 loses what came since; lockstep takes 20 steps in milliseconds)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if bag.is_file() and bag.stat().st_size > 8 and scan(bag).counts().get(topic, 0) > n:
            return True
        time.sleep(0.1)
    return False


def _plant_stamps(bag) -> np.ndarray:
    return np.array([r.message().header.stamp.sec + r.message().header.stamp.nanosec * 1e-9
                     for r in records(bag, ["/plant/state"])])


@pytest.mark.parametrize("victim", NODES)
@pytest.mark.load
def test_kill_9_of_a_node(tmp_path, processes, ros_domain, victim):
    bag = tmp_path / "run.mcap"
    run = _launch(processes, bag, expect=1)
    pids = _started(run)
    with Watch(ros_domain) as watch:                               # well into the run: 20 steps taken
        assert watch.wait_sim_time(2.0, 120), run.output
    assert run.wait_for("[launch] every process ready", 120), run.output   # the launcher saw it start
    if victim == "recorder":                 # what the test salvages below is on disk
        assert _flushed(bag, "/plant/state", 10, 120), run.output
    os.kill(pids[victim], signal.SIGKILL)
    killed = time.monotonic()
    code = run.wait(60)
    took = time.monotonic() - killed
    out = run.output
    assert code == 1, out
    assert f"gaas launch: {victim} (pid {pids[victim]}) was killed by SIGKILL during the run; stopping the others" \
        in out, out
    assert not any(pid_alive(p) for p in pids.values()), "a node outlived the launcher"
    print(f"{victim}: launcher exited {took:.2f} s after the kill")

    if victim == "recorder":
        s = recover(bag, tmp_path / "recovered.mcap")
        assert not s.complete and len(s.messages) > 0
        bag = tmp_path / "recovered.mcap"
    else:
        m = re.search(r"recorded / published\s+(\d+) / (\d+) on (\d+) topics \(none lost\)", out)
        assert m and m[1] == m[2] and int(m[3]) >= 2, out       # every message of every surviving publisher
    # what was recorded is a gap-free prefix of the run: plant/state stamps 0, h, 2h, …
    t = _plant_stamps(bag)
    assert t.size > 10
    np.testing.assert_allclose(np.diff(t), 0.1, atol=1e-6)


@pytest.mark.load
def test_kill_9_of_the_launcher_stops_every_process_it_started(tmp_path, processes, ros_domain):
    """The launcher itself dies by SIGKILL mid-run (nothing can forward a stop): each process it started
    gets SIGTERM from the kernel (its parent-death signal, ros/stopping.follow_launcher) and stops by
    itself, and the recorder finalizes a complete, readable recording."""
    bag = tmp_path / "run.mcap"
    run = _launch(processes, bag, expect=-signal.SIGKILL)
    pids = {}
    try:
        pids = _started(run)
        with Watch(ros_domain) as watch:
            assert watch.wait_sim_time(2.0, 120), run.output
        run.popen.kill()
        run.popen.wait(10)
        end = time.monotonic() + 60
        while time.monotonic() < end and any(pid_alive(p) for p in pids.values()):
            time.sleep(0.1)
        alive = [n for n, p in pids.items() if pid_alive(p)]
    finally:
        for p in pids.values():           # only what this test's launcher started, by PID
            if pid_alive(p):
                os.kill(p, signal.SIGKILL)
    assert not alive, f"{alive} outlived the launcher by 60 s"
    assert scan(bag).complete, "the recording was not finalized"
    t = _plant_stamps(bag)
    assert t.size > 20
    np.testing.assert_allclose(np.diff(t), 0.1, atol=1e-6)


FULL = "has not acknowledged a full history; waiting for it"


@pytest.mark.load
def test_a_paused_recorder_slows_the_loop_and_loses_nothing(tmp_path, processes, ros_domain):
    """SIGSTOP the recorder until the writers' keep-all histories are full (they wait for it: the WARN),
    resume it, stop the run at once: every message of every node is recorded, no node failed.

    The full-history path: tests/ros/test_stall.py stops each process for 60 s, this one until the
    histories are full and then stops the run with the backlog unread. The pause ends on an event, never
    after a time: the WARN, or the recorder's readers leaving the ROS graph. FastDDS drops a participant
    it has not heard from for its lease duration (20 s by default; 600 s in gaas_ros's profile,
    ros/dds.py, so that even a loop at 9 steps/s fills a 5000-sample history first). Should the recorder
    be dropped all the same, the test fails, naming that."""
    bag = tmp_path / "run.mcap"
    run = _launch(processes, bag, expect=130)
    pids = _started(run)
    with Watch(ros_domain) as watch:
        recorder_reads = lambda: any(i.node_name == "recorder"  # noqa: E731
                                     for i in watch.node.get_subscriptions_info_by_topic("/plant/state"))
        assert watch.until(recorder_reads, 120) and watch.wait_sim_time(0.5, 120), run.output
        os.kill(pids["recorder"], signal.SIGSTOP)
        stopped, t_stopped = time.monotonic(), watch.t
        try:
            full = lambda: any(FULL in line for line in run.lines)  # noqa: E731
            assert watch.until(lambda: full() or not recorder_reads(), 1800), run.output     # a hang guard
            dropped = None if full() else (time.monotonic() - stopped, watch.t)
            time.sleep(0.5)
        finally:
            os.kill(pids["recorder"], signal.SIGCONT)
    time.sleep(0.5)
    run.popen.send_signal(signal.SIGINT)                   # the recorder still has a backlog of thousands
    code = run.wait(90)
    out = run.output
    if dropped is not None:
        summary = re.search(r"recorded / published.*", out)
        raise AssertionError(
            f"the stopped recorder was dropped from the graph {dropped[0]:.0f} s after SIGSTOP, before any keep-all "
            f"history was full (simulated t = {t_stopped:g} s → {dropped[1]:g} s, "
            f"{(dropped[1] - t_stopped) / 0.1:.0f} steps): FastDDS's participant lease expired, the writers "
            "unmatched it and the loop went on without waiting for it (what it misses is lost once the writers' "
            f"histories roll over, 5000 samples); {summary[0] if summary else out}")
    assert code == 130, out
    assert "exited with code" not in out, out
    m = re.search(r"recorded / published\s+(\d+) / (\d+) on (\d+) topics \(none lost\)", out)
    assert m and m[1] == m[2] and int(m[3]) == 9, out
    assert int(re.search(r"\n\s+steps\s+(\d+)", out)[1]) >= 5000, out      # past FastDDS's keep-all history
    t = _plant_stamps(bag)
    np.testing.assert_allclose(np.diff(t), 0.1, atol=1e-6)
