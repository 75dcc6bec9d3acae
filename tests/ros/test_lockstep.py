"""Live lockstep runs through the three real nodes equal the offline sampled simulation."""

from __future__ import annotations

import numpy as np
import pytest

from gaas_ros.bag.tools import loaded
from gaas_ros.core.scenario import load_scenario

from paths import CONFIG
from reference import assert_equal_trajectories, assert_same_counts, launch, offline


@pytest.mark.slow
def test_case_study_1_live_equals_offline_and_every_jump_passes(tmp_path):
    path = CONFIG / "case_study_1.yaml"
    r, bag = launch(tmp_path, path)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "jumps checked / passed / failed  3 / 3 / 0 (measured failures: 0)" in r.stdout
    assert "within ε" in r.stdout
    sc = load_scenario(path)
    rec = loaded(str(bag))
    off = offline(path, sc.simulation.step, sc.simulation.duration)
    assert_equal_trajectories(rec, off)
    assert_same_counts(r.stdout, off)
    assert rec["output_error"].max() <= 0.5
    assert len(rec["jumps"]) == 3 and not rec["failed_jumps"]
    np.testing.assert_allclose(rec["jumps"], [j.t for j in off.jumps], atol=1e-9)


@pytest.mark.load
def test_case_study_2_gaas_and_baseline_live(tmp_path):
    path = CONFIG / "case_study_2.yaml"
    sc = load_scenario(path)
    results = {}
    for method in ("gaas", "baseline"):
        d = tmp_path / method
        d.mkdir()
        r, bag = launch(d, path, "--method", method)
        assert r.returncode == 0, r.stdout + r.stderr
        rec = loaded(str(bag))
        assert rec["meta"]["method"] == method
        off = offline(path, sc.simulation.step, sc.simulation.duration, method)
        assert_equal_trajectories(rec, off)
        assert_same_counts(r.stdout, off)
        results[method] = (r, bag, rec)
    assert results["gaas"][2]["output_error"].max() <= 0.5
    assert results["baseline"][2]["output_error"].max() > 0.5
    assert "EXCEEDS ε" in results["baseline"][0].stdout
    # The baseline's violation is on /diagnostics as ERROR statuses with the numbers.
    from gaas_ros.bag.reader import records
    errors = [st for rec in records(results["baseline"][1], ["/diagnostics"]) for st in rec.message().status
              if st.level[0] == 2]
    assert any("V_g = " in st.message and "> ε = 0.5" in st.message for st in errors)
    assert not [st for rec in records(results["gaas"][1], ["/diagnostics"]) for st in rec.message().status
                if st.level[0] == 2]
