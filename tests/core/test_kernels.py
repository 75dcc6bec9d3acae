"""The same certificate on every CPU: each shipped synthesis scenario, synthesized in a subprocess under each of
OpenBLAS's kernels (OPENBLAS_CORETYPE), gives the same rate to 0.1 % and the same a1 plateau, and each winner
lies on every kernel's plateau (docs/synthesis_search.md; the winner's own a1 on a flat top is the solver's
scatter)."""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from gaas_ros.core.synthesis import A1_XATOL
from paths import ROOT

KERNELS = ("Haswell", "SkylakeX", "Sandybridge", "Zen")
SCENARIOS = sorted([ROOT / "config" / "case_study_1_synthesis.yaml",
                    *(ROOT / "config" / "examples").glob("*_synthesis.yaml")])


def _cpu_flags() -> set[str]:
    text = Path("/proc/cpuinfo").read_text() if Path("/proc/cpuinfo").exists() else ""
    return {f for line in text.splitlines() if line.startswith("flags") for f in line.split(":", 1)[1].split()}


def _synthesize(scenario: Path, kernel: str) -> dict:
    env = {**os.environ, "OPENBLAS_CORETYPE": kernel}
    env.pop("OPENBLAS_L2_SIZE", None)
    out = subprocess.run([sys.executable, "-m", "gaas_ros.cli", "synthesize", str(scenario), "--json"], env=env,
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


@pytest.mark.slow
@pytest.mark.parametrize("scenario", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_every_kernel_gives_the_same_certificate(scenario):
    kernels = [k for k in KERNELS if k != "SkylakeX" or "avx512f" in _cpu_flags()]
    if len(kernels) < len(KERNELS):
        print("SkylakeX not run: this CPU has no AVX-512, OpenBLAS's SkylakeX kernel cannot execute here")
    runs = {k: _synthesize(scenario, k) for k in kernels}
    rates = [r["objective_value"] for r in runs.values()]
    for k, r in runs.items():
        print(f"{scenario.stem} {k}: rate {r['objective_value']:.7g} at a1 {r['certificate']['a1']:.5g}, "
              f"plateau {r['a1_plateau']}")
        assert r["verification"]["passed"]
    assert max(rates) <= min(rates) * (1 + 1e-3)
    plateaus = [r["a1_plateau"] for r in runs.values()]
    assert all(p is not None for p in plateaus)
    # The plateau's edges are bisected to ±A1_XATOL in log a1. The lower edge, on the rising side, is the same
    # on every kernel to twice that. The upper edge may be where the solver stops saying "optimal" (the
    # flagship: 11.5 under Haswell, 12.7 under Sandybridge), which moves with the kernel: within 25 %.
    for side, spread in ((0, 2 * A1_XATOL + 1e-12), (1, math.log(1.25))):
        logs = [math.log(p[side]) for p in plateaus]
        assert max(logs) - min(logs) <= spread, plateaus
    for r in runs.values():
        a1 = r["certificate"]["a1"]
        assert all(lo * math.exp(-2 * A1_XATOL) <= a1 <= hi * math.exp(2 * A1_XATOL) for lo, hi in plateaus)
