"""The type check of the numerical core: mypy with the repository's mypy.ini (which checks gaas_ros/core
only) finds no error, and it checked every module of core/.

mypy keeps its incremental cache in .mypy_cache at the repository root (gitignored): a rerun checks only
what changed.
"""

from __future__ import annotations

import re
import subprocess
import sys

from paths import ROOT

CORE = ROOT / "gaas_ros" / "gaas_ros" / "core"


def test_core_type_checks() -> None:
    run = subprocess.run([sys.executable, "-m", "mypy", "--config-file", str(ROOT / "mypy.ini")],
                         cwd=ROOT, capture_output=True, text=True, timeout=600)
    report = run.stdout + run.stderr
    assert run.returncode == 0, f"mypy (mypy.ini) on gaas_ros/core exited {run.returncode}:\n{report}"
    checked = re.search(r"no issues found in (\d+) source files", report)
    assert checked, f"mypy printed no summary:\n{report}"
    modules = len(list(CORE.glob("*.py")))
    assert int(checked.group(1)) == modules, f"mypy checked {checked.group(1)} files, core/ has {modules}:\n{report}"
