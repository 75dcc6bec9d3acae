"""Every third-party import of the package and of its launch files is declared: in setup.py's
install_requires (pip) and as an <exec_depend> of package.xml (rosdep), except that ROS packages (rclpy,
messages, launch) come from /opt/ros or the pinned wheels and so are in package.xml only.

An import the table below does not know fails the test: add it here, to setup.py and to package.xml.
"""

from __future__ import annotations

import ast
import xml.etree.ElementTree as ET

import yaml

import importgraph as g
from paths import ROOT

PKG = ROOT / "gaas_ros"

# import name → (pip distribution or None for a ROS package, rosdep key)
KNOWN = {
    "numpy": ("numpy", "python3-numpy"),
    "scipy": ("scipy", "python3-scipy"),
    "cvxpy": ("cvxpy", "python3-cvxpy-pip"),
    "yaml": ("pyyaml", "python3-yaml"),
    "matplotlib": ("matplotlib", "python3-matplotlib"),
    "mcap": ("mcap", "python3-mcap-pip"),
    "zstandard": ("zstandard", "python3-zstandard"),
    "mujoco": ("mujoco", "python3-mujoco-pip"),
    "rclpy": (None, "rclpy"),
    "builtin_interfaces": (None, "builtin_interfaces"),
    "rcl_interfaces": (None, "rcl_interfaces"),
    "lifecycle_msgs": (None, "lifecycle_msgs"),
    "std_msgs": (None, "std_msgs"),
    "sensor_msgs": (None, "sensor_msgs"),
    "diagnostic_msgs": (None, "diagnostic_msgs"),
    "rosgraph_msgs": (None, "rosgraph_msgs"),
    "launch": (None, "launch"),                          # the launch file (ros2 launch), not the nodes
    "launch_ros": (None, "launch_ros"),
    "ament_index_python": (None, "ament_index_python"),
}
# Needed at run time without an import statement of ours: mcap imports zstandard only if it is
# installed, and the recorder writes zstd chunks; the nodes become lifecycle nodes (lifecycle_msgs).
RUNTIME_WITHOUT_IMPORT = {"zstandard", "lifecycle_msgs"}
# Keys of ros/rosdistro rosdep/python.yaml; any other non-ROS key must be defined in gaas_ros/rosdep.yaml.
ROSDISTRO_KEYS = {"python3-numpy", "python3-scipy", "python3-yaml", "python3-matplotlib", "python3-cvxpy-pip",
                  "python3-mujoco-pip"}


def install_requires() -> set[str]:
    tree = ast.parse((PKG / "setup.py").read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.keyword) and node.arg == "install_requires":
            return {ast.literal_eval(e).split("[")[0].split("=")[0].split(">")[0].split("<")[0].strip().lower()
                    for e in node.value.elts}
    raise AssertionError("setup.py has no install_requires")


def exec_depend_list() -> list[str]:
    root = ET.parse(PKG / "package.xml").getroot()
    return [e.text.strip() for tag in ("exec_depend", "depend") for e in root.iter(tag)]


def exec_depends() -> set[str]:
    return set(exec_depend_list())


def launch_file_imports() -> dict[str, list[str]]:
    """Top-level third-party names the launch files import → where."""
    import sys

    out: dict[str, list[str]] = {}
    for path in sorted((PKG / "launch").glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                     [node.module] if isinstance(node, ast.ImportFrom) and node.module and not node.level else [])
            for top in {n.split(".")[0] for n in names} - {"gaas_ros", "__future__"} - set(sys.stdlib_module_names):
                out.setdefault(top, []).append(f"{path.name}:{node.lineno}")
    return out


def needed() -> set[str]:
    return set(g.third_party()) | set(launch_file_imports()) | RUNTIME_WITHOUT_IMPORT


def test_every_third_party_import_is_known_here() -> None:
    found = {**launch_file_imports(), **g.third_party()}
    unknown = {name: where for name, where in found.items() if name not in KNOWN}
    assert not unknown, f"imports with no declared dependency (add them to KNOWN, setup.py, package.xml): {unknown}"
    assert {"numpy", "cvxpy", "mcap", "rclpy", "yaml", "launch", "launch_ros"} <= set(found)  # found by the readers


def test_pip_dependencies_are_in_setup_py_and_ros_ones_are_not() -> None:
    requires = install_requires()
    missing = sorted(KNOWN[n][0] for n in needed() if KNOWN[n][0] and KNOWN[n][0] not in requires)
    assert not missing, f"not in setup.py install_requires: {missing}"
    ros = sorted(n for n in needed() if KNOWN[n][0] is None and n.lower() in requires)
    assert not ros, f"ROS packages must not be pip requirements of the package: {ros}"


def test_every_dependency_is_an_exec_depend_of_package_xml() -> None:
    declared = exec_depends()
    missing = sorted(KNOWN[n][1] for n in needed() if KNOWN[n][1] not in declared)
    assert not missing, f"not an <exec_depend> of package.xml: {missing}"
    listed = exec_depend_list()
    assert len(listed) == len(set(listed)), f"listed twice in package.xml: {sorted({d for d in listed if listed.count(d) > 1})}"


def test_keys_rosdistro_lacks_are_defined_in_the_package_rosdep_file() -> None:
    defined = yaml.safe_load((PKG / "rosdep.yaml").read_text())
    for name in needed():
        pip, key = KNOWN[name]
        if pip is None or key in ROSDISTRO_KEYS:
            continue
        assert key in defined, f"{key}: not in rosdistro and not defined in gaas_ros/rosdep.yaml"
        rule = defined[key]["ubuntu"]
        packages = rule["pip"]["packages"] if isinstance(rule, dict) else rule
        assert packages, key
        if isinstance(rule, dict):
            assert packages == [pip], f"{key}: installs {packages}, the import needs {pip}"
