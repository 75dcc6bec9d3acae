"""The tree passes ruff with the repository's ruff.toml (the pinned ruff, beside this interpreter)."""

import subprocess
import sys
from pathlib import Path

from paths import ROOT


def test_ruff_passes_on_the_package_the_benchmarks_and_the_tests():
    ruff = Path(sys.executable).parent / "ruff"
    r = subprocess.run([str(ruff), "check", "--no-cache", "--output-format", "concise", "gaas_ros", "bench", "tests"], cwd=ROOT,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, f"ruff check (config {ROOT / 'ruff.toml'}):\n{r.stdout}{r.stderr}"
