"""Issue 24 with real nodes: the nodes declare their parameters from ros/options.py (a change of one Option
reaches `gaas launch`, the launch file and a node's ParameterDescriptor alike), and a node names the parameter
the user set when an override does not fit."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Callable

import pytest

from gaas_ros.cli import build_parser
from gaas_ros.launcher import Launch
from gaas_ros.ros.options import BY_NAME, of_node

from paths import CONFIG
from rosproc import shell_env, unique_domain
from test_launch_description import launch_file

CASE1 = str(CONFIG / "case_study_1.yaml")
NODES = ("abstract_planner", "interface", "plant_simulator")


def node_class(name: str) -> type:
    if name == "abstract_planner":
        from gaas_ros.ros.planner_node import AbstractPlanner as cls
    elif name == "interface":
        from gaas_ros.ros.interface_node import Interface as cls
    else:
        from gaas_ros.ros.plant_node import PlantSimulator as cls
    return cls


def built(name: str, args: list[str], look: Callable[[object], object]) -> object:
    """look(node) of node `name` built in this process with `args` after --ros-args (rclpy, its own domain)."""
    import rclpy

    rclpy.init(args=["node", "--ros-args", *args], domain_id=unique_domain())
    try:
        node = node_class(name)()
        try:
            return look(node)
        finally:
            node.destroy_node()
    finally:
        rclpy.try_shutdown()


def declared(name: str, args: list[str] | None = None) -> dict[str, tuple[object, object]]:
    """{parameter: (descriptor, value)} of node `name`."""
    return built(name, args or [], lambda node: {o.name: (node.describe_parameter(o.name),
                                                         node.get_parameter(o.name).value) for o in of_node(name)})


def test_one_change_of_an_option_reaches_gaas_launch_the_launch_file_and_the_node(monkeypatch):
    o = BY_NAME["stale_timeout"]
    for field, value in (("default", "0.25"), ("bounds", (0.01, 2.0)), ("description", "changed: seconds until stale")):
        monkeypatch.setitem(o.__dict__, field, value)        # a frozen dataclass: the same object everywhere
    launch = build_parser()._subparsers._group_actions[0].choices["launch"]
    flag = next(a for a in launch._actions if a.dest == "stale_timeout")
    assert flag.default == 0.25 and "changed: seconds until stale" in flag.help and "[0.01, 2]" in flag.help
    with pytest.raises(SystemExit):
        launch.parse_args([CASE1, "--stale-timeout", "3"])
    argument = next(d for d in launch_file(monkeypatch, {}).declared if d.args[0] == "stale_timeout")
    assert argument.kwargs["default_value"] == "0.25" and "changed: seconds until stale" in argument.kwargs["description"]
    assert "stale_timeout:=0.25" in Launch(CASE1).commands(CASE1)["interface"]
    desc, value = declared("interface")["stale_timeout"]
    r = desc.floating_point_range[0]
    assert value == 0.25 and desc.description == "changed: seconds until stale" and (r.from_value, r.to_value) == (0.01, 2.0)


@pytest.mark.parametrize("name", NODES)
def test_each_node_declares_its_parameters_as_described(name):
    from rcl_interfaces.msg import ParameterType

    kinds = {str: ParameterType.PARAMETER_STRING, float: ParameterType.PARAMETER_DOUBLE,
             int: ParameterType.PARAMETER_INTEGER, bool: ParameterType.PARAMETER_BOOL}
    for pname, (desc, value) in declared(name).items():
        o = BY_NAME[pname]
        assert (desc.type, desc.description, desc.read_only, desc.additional_constraints) == \
            (kinds[o.kind], o.description, True, o.allowed()), pname
        assert value == o.node_default, pname
        ranges = [(r.from_value, r.to_value) for r in (*desc.floating_point_range, *desc.integer_range)]
        assert ranges == ([o.bounds] if o.bounds and o.kind is not str else []), pname


def test_a_node_refuses_a_bad_parameter_naming_it():
    from gaas_ros.core.errors import GaasError

    with pytest.raises(GaasError, match=r"^parameter lookahead: 11 is outside \[0, 10\]$"):
        declared("abstract_planner", ["-p", "lookahead:=11"])
    with pytest.raises(GaasError, match=r"^parameter governor_fraction: 1.5 is outside \[0, 1\]$"):
        declared("interface", ["-p", "governor_fraction:=1.5"])
    # YAML reads `off` as false and `0.5` as a double: the node takes the words meant
    got = built("interface", ["-p", "governor:=off", "-p", "governor_fraction:=0.5"], lambda n: (n.policy, n.fraction))
    assert got == ("off", "0.5")


def test_a_node_process_names_the_parameter_in_a_governor_error():
    """`-p governor_margin:=measured` in realtime: the configure fails naming parameter governor_margin (it
    named the scenario key governor.margin); a plain ros2 run then exits 2."""
    domain = unique_domain()
    r = subprocess.run([str(Path(sys.executable).parent / "interface"), "--ros-args", "-p", f"scenario:={CASE1}",
                        "-p", "mode:=realtime", "-p", "governor_margin:=measured"], capture_output=True, text=True,
                       env=shell_env(domain), timeout=300)
    assert r.returncode == 2, r.stdout + r.stderr
    assert "parameter governor_margin: 'measured' needs mode 'lockstep'" in r.stderr
    assert "governor.margin" not in r.stderr
