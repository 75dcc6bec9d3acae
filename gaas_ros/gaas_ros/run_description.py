"""One description of a run for both front ends: `gaas launch` (launcher.py) and `ros2 launch gaas_ros
gaas.launch.py`. The node set, the recorded topics, who publishes what, the run options
(ros/options.py: described once, with the nodes' own parameters) and the parameters and arguments each
node gets from them.

Only strings and the standard library: the launch file imports it on a plain ROS 2 install.
"""

from __future__ import annotations

from .ros.names import (ABSTRACT_INPUT, ABSTRACT_JUMPS, ABSTRACT_STATE, CLOCK, DIAGNOSTICS, LOOP, MODEL_MISMATCH,
                        NODES, OUTPUT_ERROR, PLANT_INPUT, PLANT_STATE, SIM_FUNCTION, TYPES)
from .ros.options import OPTION_NAMES, OPTIONS, Option  # noqa: F401  (the run options, described in ros/options.py)

PUBLISHES = {"abstract_planner": (ABSTRACT_STATE, ABSTRACT_INPUT, ABSTRACT_JUMPS, DIAGNOSTICS),
             "interface": (PLANT_INPUT, SIM_FUNCTION, OUTPUT_ERROR, MODEL_MISMATCH, DIAGNOSTICS),
             "plant_simulator": (PLANT_STATE, CLOCK, DIAGNOSTICS)}
RECORDED = [f"{topic}:{TYPES[topic]}" for topic in TYPES]      # every topic of the loop (/clock: lockstep only)
RECORDER_LAST = PLANT_STATE     # the recorder subscribes to it last: the plant starts once it has all readers

assert set(NODES) == {*LOOP, "recorder"} and {t for ts in PUBLISHES.values() for t in ts} == set(TYPES)


def values_with_defaults(values: dict[str, object]) -> dict[str, str]:
    """Every option as a string (None, missing: its default)."""
    unknown = set(values) - set(OPTION_NAMES)
    if unknown:
        raise ValueError(f"unknown run options {sorted(unknown)}; expected some of {OPTION_NAMES}")
    out = {o.name: o.default for o in OPTIONS}
    out.update({k: "" if v is None else str(v) for k, v in values.items()})
    return out


def parameters(values: dict[str, object]) -> dict[str, dict[str, object]]:
    """The ROS parameters of each loop node for these run options (an empty value is left to the node:
    the scenario's)."""
    v = values_with_defaults(values)
    params: dict[str, dict[str, object]] = {n: {} for n in LOOP}
    for o in OPTIONS:
        if v[o.name] == "":
            continue
        for n in o.nodes:
            if n in params:
                params[n][o.name] = o.kind(v[o.name])
    # plant/state feeds the interface and the planner (their steps, or their t0), and the recorder
    params["plant_simulator"]["expected_subscribers"] = 2 + bool(v["record"])
    return params


def recorder_arguments(values: dict[str, object], scenario: str | None = None,
                       meta: dict[str, str] | None = None) -> list[str]:
    """The recorder's command line (before --ros-args); [] when nothing is recorded."""
    v = values_with_defaults(values)
    if not v["record"]:
        return []
    topics = [spec for spec in RECORDED if v["mode"] == "lockstep" or not spec.startswith(CLOCK + ":")]
    args = [*topics, "-o", v["record"], "--scenario", scenario or v["scenario"], "--expect", v["mode"],
            "--last", RECORDER_LAST, "--executor", v["executor"], "--reports", ",".join(LOOP)]
    for k, val in (meta or {}).items():
        args += ["--meta", f"{k}={val}"]
    return args


def namespace(values: dict[str, object]) -> str:
    """The namespace to push ('' or '/name')."""
    ns = values_with_defaults(values)["namespace"].strip("/")
    return f"/{ns}" if ns else ""
