"""Soak: one hour of simulated time in lockstep (36 001 steps, as fast as it runs), recorded: memory stays
flat, no message lost, and the final summary equals the offline simulation's."""

from __future__ import annotations

import re

import numpy as np

from gaas_ros.bag.tools import loaded

from paths import CONFIG
from rosproc import gaas, unique_domain
from reference import assert_equal_trajectories, offline

HOUR = 3600.0
# Allowed RSS growth per process over the hour: the recorder keeps its chunk index, and each lockstep
# writer's keep-all history fills to FastDDS's 5000 samples in the first 5000 steps (measured: interface
# 149 → 157 MiB keep-all, 149 → 151 keep-last(100)); a leak beyond that still shows.
GROWTH_MIB = 16.0


def test_one_hour_lockstep_soak(tmp_path):
    path = CONFIG / "case_study_1.yaml"
    bag = tmp_path / "soak.mcap"
    r = gaas(["launch", str(path), "--duration", str(HOUR), "--record", str(bag), "--quiet"], unique_domain(),
             timeout=3600)                   # a hang guard: 36 001 steps at 10 steps/s on a loaded machine
    assert r.returncode == 0, r.stdout + r.stderr
    print(r.stdout)
    m = re.search(r"recorded / published\s+(\d+) / (\d+) on (\d+) topics \(none lost\)", r.stdout)
    assert m and m[1] == m[2] and int(m[3]) == 9, r.stdout           # every topic of every node, none lost
    memory = re.search(r"memory \(RSS MiB, ready → end\)\s+(.*)", r.stdout)[1]
    rss = {name: (float(a), float(b)) for name, a, b in re.findall(r"(\w+) ([\d.]+) → ([\d.]+)", memory)}
    assert set(rss) == {"recorder", "interface", "abstract_planner", "plant_simulator"}, memory
    for name, (start, end) in rss.items():
        assert end - start < GROWTH_MIB, f"{name}: RSS {start} → {end} MiB"
    steps = int(re.search(r"^\s*steps\s+(\d+)", r.stdout, re.MULTILINE)[1])
    assert steps == 36001
    off = offline(path, 0.1, HOUR)
    summary_err = float(re.search(r"max ‖y − ŷ‖\s+([\d.e+-]+)", r.stdout)[1])
    assert abs(summary_err - off.output_error.max()) < 1e-6
    assert_equal_trajectories(loaded(str(bag)), off)
    assert np.isfinite(off.output_error).all()
