"""`gaas max-step` as a user runs it, and the launcher's step warning (no nodes started)."""

import json

import pytest

from gaas_ros.core import certificate as cf
from gaas_ros.core.sampled import max_step
from gaas_ros.core.scenario import load_scenario
from gaas_ros.launcher import Launch

from paths import CONFIG
from test_cli import gaas

CASE1 = str(CONFIG / "case_study_1.yaml")


@pytest.mark.slow
def test_max_step_json_matches_core_and_holds_at_h_star():
    r = gaas("max-step", CASE1, "--json", "--tol", "1e-3")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    sc = load_scenario(CASE1)
    relation = sc.resolve().relation
    cert = relation.cert
    core = max_step(relation, cf.simulation_function(cert, *sc.initial_state()), tol=1e-3)
    assert out["h_star"] == pytest.approx(core.h_star, rel=1e-12)
    at = out["max_step"]["at_h_star"]
    assert at["holds"] and at["worst_bound"] <= out["epsilon"] and at["jump_fraction"] == 0.5
    assert out["configured_step"]["h"] == sc.simulation.step and out["configured_step"]["holds"]
    hs = [t["h_star"] for t in out["trade_off"]]
    assert all(a > b for a, b in zip(hs, hs[1:]))            # more jump room, smaller step


@pytest.mark.slow
def test_max_step_text_and_exit_codes():
    r = gaas("max-step", CASE1)
    assert r.returncode == 0 and "largest certified step h* =" in r.stdout and "HOLDS" in r.stdout
    r = gaas("max-step", CASE1, "--lo", "2", "--hi", "3")
    assert r.returncode == 1 and "no certified step" in r.stdout
    for args, key in ((("--lo", "-1"), "--lo"), (("--hi", "1e-5"), "--hi"), (("--tol", "2"), "--tol"),
                      (("--jump-fraction", "-0.1"), "--jump-fraction")):
        r = gaas("max-step", CASE1, *args)
        assert r.returncode == 2 and "Traceback" not in r.stderr
        assert len(r.stderr.strip().splitlines()) == 1 and key in r.stderr and r.stderr.startswith("gaas max-step: error:")
    r = gaas("max-step", "no-such-file.yaml")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1


def test_launcher_warns_when_the_step_exceeds_h_star(tmp_path, capsys):
    launch = Launch(CASE1)
    launch.certified_scenario(str(tmp_path))
    launch.warn_step(0.1)                                     # the scenario's step: certified
    assert capsys.readouterr().err == ""
    launch.warn_step(0.5)
    err = capsys.readouterr().err
    assert err.startswith("gaas launch: warning: the step h = 0.5 s") and "h* = " in err


def test_verify_reports_the_sampled_check_at_the_scenario_step():
    r = gaas("verify", CASE1, "--json")
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)["sampled"]
    assert s["h"] == load_scenario(CASE1).simulation.step and s["holds"] and s["worst_bound"] <= 0.5


def test_the_launcher_warns_for_the_runs_own_jump_fraction(tmp_path, capsys):
    """The step warning checks the fraction the planner and the interface use (core/governor.jump_fraction): with
    the governor off and `auto` that is the largest f certified at h = 0.1 (no warning); a given f = 1 is
    certified at no step of case study 1, so the same step warns and names it."""
    for options, warns in (({"governor": "off"}, False), ({"governor": "off", "governor_fraction": "1"}, True),
                           ({"governor_fraction": "0.75"}, False), ({"governor_fraction": "0.9"}, True)):
        launch = Launch(CASE1, options)
        launch.certified_scenario(str(tmp_path))
        launch.warn_step(0.1)
        err = capsys.readouterr().err
        assert bool(err) == warns, (options, err)
        if warns:
            f = float(options["governor_fraction"])
            assert f"at f = {f:g};" in err and f"use the jump fraction f = {f:g}, given" in err
