"""Issue 11 (4): one description of a run, two front ends. gaas.launch.py declares exactly the run options of
run_description.py, each with its description, and starts the nodes with the parameters `gaas launch` gives
them. The launch package is not installable here: the launch file runs against minimal stand-ins of the
`launch` / `launch_ros` classes it uses, which record what it asks for (launch_file(): also for
tests/ros/test_launch_file_live.py, which starts the nodes it describes)."""

from __future__ import annotations

import runpy
import sys
import types
from dataclasses import dataclass

import pytest

from gaas_ros.cli import build_parser
from gaas_ros.launcher import Launch
from gaas_ros.run_description import OPTIONS, OPTION_NAMES, RECORDED, parameters

from paths import ROOT

LAUNCH_FILE = ROOT / "gaas_ros" / "launch" / "gaas.launch.py"
REQUIRED = {"scenario", "mode", "method", "record", "duration", "step", "governor", "governor_margin",
            "governor_fraction", "namespace", "executor", "lookahead"}


class Recorded:
    def __init__(self, *args, **kwargs):
        self.args, self.kwargs = args, kwargs


def _stand_ins(monkeypatch, values: dict[str, str]):
    def module(name, **attrs):
        m = types.ModuleType(name)
        m.__dict__.update(attrs)
        monkeypatch.setitem(sys.modules, name, m)

    class LaunchConfiguration:
        def __init__(self, name):
            self.name = name

        def perform(self, _context):
            return values.get(self.name, next(o.default for o in OPTIONS if o.name == self.name))

    kinds = {k: type(k, (Recorded,), {}) for k in ("LaunchDescription", "DeclareLaunchArgument", "EmitEvent",
                                                  "OpaqueFunction", "RegisterEventHandler", "SetEnvironmentVariable",
                                                  "OnProcessExit", "Shutdown")}
    # launch_ros's Node is an ExecuteProcess, whose `name` is the process's name (the event handler uses it)
    kinds["Node"] = type("Node", (Recorded,), {"name": property(lambda self: self.kwargs["executable"])})
    module("launch", LaunchDescription=kinds["LaunchDescription"])
    module("launch.actions", **{k: kinds[k] for k in ("DeclareLaunchArgument", "EmitEvent", "OpaqueFunction",
                                                      "RegisterEventHandler", "SetEnvironmentVariable")})
    module("launch.event_handlers", OnProcessExit=kinds["OnProcessExit"])
    module("launch.events", Shutdown=kinds["Shutdown"])
    module("launch.substitutions", LaunchConfiguration=LaunchConfiguration)
    module("launch_ros")
    module("launch_ros.actions", Node=kinds["Node"])
    module("ament_index_python")
    module("ament_index_python.packages", get_package_share_directory=lambda _p: "/share/gaas_ros")
    return kinds


@dataclass
class LaunchFile:
    """What gaas.launch.py asks for, with the launch arguments `values` (stand-in objects, in its order)."""
    kinds: dict[str, type]          # the stand-in classes by name
    declared: list                  # DeclareLaunchArgument
    environment: dict[str, str]     # SetEnvironmentVariable: name → value
    actions: list                   # what its OpaqueFunction returns: Node and RegisterEventHandler
    nodes: dict[str, Recorded]      # Node by name, in the order they are started

    def on_exit(self, node) -> object | None:
        """The on_exit callback of the OnProcessExit handler registered for `node` (None: no handler)."""
        handlers = [a.args[0] for a in self.actions if isinstance(a, self.kinds["RegisterEventHandler"])]
        return next((h.kwargs["on_exit"] for h in handlers if h.kwargs["target_action"] is node), None)


def launch_file(monkeypatch, values: dict[str, str]) -> LaunchFile:
    kinds = _stand_ins(monkeypatch, values)
    ld = runpy.run_path(str(LAUNCH_FILE))["generate_launch_description"]()
    entities = ld.args[0]
    declared = [e for e in entities if isinstance(e, kinds["DeclareLaunchArgument"])]
    environment = {e.args[0]: e.args[1] for e in entities if isinstance(e, kinds["SetEnvironmentVariable"])}
    opaque = next(e for e in entities if isinstance(e, kinds["OpaqueFunction"]))
    actions = list(opaque.kwargs["function"](None))
    nodes = [a for a in actions if isinstance(a, kinds["Node"])]
    return LaunchFile(kinds, declared, environment, actions, {n.kwargs["name"]: n for n in nodes})


def _describe(monkeypatch, values):
    lf = launch_file(monkeypatch, values)
    return lf.declared, lf.nodes


def test_launch_arguments_are_the_run_options_each_with_its_description(monkeypatch):
    declared, _ = _describe(monkeypatch, {})
    assert [d.args[0] for d in declared] == list(OPTION_NAMES)
    assert REQUIRED <= set(OPTION_NAMES)
    for d, o in zip(declared, OPTIONS):
        assert d.kwargs["description"] == o.help() and o.description in o.help() and len(o.description) > 10
    assert declared[0].kwargs["default_value"] == "/share/gaas_ros/config/case_study_1.yaml"


def test_every_gaas_launch_option_is_a_launch_argument():
    launch = next(a for a in build_parser()._subparsers._group_actions[0].choices["launch"]._actions
                  if a.dest == "scenario").container
    dests = {a.dest for a in launch._actions} - {"help", "plot", "quiet", "json", "fail_on_violation"}
    assert dests <= set(OPTION_NAMES), dests - set(OPTION_NAMES)


@pytest.mark.parametrize("values", [
    {},
    {"mode": "realtime", "duration": "3", "step": "0.05", "record": "/tmp/x.mcap", "method": "baseline",
     "governor": "clip", "governor_margin": "measured", "governor_fraction": "0.5", "lookahead": "0",
     "executor": "standard", "namespace": "ns1", "stale_timeout": "0.3", "stale_policy": "zero"},
])
def test_the_launch_file_and_gaas_launch_give_the_nodes_the_same_parameters(monkeypatch, values):
    values = {"scenario": "/s.yaml", **values}
    _, nodes = _describe(monkeypatch, values)
    want = parameters(values)
    assert {n: nodes[n].kwargs["parameters"][0] for n in want} == want
    assert ("recorder" in nodes) == bool(values.get("record"))
    if "recorder" in nodes:
        args = nodes["recorder"].kwargs["arguments"]
        topics = [t for t in RECORDED if values.get("mode") != "realtime" or not t.startswith("/clock:")]
        assert args[:len(topics)] == topics and "--last" in args          # /clock: lockstep only
    assert {n.kwargs["namespace"] for n in nodes.values()} == {"/ns1" if "namespace" in values else None}
    # gaas launch: the same parameters on the command line (plus its ready_timeout)
    opts = {k: v for k, v in values.items() if k != "scenario"}
    launch = Launch("/s.yaml", opts)
    commands = launch.commands("/s.yaml")
    for name, params in want.items():
        given = dict(a.split(":=", 1) for a in commands[name][commands[name].index("--ros-args"):] if ":=" in a
                     and not a.startswith("__ns"))
        given.pop("ready_timeout", None)
        assert given == {k: str(v) for k, v in params.items()}, name
