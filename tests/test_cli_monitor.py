"""The command line around the monitor: simulate's exit codes on the monitor's verdicts, the measured margin
refused with exit 2, verify naming an invariant zero at zero, max-step's h* equal to its trade-off entry."""

import json

import pytest
import yaml

from paths import CONFIG, ROOT
from test_cli import gaas

DATA = ROOT / "tests" / "data"


def test_simulate_fails_on_the_ramp_and_jumps_and_reports_the_counts():
    r = gaas("simulate", str(DATA / "ramp_and_jumps.yaml"), "--json")
    assert r.returncode == 1, r.stderr
    s = json.loads(r.stdout)["simulation"]["summary"]
    assert (s["jumps"], s["jumps_apriori_failed"], s["rbar_violations"], s["undeclared_jumps"]) == (6, 3, 501, 0)


def test_simulate_flags_a_burst_between_samples():
    r = gaas("simulate", str(DATA / "bursts_3_0x.yaml"), "--json")
    assert r.returncode == 1, r.stderr
    s = json.loads(r.stdout)["simulation"]["summary"]
    assert s["rbar_violations"] == 40 and s["max_rate"] > 2.9 * 0.0486


@pytest.mark.slow
def test_a_measured_margin_that_cannot_be_governed_exits_2(tmp_path):
    data = yaml.safe_load((DATA / "fast_plant.yaml").read_text())
    data["budget"] = {"rbar_max": 6.25}                        # a1 ε / 2: the held loop settles above ε
    path = tmp_path / "fast_full_budget.yaml"
    path.write_text(yaml.safe_dump(data))
    r = gaas("simulate", str(path))
    assert r.returncode == 2 and "cannot be governed soundly at the step h = 0.01 s" in r.stderr, r.stderr
    r = gaas("launch", str(path), "--duration", "0.1")          # refused before any node starts
    assert r.returncode == 2 and "cannot be governed soundly at the step h = 0.01 s" in r.stderr, r.stderr
    assert "started" not in r.stdout, r.stdout
    assert gaas("simulate", str(DATA / "fast_plant.yaml")).returncode == 0


@pytest.mark.slow
def test_the_measured_margin_out_of_step_is_refused_with_exit_2():
    """V_g is measured at the steps: the measured margin needs sampled offline and lockstep live."""
    sc = str(DATA / "fast_plant.yaml")
    r = gaas("simulate", sc, "--mode", "continuous")
    assert r.returncode == 2 and "'measured' needs simulation.mode 'sampled'" in r.stderr, r.stderr
    r = gaas("launch", sc, "--mode", "realtime", "--duration", "0.1")          # before any node starts
    assert r.returncode == 2 and "'measured' needs mode 'lockstep'" in r.stderr and "started" not in r.stdout
    assert "Traceback" not in r.stderr
    r = gaas("launch", sc, "--mode", "realtime", "--duration", "0.1", "--governor-margin", "apriori")
    assert r.returncode == 0, r.stdout + r.stderr


def test_verify_says_when_the_concrete_system_has_an_invariant_zero_at_zero():
    r = gaas("verify", str(CONFIG / "examples" / "zero_at_zero.yaml"), "--json")
    out = json.loads(r.stdout)
    assert out["invariant_zero_at_zero"] is True
    assert any("invariant zero at zero" in n for n in out["verification"]["notes"])
    r = gaas("verify", str(CONFIG / "case_study_1.yaml"), "--json")
    assert json.loads(r.stdout)["invariant_zero_at_zero"] is False


@pytest.mark.slow
def test_max_step_h_star_is_its_trade_off_entry():
    """The trade-off entries are the same computation (tolerance, scan) as h_star: the entry for the chosen f is
    h_star, and the entry for f = 0.25 is what `--jump-fraction 0.25` reports as h_star."""
    runs = {}
    for f in ("0.5", "0.25"):
        r = gaas("max-step", str(CONFIG / "case_study_1.yaml"), "--json", "--jump-fraction", f)
        assert r.returncode == 0, r.stderr
        runs[float(f)] = json.loads(r.stdout)
    trade = {e["jump_fraction"]: e["h_star"] for e in runs[0.5]["trade_off"]}
    assert trade[0.5] == runs[0.5]["h_star"] and trade[0.25] == runs[0.25]["h_star"]
