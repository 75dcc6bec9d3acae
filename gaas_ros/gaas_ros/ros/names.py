"""Names of a run: the node processes and the topics (relative: a namespace pushed
on the nodes applies) with their types. Only strings: the launch file and the entry points import it."""

ABSTRACT_STATE, ABSTRACT_INPUT, ABSTRACT_JUMPS = "abstract/state", "abstract/input", "abstract/jumps"
PLANT_STATE, PLANT_INPUT = "plant/state", "plant/input"
SIM_FUNCTION, OUTPUT_ERROR = "interface/simulation_function", "interface/output_error"
MODEL_MISMATCH = "interface/model_mismatch"   # with a declared disturbance only (docs/robustness.md, (R6))
DIAGNOSTICS, CLOCK = "/diagnostics", "/clock"

TYPES = {
    ABSTRACT_STATE: "sensor_msgs/msg/JointState", ABSTRACT_INPUT: "sensor_msgs/msg/JointState",
    ABSTRACT_JUMPS: "sensor_msgs/msg/JointState", PLANT_STATE: "sensor_msgs/msg/JointState",
    PLANT_INPUT: "sensor_msgs/msg/JointState", SIM_FUNCTION: "std_msgs/msg/Float64",
    OUTPUT_ERROR: "std_msgs/msg/Float64", MODEL_MISMATCH: "std_msgs/msg/Float64", DIAGNOSTICS: "diagnostic_msgs/msg/DiagnosticArray",
    CLOCK: "rosgraph_msgs/msg/Clock",
}

NODES = ("abstract_planner", "interface", "plant_simulator", "recorder")     # their mains: entry.py
LOOP = NODES[:3]                                                             # the three nodes of the loop


def node_of(endpoint) -> str:
    """The fully qualified name of the node of a graph endpoint (rclpy's TopicEndpointInfo): /ns/name."""
    return f"{endpoint.node_namespace.rstrip('/')}/{endpoint.node_name}"
