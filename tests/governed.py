"""Scenarios the governor tests build (offline in tests/core, live in tests/ros)."""

import yaml

from paths import CONFIG


def slope_change_scenario(tmp_path, slope_after=-0.04, fraction=1.0):
    """Step commands, then (mid-step, at t = 10.05) a ramp for 10 s: the review's case where a mode change
    without a jump inside a step kept the old release ramp and ‖dû/dt‖ exceeded the rate bound."""
    base = yaml.safe_load((CONFIG / "step_commands.yaml").read_text())
    base["controller"] = {"type": "profile", "knots": [
        {"t": 0, "u": [0.0]}, {"t": 5, "u": [0.0]}, {"t": 5, "u": [-1.0]}, {"t": 10.05, "u": [-1.0]},
        {"t": 20.05, "u": [-1.0 + slope_after * 10]}]}
    base["abstract_bounds"] = {"xhat_max": 60.0, "uhat_max": 2.5}
    base["initial"] = {"x": [40.0, 0.0], "xhat": [40.1]}
    base["governor"] = {"policy": "spread", "margin": "apriori", "jump_fraction": fraction}
    base["simulation"] = {"duration": 60, "mode": "sampled", "step": 0.1}
    path = tmp_path / "slope_change.yaml"
    path.write_text(yaml.safe_dump(base))
    return path
