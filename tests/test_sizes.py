"""The ROS half stays a house of small rooms: no class over 200 lines in gaas_ros/ros or the launcher layer, no
module called common, and in the launcher layer no function over 60 lines or above McCabe complexity 15."""

import ast
import subprocess
import sys
from pathlib import Path

from paths import ROOT

PACKAGE = ROOT / "gaas_ros" / "gaas_ros"
LAUNCHER = [PACKAGE / f"{m}.py" for m in ("launcher", "process_group", "run_plan", "run_observer", "run_summary",
                                          "run_description", "entry")]
ROS = sorted((PACKAGE / "ros").rglob("*.py"))


def spans(path: Path, kinds: tuple[type, ...]) -> list[tuple[str, int]]:
    return [(f"{path.relative_to(ROOT)}:{n.lineno} {n.name}", n.end_lineno - n.lineno + 1)
            for n in ast.walk(ast.parse(path.read_text())) if isinstance(n, kinds)]


def test_no_class_over_200_lines_and_no_module_called_common():
    assert [p for p in PACKAGE.rglob("common.py")] == []
    big = [(name, n) for p in ROS + LAUNCHER for name, n in spans(p, (ast.ClassDef,)) if n > 200]
    assert big == []


def test_the_launcher_layer_has_no_long_or_tangled_function():
    long = [(name, n) for p in LAUNCHER for name, n in spans(p, (ast.FunctionDef,)) if n > 60]
    assert long == []
    ruff = Path(sys.executable).parent / "ruff"
    r = subprocess.run([str(ruff), "check", "--no-cache", "--select", "C901", "--config",
                        "lint.mccabe.max-complexity = 15", *map(str, LAUNCHER)], cwd=ROOT, capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
