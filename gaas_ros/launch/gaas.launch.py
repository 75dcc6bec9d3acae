"""ros2 launch gaas_ros gaas.launch.py [scenario:=FILE] [mode:=lockstep|realtime] [record:=FILE.mcap] …

The run `gaas launch` makes, for a ROS 2 install: the same options (`--show-args` lists them with their
descriptions), the same nodes with the same parameters and the same recorded topics, all from
gaas_ros/run_description.py. The nodes are managed (lifecycle) nodes with autostart; each finds the
run's certificate in the shared cache (one synthesis per scenario) and verifies it. The launch ends
when the three nodes of the loop have exited (each does when the run completes), or at once when the
plant fails; the recorder is then stopped with SIGINT and finalizes its file. Ctrl-C at any moment, start-up
included, ends every process by itself with 0 (the prefix: ros/stopping.py).
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, OpaqueFunction, RegisterEventHandler, SetEnvironmentVariable
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from gaas_ros.ros.stopping import LAUNCH_PREFIX
from gaas_ros.run_description import LOOP, OPTIONS, namespace, parameters, recorder_arguments


def _nodes(context):
    values = {o.name: LaunchConfiguration(o.name).perform(context) for o in OPTIONS}
    ns = namespace(values) or None
    params = parameters(values)
    actions = []
    record = recorder_arguments(values)
    if record:
        os.makedirs(os.path.dirname(os.path.abspath(values["record"])), exist_ok=True)
        actions.append(Node(package="gaas_ros", executable="recorder", name="recorder", namespace=ns,
                            output="screen", arguments=record, prefix=LAUNCH_PREFIX, exec_name="recorder"))
    # prefix: each process starts with SIGINT/SIGTERM blocked until its handlers are in (ros/stopping.py), so
    # a Ctrl-C during the interpreter's start-up only asks it to stop; exec_name keeps launch's label (not "env")
    loop = [Node(package="gaas_ros", executable=name, name=name, namespace=ns, output="screen",
                 parameters=[params[name]], prefix=LAUNCH_PREFIX, exec_name=name) for name in LOOP]
    exited = set()

    def on_exit(event, _context):
        exited.add(id(event.action))
        if event.returncode != 0 or len(exited) == len(loop):     # a failure, or the run is over
            return [EmitEvent(event=Shutdown(reason=f"{event.action.name} exited with {event.returncode}"))]
        return None

    for node in loop:
        actions += [node, RegisterEventHandler(OnProcessExit(target_action=node, on_exit=on_exit))]
    return actions


def generate_launch_description():
    default = os.path.join(get_package_share_directory("gaas_ros"), "config", "case_study_1.yaml")
    return LaunchDescription([
        SetEnvironmentVariable("ROS_AUTOMATIC_DISCOVERY_RANGE",
                               os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")),
        *[DeclareLaunchArgument(o.name, default_value=o.default or (default if o.name == "scenario" else ""),
                                description=o.help()) for o in OPTIONS],
        OpaqueFunction(function=_nodes),
    ])
