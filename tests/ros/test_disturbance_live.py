"""A declared disturbance live: the plant applies the signal as `gaas simulate --mode sampled` does, the interface's
assumption monitor counts what the offline one counts, publishes the realized mismatch on
interface/model_mismatch, and --fail-on-violation says the guarantee is void (docs/robustness.md)."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
import yaml

from gaas_ros.bag.reader import records
from gaas_ros.bag.tools import loaded

from paths import ROOT
from rosproc import gaas, unique_domain
from reference import assert_equal_trajectories, assert_same_counts, launch, offline

CASE1 = yaml.safe_load((ROOT / "gaas_ros" / "config" / "case_study_1.yaml").read_text())


def scenario(tmp_path, signal: dict, bound: float = 0.01):
    data = {**CASE1, "disturbance": {"bound": bound, "signal": signal},
            "simulation": {**CASE1["simulation"], "duration": 30.0}}
    path = tmp_path / "disturbed.yaml"
    path.write_text(yaml.safe_dump(data))
    return path



@pytest.mark.parametrize("signal, void", [
    ({"type": "random", "seed": 3, "period": 0.5, "scale": 0.999}, False),
    ({"type": "sinusoid", "amplitude": [0.007, 0.007], "frequency": 0.05, "scale": 0.999}, False),
    ({"type": "random", "seed": 3, "period": 0.5, "scale": 3.0}, True),
    ({"type": "worst_case", "scale": 0.999}, False),     # the plant reads x̂_k, û_k for w_k (docs/robustness.md)
    ({"type": "worst_case", "scale": 3.0}, True),
])
def test_live_lockstep_counts_the_mismatch_as_offline(tmp_path, signal, void):
    path = scenario(tmp_path, signal)
    r, bag = launch(tmp_path, path, "--fail-on-violation")
    off = offline(path, saturate=True)
    s = off.monitor
    assert (s["mismatch_steps"] > 0) is void and (s["mismatch_first_t"] is not None) is void
    assert r.returncode == (1 if void else 0), r.stdout + r.stderr
    assert_same_counts(r.stdout, off)
    live = int(re.search(r"mismatch beyond w̄ at steps\s+(\d+)", r.stdout).group(1))
    assert live == s["mismatch_steps"]
    assert ("guarantee void from t = 0.1" in r.stdout) is void
    if void:
        assert "--fail-on-violation: guarantee void from t = 0.1" in r.stderr
    rec = loaded(str(bag))
    assert_equal_trajectories(rec, off)
    # the realized mismatch of every step, recorded, equals the offline monitor's (docs/robustness.md, (R6))
    np.testing.assert_allclose(rec["mismatch"][1:], off.assumption[:, 3], rtol=1e-6, atol=1e-12)
    assert float(np.nanmax(rec["mismatch"])) == pytest.approx(s["max_mismatch"], rel=1e-6)
    statuses = [st for m in records(bag, ["/diagnostics"]) for st in m.message().status
                if st.name == "gaas_ros: interface relation"]
    # the Foxglove layout's mismatch panel plots interface/model_mismatch.data beside the w_bar the interface reports
    assert {float(kv.value) for st in statuses for kv in st.values if kv.key == "w_bar"} == {0.01}
    layout = json.loads((ROOT / "gaas_ros" / "config" / "foxglove_layout.json").read_text())
    assert [p["value"].split(".")[0] for p in layout["configById"]["Plot!mismatch"]["paths"]] == [
        "/interface/model_mismatch", "/diagnostics"]
    if void:
        errors = [st.message for st in statuses if st.level[0] == 2]
        assert any("mismatch beyond w̄ = 0.01 at step 1" in e for e in errors)


def test_disturbance_scale_pushes_a_live_run_past_the_bound(tmp_path):
    path = scenario(tmp_path, {"type": "random", "seed": 3, "period": 0.5, "scale": 0.999})
    r, _ = launch(tmp_path, path, "--disturbance-scale", "3.003003003003003", "--fail-on-violation")
    assert r.returncode == 1 and "guarantee void from t = 0.1" in r.stdout, r.stdout + r.stderr
    scaled = scenario(tmp_path, {"type": "random", "seed": 3, "period": 0.5, "scale": 3.0})
    live = int(re.search(r"mismatch beyond w̄ at steps\s+(\d+)", r.stdout).group(1))
    assert live == offline(scaled, saturate=True).monitor["mismatch_steps"]


def test_a_worst_case_signal_runs_live_with_the_gaas_interface_only(tmp_path):
    path = scenario(tmp_path, {"type": "worst_case"})
    r = gaas(["launch", str(path), "--method", "baseline", "--quiet"], unique_domain())
    assert r.returncode == 2, r.stdout + r.stderr
    assert "disturbance.signal worst_case runs live with --method gaas only" in r.stderr


@pytest.mark.parametrize("scale, void", [(0.999, False), (3.0, True)])
def test_realtime_steps_are_tested_under_the_input_the_plant_held(tmp_path, scale, void):
    """Realtime: plant/state's effort carries the u held over the step, so every step is tested as in lockstep
    (which input arrived in time is not known to the interface)."""
    path = scenario(tmp_path, {"type": "random", "seed": 3, "period": 0.5, "scale": scale})
    r, bag = launch(tmp_path, path, "--mode", "realtime", "--duration", "5")
    assert r.returncode == 0, r.stdout + r.stderr
    live = int(re.search(r"mismatch beyond w̄ at steps\s+(\d+)", r.stdout).group(1))
    rec = loaded(str(bag))
    tested = rec["mismatch"][np.isfinite(rec["mismatch"])]
    assert tested.size >= 25, tested.size      # of 50 steps (the first has none before it; realtime is best-effort)
    if void:
        assert live > 0 and "guarantee void from t = " in r.stdout, r.stdout
        assert tested.max() > 0.01
    else:
        assert live == 0 and "verdict                          within ε" in r.stdout, r.stdout
        assert 0.5 * 0.01 < tested.max() <= 0.01 * (1 + 1e-6)
