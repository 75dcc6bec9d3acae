"""ROS 2 nodes: message conversion, QoS, time handling. Holds no math of its own (core does)."""
