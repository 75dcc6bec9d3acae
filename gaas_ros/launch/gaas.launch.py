"""ros2 launch gaas_ros gaas.launch.py scenario:=FILE [mode:=lockstep|realtime] [method:=gaas|baseline]
[record:=FILE.mcap]

The same three nodes (and the recorder) that `gaas launch` starts, for a full ROS 2 install.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, OpaqueFunction, RegisterEventHandler, SetEnvironmentVariable
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

RECORDED = ["abstract/state:sensor_msgs/msg/JointState", "abstract/input:sensor_msgs/msg/JointState",
            "abstract/jumps:sensor_msgs/msg/JointState", "plant/state:sensor_msgs/msg/JointState",
            "plant/input:sensor_msgs/msg/JointState", "interface/simulation_function:std_msgs/msg/Float64",
            "interface/output_error:std_msgs/msg/Float64", "/diagnostics:diagnostic_msgs/msg/DiagnosticArray",
            "/clock:rosgraph_msgs/msg/Clock"]


def _nodes(context):
    scenario = LaunchConfiguration("scenario").perform(context)
    mode = LaunchConfiguration("mode").perform(context)
    record = LaunchConfiguration("record").perform(context)
    lockstep = mode == "lockstep"
    common = {"scenario": scenario, "mode": mode, "use_sim_time": lockstep}
    nodes = []
    if record:
        nodes.append(Node(package="gaas_ros", executable="recorder", name="recorder", output="screen",
                          arguments=[*RECORDED, "-o", record, "--scenario", scenario, "--expect", mode]))
    nodes += [
        Node(package="gaas_ros", executable="interface", name="interface", output="screen",
             parameters=[{**common, "method": LaunchConfiguration("method").perform(context)}]),
        Node(package="gaas_ros", executable="abstract_planner", name="abstract_planner", output="screen",
             parameters=[common]),
    ]
    plant = Node(package="gaas_ros", executable="plant_simulator", name="plant_simulator", output="screen",
                 parameters=[{**common, "use_sim_time": False,
                              "expected_subscribers": 2 + int(bool(record))}])
    nodes.append(plant)
    nodes.append(RegisterEventHandler(OnProcessExit(target_action=plant, on_exit=[EmitEvent(event=Shutdown())])))
    return nodes


def generate_launch_description():
    default = os.path.join(get_package_share_directory("gaas_ros"), "config", "case_study_1.yaml")
    return LaunchDescription([
        SetEnvironmentVariable("ROS_AUTOMATIC_DISCOVERY_RANGE",
                               os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")),
        DeclareLaunchArgument("scenario", default_value=default),
        DeclareLaunchArgument("mode", default_value="lockstep"),
        DeclareLaunchArgument("method", default_value="gaas"),
        DeclareLaunchArgument("record", default_value=""),
        OpaqueFunction(function=_nodes),
    ])
