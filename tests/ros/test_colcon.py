"""`colcon build` in ros_ws/ gives a normal ament_python install tree."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

from paths import ROOT


def test_colcon_build_installs_executables_index_and_data(tmp_path):
    colcon = shutil.which("colcon") or str(Path(sys.prefix) / "bin" / "colcon")
    r = subprocess.run([colcon, "--log-base", str(tmp_path / "log"), "build", "--build-base", str(tmp_path / "build"),
                        "--install-base", str(tmp_path / "install")], cwd=ROOT / "ros_ws", capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    pkg = tmp_path / "install" / "gaas_ros"
    lib = pkg / "lib" / "gaas_ros"
    assert {"abstract_planner", "interface", "plant_simulator", "recorder", "gaas"} <= {p.name for p in lib.iterdir()}
    assert (pkg / "share" / "ament_index" / "resource_index" / "packages" / "gaas_ros").is_file()
    assert (pkg / "share" / "gaas_ros" / "package.xml").is_file()
    assert (pkg / "share" / "gaas_ros" / "config" / "case_study_1.yaml").is_file()
    assert (pkg / "share" / "gaas_ros" / "config" / "examples" / "two_mass.yaml").is_file()
    assert (pkg / "share" / "gaas_ros" / "launch" / "gaas.launch.py").is_file()
    # the installed executable runs from the install tree (what `ros2 run gaas_ros gaas` does)
    site = next((pkg / "lib").glob("python3*/site-packages"))
    env = dict(os.environ, PYTHONPATH=str(site), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    v = subprocess.run([str(lib / "gaas"), "verify", str(pkg / "share" / "gaas_ros" / "config" / "case_study_1.yaml")],
                       capture_output=True, text=True, env=env, cwd=tmp_path, timeout=300)
    assert v.returncode == 0 and "verdict: PASS" in v.stdout, v.stderr
    # a MuJoCo scenario finds its installed MJCF model (config/models, named relative to the scenario)
    cartpole = pkg / "share" / "gaas_ros" / "config" / "examples" / "cartpole.yaml"
    assert (pkg / "share" / "gaas_ros" / "config" / "models" / "cartpole.xml").is_file()
    v = subprocess.run([str(lib / "gaas"), "verify", str(cartpole)], capture_output=True, text=True, env=env,
                       cwd=tmp_path, timeout=300)
    assert v.returncode == 0 and "verdict: PASS" in v.stdout, v.stdout + v.stderr
