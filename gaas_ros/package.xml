<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>gaas_ros</name>
  <version>0.1.0</version>
  <description>Hierarchical control under general approximate alternating simulation relations (gAAS):
    certificate synthesis and verification, abstract planner, interface and plant nodes, MCAP recording.</description>
  <maintainer email="gaas_ros@example.invalid">gaas_ros developers</maintainer>
  <license>Apache-2.0</license>

  <!-- ROS 2 (from /opt/ros on a real install) -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <!-- the launch file (ros2 launch gaas_ros gaas.launch.py) -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <!-- Python: keys of rosdistro's rosdep/python.yaml -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-cvxpy-pip</exec_depend>  <!-- pip: cvxpy, with its solvers clarabel and scs -->
  <exec_depend>python3-mujoco-pip</exec_depend>  <!-- pip: mujoco (the MuJoCo plant, gaas linearize); no apt package -->
  <!-- Python: no rosdistro key; defined in rosdep.yaml next to this file (see README) -->
  <exec_depend>python3-mcap-pip</exec_depend>
  <exec_depend>python3-zstandard</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
