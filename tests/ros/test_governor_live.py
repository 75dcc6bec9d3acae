"""The governor through the live nodes: off breaks ε, spread keeps it, and the run equals offline."""

from __future__ import annotations

import pytest

from gaas_ros.bag.reader import records
from gaas_ros.bag.tools import loaded
from gaas_ros.core.governor import GovernorOptions
from gaas_ros.core.scenario import load_scenario
from gaas_ros.core.simulation import Initial, SimOptions, simulate

from paths import CONFIG
from reference import assert_equal_trajectories, launch, offline

STEPS = CONFIG / "step_commands.yaml"
DURATION = 40.0


def governed_run(tmp_path, scenario, policy, margin):
    r, bag = launch(tmp_path, scenario, "--governor", policy, "--governor-margin", margin,
                    "--duration", str(DURATION))
    assert r.returncode == 0, r.stdout + r.stderr
    assert "(none lost)" in r.stdout, r.stdout
    rec = loaded(str(bag))
    off = offline(scenario, 0.1, DURATION, governor=GovernorOptions(policy, margin))
    if policy == "off":            # the interface saturates u at b, which ungoverned jumps need
        sc = load_scenario(scenario)
        relation = sc.resolve().relation
        off = simulate(relation, sc.controller, Initial(*sc.initial_state()[:2]),
                       SimOptions(duration=DURATION, mode="sampled", step=0.1, saturate=True),
                       governor=GovernorOptions("off"))
    assert_equal_trajectories(rec, off)
    return r, bag, rec, off


def planner_warnings(bag):
    return [st for m in records(bag, ["/diagnostics"]) for st in m.message().status
            if st.name.endswith("abstract_planner governor")]


@pytest.mark.parametrize("margin", ["measured", "apriori"])
def test_spread_keeps_epsilon_live_and_reports_every_limited_jump(tmp_path, margin):
    r, bag, rec, off = governed_run(tmp_path, STEPS, "spread", margin)
    s = off.summary()
    assert rec["output_error"].max() <= 0.5 and rec["V"].max() <= 0.5
    assert not rec["failed_jumps"] and "/ 0 (measured failures: 0)" in r.stdout
    assert len(rec["jumps"]) == s["jumps"] > 2                     # the releases reach the interface as jumps
    warnings = planner_warnings(bag)
    assert len(warnings) == s["jumps_limited"] == 2 and all(st.level[0] == 1 for st in warnings)
    assert all("limited by the governor (spread)" in st.message for st in warnings)
    assert f"spread ({margin} margin, f = {s['jump_fraction']:.3g}): 2 jumps limited, {s['releases']} releases" in r.stdout


def test_governor_off_breaks_epsilon_live(tmp_path):
    r, bag, rec, off = governed_run(tmp_path, STEPS, "off", "apriori")
    assert rec["output_error"].max() > 0.5 and "EXCEEDS ε" in r.stdout and off.summary()["saturated_samples"] > 0
    assert len(rec["failed_jumps"]) == 2 and "jumps checked / passed / failed  2 / 0 / 2" in r.stdout
    assert not planner_warnings(bag) and "governor                         off" in r.stdout


def test_a_numeric_fraction_and_a_mode_change_inside_a_step_live(tmp_path):
    """`--governor-fraction 1` reaches the nodes as a number (`:=1` is an integer to ROS), and a ramp that
    starts inside a step (t = 10.05) keeps the rate bound: the interface sees no undeclared change of û and
    no failed jump, and the run equals offline."""
    from governed import slope_change_scenario

    path = slope_change_scenario(tmp_path, -0.1, fraction="auto")
    r, bag = launch(tmp_path, path, "--governor-fraction", "1", "--duration", str(DURATION))
    assert r.returncode == 0, r.stdout + r.stderr
    assert "f = 1): 1 jumps limited, 1 ramps limited" in r.stdout and "/ 0 (measured failures: 0)" in r.stdout
    rec = loaded(str(bag))
    assert_equal_trajectories(rec, offline(path, 0.1, DURATION, governor=GovernorOptions("spread", "apriori", 1.0)))
    texts = [st.message for m in records(bag, ["/diagnostics"]) for st in m.message().status]
    assert not [t for t in texts if "undeclared" in t] and any("rate of û from t = 10.05" in t for t in texts)
