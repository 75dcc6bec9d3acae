"""A MuJoCo plant behind the interface (issue 23, docs/mujoco.md): the cart-pole of the gallery live in
lockstep equals the offline sampled run to 1e-9 with the same counts, keeps ε and the mismatch within the
declared w̄ at every step; pushed beyond it, the assumption monitor flags it live as offline; realtime steps
the physics against the wall clock; the three console scripts run it with --ros-args only."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import yaml

from gaas_ros.bag.reader import records
from gaas_ros.bag.tools import loaded
from gaas_ros.core.scenario import load_scenario

from paths import ROOT
from probe import Probe
from rosproc import gaas, ros2_run, unique_domain
from reference import assert_equal_trajectories, assert_same_counts, launch, offline
from test_standalone import LOOP, run_three

CARTPOLE = ROOT / "gaas_ros" / "config" / "examples" / "cartpole.yaml"
LABELS = ["slider.qpos", "hinge.qpos", "slider.qvel", "hinge.qvel"]
PUSHED = CARTPOLE.parent / "cartpole_pushed.yaml"      # plant.push: 0.02 N on the pole from t = 10 s
DURATION = 12.0       # s of the scenario's 30: the ramp out, the hold and, pushed, the push from t = 10 s


def variant(tmp_path, name: str, **plant) -> object:
    data = yaml.safe_load(CARTPOLE.read_text())
    data["plant"] = {**data["plant"], "model": str((CARTPOLE.parent / data["plant"]["model"]).resolve()), **plant}
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def mismatch_steps(stdout: str) -> int:
    return int(re.search(r"mismatch beyond w̄ at steps\s+(\d+)", stdout).group(1))


def test_the_cartpole_live_equals_offline_and_keeps_eps_and_the_mismatch(tmp_path):
    r, bag = launch(tmp_path, CARTPOLE, "--fail-on-violation", "--duration", str(DURATION))
    assert r.returncode == 0, r.stdout + r.stderr
    off = offline(CARTPOLE, duration=DURATION, saturate=True)
    assert off.monitor["mismatch_steps"] == 0 and mismatch_steps(r.stdout) == 0
    assert "verdict                          within ε" in r.stdout, r.stdout
    assert re.search(r"recorded / published\s+(\d+) / \1 on \d+ topics \(none lost\)", r.stdout), r.stdout
    assert_same_counts(r.stdout, off)
    rec = loaded(str(bag))
    assert_equal_trajectories(rec, off)                # MuJoCo is deterministic: live = offline to 1e-9
    w_bar = load_scenario(CARTPOLE).problem.w_bar
    tested = rec["mismatch"][np.isfinite(rec["mismatch"])]
    assert tested.size == rec["t"].size - 1 and 0 < tested.max() <= w_bar
    assert float(rec["V"].max()) <= load_scenario(CARTPOLE).problem.epsilon
    state = next(iter(records(bag, ["/plant/state"]))).message()
    assert list(state.name) == LABELS
    p = gaas(["bag", "plot", str(bag), "-o", str(tmp_path / "plots")], unique_domain())   # with the mismatch panel
    assert p.returncode == 0 and (tmp_path / "plots" / "cartpole_gaas_recorded.png").is_file(), p.stdout + p.stderr


def test_a_pushed_cartpole_is_flagged_live_as_offline(tmp_path):
    path = PUSHED
    r, _ = launch(tmp_path, path, "--fail-on-violation", "--duration", str(DURATION))
    off = offline(path, duration=DURATION, saturate=True)
    s = off.monitor
    assert s["mismatch_steps"] > 0 and s["mismatch_first_t"] >= load_scenario(path).plant.push.after
    assert r.returncode == 1 and mismatch_steps(r.stdout) == s["mismatch_steps"], r.stdout + r.stderr
    assert f"guarantee void from t = {s['mismatch_first_t']:.9g}" in r.stdout, r.stdout
    assert_same_counts(r.stdout, off)


def test_the_cartpole_in_realtime_keeps_eps_and_the_mismatch(tmp_path):
    r, bag = launch(tmp_path, CARTPOLE, "--mode", "realtime", "--duration", "3")
    assert r.returncode == 0, r.stdout + r.stderr
    assert mismatch_steps(r.stdout) == 0 and "within ε" in r.stdout, r.stdout
    tested = loaded(str(bag))["mismatch"]
    assert np.isfinite(tested).sum() >= 0.5 * 3 / load_scenario(CARTPOLE).simulation.step


def test_the_three_console_scripts_run_the_cartpole_with_ros_args_only():
    codes, procs, _ = run_three({"scenario": CARTPOLE, "duration": 2}, LOOP, [0.0, 0.0, 0.0])
    assert codes == {n: 0 for n in LOOP}, {n: p.output for n, p in procs.items()}
    assert "run complete" in procs["plant_simulator"].output


def test_a_missing_model_leaves_the_plant_unconfigured_naming_it(tmp_path):
    path = variant(tmp_path, "missing", model=str(tmp_path / "nowhere.xml"))
    domain = unique_domain()
    node = ros2_run("plant_simulator", {"scenario": path, "autostart": "false"}, domain)
    probe = Probe(domain)
    try:
        assert probe.state("plant_simulator") == "unconfigured"
        assert not probe.transition("plant_simulator", "configure")
        assert probe.state("plant_simulator") == "unconfigured"
        assert node.wait_for("configure failed", 30), node.output
        line = next(line for line in node.lines if "configure failed" in line)
        assert "plant.model" in line and "nowhere.xml" in line, line
    finally:
        probe.close()
        code = node.stop()
    assert code == 0, node.output


def test_a_diverging_model_ends_the_run_with_an_error_naming_it(tmp_path):
    path = variant(tmp_path, "diverging", push={"body": "pole", "force": [1e30, 0, 0], "torque": [0, 0, 0],
                                                "after": 0.05})
    r = gaas(["launch", str(path)], unique_domain())        # not --quiet: the plant's ERROR is in its log
    out = r.stdout + r.stderr
    assert r.returncode == 1, out
    assert re.search(r"\[plant_simulator\] \[ERROR\].*MuJoCo: the simulation diverged .*QACC.*ending the run", out), out
    assert "gaas launch: plant_simulator exited with code 1" in out and "Traceback" not in out, out
    # MuJoCo's own warning, on stderr through our handler: no MUJOCO_LOG.TXT left in the working directory
    assert "MuJoCo warning: Nan, Inf or huge value in QACC" in out and not (Path.cwd() / "MUJOCO_LOG.TXT").exists()
