"""Each gallery example live: the three nodes in lockstep keep ‖y − ŷ‖ ≤ ε, lose no message and equal the
offline sampled simulation to 1e-9."""

from __future__ import annotations

import pytest

from gaas_ros.bag.tools import loaded
from gaas_ros.core.scenario import load_scenario

from test_gallery import EXAMPLES, GALLERY
from reference import assert_equal_trajectories, launch, offline


@pytest.mark.parametrize("name", EXAMPLES)
def test_gallery_example_live_keeps_epsilon_and_equals_offline(tmp_path, name):
    path = GALLERY / f"{name}.yaml"
    sc = load_scenario(path)
    r, bag = launch(tmp_path, path)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "(within ε)" in r.stdout and "(none lost)" in r.stdout
    rec = loaded(str(bag))
    off = offline(path, sc.simulation.step, sc.simulation.duration)
    jumps = EXAMPLES[name] + off.summary()["releases"]
    assert f"jumps checked / passed / failed  {jumps} / {jumps} / 0 (measured failures: 0)" in r.stdout
    assert_equal_trajectories(rec, off)
    assert rec["output_error"].max() <= rec["V"].max() <= sc.problem.epsilon
    assert len(rec["jumps"]) == len(off.jumps) == jumps and not rec["failed_jumps"]
