"""One description of a run for both front ends: `gaas launch` (launcher.py) and `ros2 launch gaas_ros
gaas.launch.py`. The node set, the recorded topics, who publishes what, every run option with its
description, and the parameters and arguments each node gets from the options.

Only strings and the standard library: the launch file imports it on a plain ROS 2 install.
"""

from __future__ import annotations

from dataclasses import dataclass

from .ros.names import (ABSTRACT_INPUT, ABSTRACT_JUMPS, ABSTRACT_STATE, CLOCK, DIAGNOSTICS, MODEL_MISMATCH, NODES,
                        OUTPUT_ERROR, PLANT_INPUT, PLANT_STATE, SIM_FUNCTION, TYPES)

LOOP = ("abstract_planner", "interface", "plant_simulator")      # the three nodes of the loop
PUBLISHES = {"abstract_planner": (ABSTRACT_STATE, ABSTRACT_INPUT, ABSTRACT_JUMPS, DIAGNOSTICS),
             "interface": (PLANT_INPUT, SIM_FUNCTION, OUTPUT_ERROR, MODEL_MISMATCH, DIAGNOSTICS),
             "plant_simulator": (PLANT_STATE, CLOCK, DIAGNOSTICS)}
RECORDED = [f"{topic}:{TYPES[topic]}" for topic in TYPES]      # every topic of the loop (/clock: lockstep only)
RECORDER_LAST = PLANT_STATE     # the recorder subscribes to it last: the plant starts once it has all readers

assert set(NODES) == {*LOOP, "recorder"} and {t for ts in PUBLISHES.values() for t in ts} == set(TYPES)


@dataclass(frozen=True)
class Option:
    name: str                   # launch argument; `gaas launch --name` with '-' for '_'
    default: str                # as a launch argument ("" : the scenario's value, or off)
    description: str
    nodes: tuple[str, ...]      # nodes that get it as a parameter of the same name (none: used otherwise)
    kind: type = str            # the parameter's type


OPTIONS = (
    Option("scenario", "", "scenario YAML file (the launch file's default: the package's case_study_1.yaml)", LOOP),
    Option("mode", "lockstep", "lockstep (deterministic, the plant owns /clock) | realtime (wall-clock timers)",
           LOOP),
    Option("method", "gaas", "interface: gaas | baseline (Girard & Pappas 2009, S = 0)", ("interface",)),
    Option("record", "", "record every topic to this MCAP file (empty: no recording)", ()),
    Option("duration", "", "run length [s] (empty: the scenario's simulation.duration)", LOOP, float),
    Option("step", "", "control step h [s] (empty: the scenario's simulation.step)", LOOP, float),
    Option("governor", "", "planner's jump governor: off | clip | spread (empty: the scenario's)", LOOP),
    Option("governor_margin", "", "governor margin: apriori | measured (empty: the scenario's)", LOOP),
    Option("governor_fraction", "", "governor jump fraction: auto | a number in [0, 1] (empty: the scenario's)",
           LOOP),
    Option("namespace", "", "push every node (and its relative topics) into this namespace", ()),
    Option("executor", "lean", "spin loop of every node: lean (one reused wait set) | standard (rclpy's "
           "SingleThreadedExecutor)", (*LOOP, "recorder")),
    Option("lookahead", "1", "lockstep: steps the planner computes ahead of the plant (0..10; 0: strictly in step)",
           ("abstract_planner",), int),
    Option("stale_timeout", "0.5", "realtime: age [s] after which a sample is stale", ("interface", "plant_simulator"),
           float),
    Option("foreign_publishers", "refuse", "refuse: a loop topic's samples are used only from the node that "
           "should publish them | accept: from any publisher (fault injection)", LOOP),
    Option("stale_policy", "hold", "realtime, stale abstract samples: hold (the last valid u) | zero (u = 0)",
           ("interface",)),
    Option("disturbance_scale", "", "multiplies the scenario's disturbance signal, e.g. 3 to push the run past w̄ "
           "on purpose (empty: the signal's own scale)", ("plant_simulator",), float),
)
OPTION_NAMES = tuple(o.name for o in OPTIONS)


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
