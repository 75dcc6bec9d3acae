"""`gaas launch --json`: the summary as one JSON object on stdout (the nodes' output goes to stderr)."""

from __future__ import annotations

import json

from paths import CONFIG
from rosproc import gaas, unique_domain


def test_launch_json_is_one_object_with_the_run(tmp_path):
    bag = tmp_path / "run.mcap"
    r = gaas(["launch", str(CONFIG / "case_study_1.yaml"), "--duration", "1", "--json", "--record", str(bag)],
             unique_domain())
    assert r.returncode == 0, r.stdout + r.stderr
    out = json.loads(r.stdout)                      # the whole of stdout is one object: no node line in it
    assert out["exit_status"] == 0 and out["mode"] == "lockstep" and len(out["certificate_id"]) == 16
    s = out["interface"]
    assert s["steps"] == 11 and s["jumps_failed"] == 0 and s["max_output_error"] <= s["epsilon"]
    recorded = out["published"]["recorder"]
    for node in ("abstract_planner", "interface", "plant_simulator"):
        for topic, n in out["published"][node].items():
            if topic != "/parameter_events" and topic != "/diagnostics":
                assert recorded[topic] == n, (node, topic)
    assert "(none lost)" in out["recorded_published"]
    assert "[interface]" in r.stderr                # the nodes' output went to stderr
