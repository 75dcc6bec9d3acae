# rosdep keys that rosdistro does not define (checked against ros/rosdistro rosdep/*.yaml).
# Use: echo "yaml file://$PWD/rosdep.yaml" | sudo tee /etc/ros/rosdep/sources.list.d/50-gaas_ros.list
#      rosdep update && rosdep install --from-paths . --ignore-src -y
python3-mcap-pip:
  debian:
    pip:
      packages: [mcap]
  fedora:
    pip:
      packages: [mcap]
  ubuntu:
    pip:
      packages: [mcap]
python3-zstandard:
  debian: [python3-zstandard]
  fedora: [python3-zstandard]
  ubuntu: [python3-zstandard]
