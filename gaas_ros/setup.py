from glob import glob

from setuptools import find_packages, setup

package_name = "gaas_ros"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test", "tests"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml") + glob("config/*.json") + glob("config/*.xml")),
        ("share/" + package_name + "/config/examples", glob("config/examples/*.yaml")),
        ("share/" + package_name + "/config/models", glob("config/models/*.xml")),    # MJCF of the MuJoCo plants
        ("share/" + package_name + "/launch", glob("launch/*.py")),
    ],
    # rclpy and the message packages come from ROS (a real install) or the pinned wheels
    # (requirements.txt); they are deliberately not pip requirements of the package.
    # clarabel and scs are the SDP solvers cvxpy is asked for by name; zstandard compresses the MCAP chunks;
    # mujoco steps the MuJoCo plant (plant: {type: mujoco}) and linearizes its models (gaas linearize).
    install_requires=["setuptools", "numpy", "scipy", "cvxpy", "clarabel", "scs", "pyyaml", "matplotlib",
                      "mcap", "zstandard", "mujoco"],
    zip_safe=True,
    maintainer="gaas_ros developers",
    maintainer_email="gaas_ros@example.invalid",
    description="Hierarchical control under general approximate alternating simulation relations (gAAS).",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "gaas = gaas_ros.cli:main",
            "abstract_planner = gaas_ros.entry:abstract_planner",
            "interface = gaas_ros.entry:interface",
            "plant_simulator = gaas_ros.entry:plant_simulator",
            "recorder = gaas_ros.entry:recorder",
        ],
    },
)
