"""Console-script entry points of the node processes (`ros2 run gaas_ros NODE`, setup.py).

The signal handlers of ros/stopping.py are installed as this module is imported, before rclpy, numpy
or the scenario code: a signal during start-up then only asks the node to stop. What remains is the
interpreter's own start-up before this module runs (measured in docs/ros2.md).

A process that `gaas launch` started stops as on SIGTERM when the launcher dies, even by SIGKILL
(`stopping.follow_launcher`). This module starts the recorder (bag/) as well as the nodes (ros/), so it
sits above both, in the launcher's layer.
"""

from __future__ import annotations

import sys
from typing import Callable

from .ros import dds, stopping
from .ros.names import LOOP
from .ros.options import node_help

stopping.install()
stopping.follow_launcher()
dds.use_profile()     # before rclpy creates the participant: the lockstep lease (ros/dds.py)


def _main(name: str) -> Callable[[list[str] | None], int]:
    """The main function of node `name`, imported only now (after the signal handlers)."""
    if name == "abstract_planner":
        from .ros.planner_node import main
    elif name == "interface":
        from .ros.interface_node import main
    elif name == "plant_simulator":
        from .ros.plant_node import main
    elif name == "recorder":
        from .bag.recorder import main
    else:
        raise ValueError(f"no node {name!r}: abstract_planner, interface, plant_simulator or recorder")
    return main


def help_text(name: str) -> str:
    """`NODE --help`: a loop node's parameters (ros/options.py), the recorder's command line."""
    if name == "recorder":
        from .bag.recorder_args import parser

        return parser().format_help().rstrip()
    if name not in LOOP:
        raise ValueError(f"no node {name!r}: abstract_planner, interface, plant_simulator or recorder")
    return node_help(name)


def run_node(name: str, argv: list[str] | None = None) -> int:
    """Run node `name` (abstract_planner, interface, plant_simulator, recorder) with `argv` (program name
    first, as sys.argv; None: sys.argv); its exit code."""
    if stopping.STOP.is_set():                    # stopped while Python started: do not even begin
        return stopping.leave(0)
    args = sys.argv[1:] if argv is None else argv[1:]
    own = args[:args.index("--ros-args")] if "--ros-args" in args else args
    if "-h" in own or "--help" in own:             # its parameters, before rclpy or the node
        print(help_text(name))
        return 0
    main = _main(name)
    if stopping.STOP.is_set():                    # stopped during the imports: no DDS participant to make
        return stopping.leave(0)
    if name == "recorder":                        # its main takes the arguments without the program name
        return stopping.leave(main(None if argv is None else argv[1:]))
    return stopping.leave(main(argv))


def abstract_planner() -> int:
    return run_node("abstract_planner")


def interface() -> int:
    return run_node("interface")


def plant_simulator() -> int:
    return run_node("plant_simulator")


def recorder() -> int:
    return run_node("recorder")


if __name__ == "__main__":      # python -m gaas_ros.entry NODE [args]: what the launcher starts
    raise SystemExit(run_node(sys.argv[1], sys.argv[1:]))
