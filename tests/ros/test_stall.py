"""A 60 s stall (SIGSTOP, then SIGCONT) of each process mid-run (issue 13).

Lockstep: the loop waits for the stalled process however long (the DDS participant lease is 600 s,
ros/dds.py), then finishes: every message recorded, every node exits 0, the run equals the offline one.
Realtime: the stall is reported as staleness and the loop recovers; nothing is promised about data.
"""

from __future__ import annotations

import contextlib
import os
import re
import signal
import time

import numpy as np
import pytest

from gaas_ros.bag.reader import records
from gaas_ros.bag.tools import loaded
from gaas_ros.core.scenario import load_scenario

from paths import CONFIG, ROOT
from rosproc import Process, Watch
from reference import assert_equal_trajectories, offline

STALL = 60.0
SCENARIO = CONFIG / "case_study_1.yaml"
NONE_LOST = r"recorded / published\s+(\d+) / (\d+) on (\d+) topics \(none lost\)"


def _launch(processes, bag, duration: float, *extra: str, expect: int = 0, **kwargs) -> Process:
    return processes(["-m", "gaas_ros.cli", "launch", str(SCENARIO), "--duration", f"{duration:g}",
                      "--record", str(bag), *extra], expect=expect, cwd=ROOT, **kwargs)


def _stall(run: Process, domain: int, victim: str, at: float) -> tuple[float, float, float]:
    """SIGSTOP `victim` mid-run, once the recorder has matched every topic (its last is plant/state: the
    start-up is over) and the plant reached simulated time `at`; SIGCONT STALL seconds later. The
    simulated times then, halfway and just before SIGCONT.

    Start-up is left alone: a plant stopped before the launcher's observer has heard its "running" makes
    the launcher give up after its ready_timeout (60 s), `not ready within 60 s: plant_simulator`."""
    with Watch(domain) as watch:           # before the plant starts: it sees the first steps
        assert run.wait_for("matched /plant/state", 120), run.output
        pids = {n: int(p) for n, p in re.findall(r"\[launch\] started (\w+) \(pid (\d+)\)", run.output)}
        assert watch.wait_sim_time(at, 120), run.output
        os.kill(pids[victim], signal.SIGSTOP)
        stopped = watch.t
        try:
            time.sleep(STALL / 2)
            halfway = watch.t             # the probe's view lags the loop a little: compared only from here
            time.sleep(STALL / 2)
            before = watch.t              # read before SIGCONT: once the victim runs on, the loop steps at once
        finally:
            os.kill(pids[victim], signal.SIGCONT)
        return stopped, halfway, before


# 300 s: the first jump of û is at t ≈ 290 s, so all 9 topics carry messages. The recorder's stall holds
# the loop only once the writers' keep-all histories are full (5000 samples): its run is longer than
# that, so it cannot end while the recorder is stopped.
@pytest.mark.parametrize("victim, duration", [pytest.param("recorder", 700.0, marks=pytest.mark.load),
                                              ("interface", 300.0),
                                              pytest.param("abstract_planner", 300.0, marks=pytest.mark.load),
                                              ("plant_simulator", 300.0)])
def test_a_60_s_stall_in_lockstep_loses_nothing(tmp_path, processes, ros_domain, victim, duration):
    bag = tmp_path / "run.mcap"
    run = _launch(processes, bag, duration)
    started = time.monotonic()
    t_stop, t_half, t_cont = _stall(run, ros_domain, victim, 100.0)
    code = run.wait(900)
    out = run.output
    m = re.search(NONE_LOST, out)
    steps = int(re.search(r"\n\s+steps\s+(\d+)", out)[1]) if re.search(r"\n\s+steps\s+(\d+)", out) else None
    print(f"{victim}: stopped at t = {t_stop:g} s, t = {t_half:g} s halfway, {t_cont:g} s at SIGCONT; steps {steps}; "
          f"{m[0] if m else 'LOSS'}; wall {time.monotonic() - started:.0f} s; "
          f"full-history WARN: {'has not acknowledged a full history' in out}")
    assert code == 0, out
    assert "exited with code" not in out and "left the run" not in out, out
    # The test's Watch (a best-effort plant/state reader) once counted as the third expected reader: the
    # plant started up to 2 s before the recorder had matched, and the steps written before that match
    # were lost when the recorder was stopped before it had them (issue 13).
    # Now only reliable readers count, and the writer must have matched every reader in the graph: the three
    # the plant started with are the planner, the interface and the recorder (the recorder logs its own match
    # up to 20 ms later, so the two log lines are not compared).
    assert "started: 3 reliable subscribers on plant/state" in out, out
    assert "never arrived" not in out and "samples lost" not in out, out      # the recorder's own check
    assert t_cont < duration - 1.0, f"the run ended while {victim} was stopped (t = {t_stop:g} → {t_cont:g} s)"
    assert m and m[1] == m[2] and int(m[3]) == 9, out
    if victim != "recorder":
        assert t_cont == t_half, f"the loop went on without {victim}: t = {t_half:g} → {t_cont:g} s"
        assert "waiting for plant/input" in out or victim == "plant_simulator", out     # the wait is reported

    sc = load_scenario(SCENARIO)
    assert_equal_trajectories(loaded(str(bag)), offline(SCENARIO, sc.simulation.step, duration))


def test_a_60_s_planner_stall_in_realtime_is_reported_and_the_loop_recovers(tmp_path, processes, ros_domain):
    """Realtime: the interface reports the stale abstract samples; after SIGCONT the planner publishes
    again and the run completes (what the planner missed meanwhile is not promised)."""
    bag = tmp_path / "run.mcap"
    run = _launch(processes, bag, STALL + 12.0, "--mode", "realtime")
    t_stop, _, t_cont = _stall(run, ros_domain, "abstract_planner", 2.0)
    code = run.wait(300)
    out = run.output
    print(f"realtime planner stall: t = {t_stop:g} → {t_cont:g} s; "
          f"{(re.search(r'recorded / published.*', out) or [''])[0]}")
    assert code == 0, out
    assert "abstract samples are stale" in out, out
    t = np.array([r.message().header.stamp.sec + r.message().header.stamp.nanosec * 1e-9
                  for r in records(bag, ["/abstract/input"])])
    assert t.max() > t_cont + 1.0, (t.max(), t_cont)     # the planner publishes again after the stall


SHORT_LEASE = """<?xml version="1.0" encoding="UTF-8" ?>
<dds xmlns="http://www.eprosima.com"><profiles>
  <participant profile_name="short_lease" is_default_profile="true"><rtps><builtin><discovery_config>
    <leaseDuration><sec>3</sec></leaseDuration><leaseAnnouncement><sec>1</sec></leaseAnnouncement>
  </discovery_config></builtin></rtps></participant>
</profiles></dds>
"""


@pytest.mark.load
def test_a_reader_silent_past_the_lease_ends_the_run_naming_it(tmp_path, processes):
    """The user's own FastDDS profile is kept (here a 3 s lease): the recorder stopped for longer is dropped
    from the graph, and the plant ends the run at once with an ERROR naming it; the launcher counts."""
    profile = tmp_path / "short_lease.xml"
    profile.write_text(SHORT_LEASE)
    bag = tmp_path / "run.mcap"
    run = _launch(processes, bag, 700, expect=1, env={"FASTRTPS_DEFAULT_PROFILES_FILE": str(profile)})
    # the plant stepping (its "started:") with the recorder matched: start-up is over
    assert run.wait_for("matched /plant/state", 120) and run.wait_for("started:", 120), run.output
    pids = {n: int(p) for n, p in re.findall(r"\[launch\] started (\w+) \(pid (\d+)\)", run.output)}
    os.kill(pids["recorder"], signal.SIGSTOP)
    try:
        assert run.wait_for("left the run", 300), run.output      # a hang guard; the lease is 3 s
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.kill(pids["recorder"], signal.SIGCONT)
    code = run.wait(120)
    out = run.output
    print(re.search(r"left the run.*", out)[0], (re.search(r"recorded / published.*", out) or [""])[0])
    assert code == 1, out
    assert re.search(r"ERROR.*/recorder \(on plant/state\) left the run at t = .*participant lease "
                     rf"\(as set in {re.escape(str(profile))}\)", out), out
    assert "gaas launch: plant_simulator exited with code 1" in out, out
    assert re.search(r"recorded / published\s+\d+ / \d+ on \d+ topics", out), out    # the loss is counted


def test_the_lockstep_profile_is_loaded_unless_the_user_chose_one():
    from gaas_ros.ros.dds import lease_text, profile_path, use_profile

    assert profile_path() is not None and "600" in profile_path().read_text()
    assert use_profile({})["FASTRTPS_DEFAULT_PROFILES_FILE"] == str(profile_path())
    for var in ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE"):
        assert use_profile({var: "/mine.xml"}) == {var: "/mine.xml"}
    assert lease_text() == "600 s"                  # this process loaded ours (tests/ros/rosproc.py)
