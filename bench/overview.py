"""Benchmarks: what each stage costs, measured in this process (plus one live run). Prints, asserts nothing.

    ./run gaas …  (environment)  →  .venv/bin/python bench/overview.py
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
from pathlib import Path

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

from gaas_ros.core.scenario import load_scenario  # noqa: E402
from gaas_ros.core.simulation import Initial, SimOptions, simulate  # noqa: E402
from gaas_ros.core.synthesis import synthesize  # noqa: E402

CONFIG = Path(__file__).resolve().parents[1] / "gaas_ros" / "config"


def timed(fn):
    start = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - start


def main() -> None:
    sc = load_scenario(CONFIG / "case_study_1_synthesis.yaml")
    res, t_syn = timed(lambda: synthesize(sc.problem, sc.synthesis))
    print(f"synthesis (max_rate, {len(res.trace)} SDPs): {t_syn:.2f} s, admissible ‖dû/dt‖ = "
          f"{res.objective_value:.4f} = {res.objective_value / 0.0608044:.2f} × the paper's 0.0608")

    sc = load_scenario(CONFIG / "case_study_1.yaml")
    problem, cert, rmax, _ = sc.resolve()
    x0, xh0, _ = sc.initial_state()
    init = Initial(x0, xh0)
    duration = 100.0
    rows = []
    for label, opt in (("continuous, output every 0.5 s", SimOptions(duration=duration, output_step=0.5)),
                       ("sampled h = 0.1", SimOptions(duration=duration, mode="sampled", step=0.1)),
                       ("sampled h = 0.01", SimOptions(duration=duration, mode="sampled", step=0.01))):
        r, t = timed(lambda o=opt: simulate(problem, cert, sc.controller, init, o, rmax))
        rows.append((label, r.t.size, t))
        print(f"offline {label:32s}: {r.t.size:6d} samples in {t:.3f} s ({r.t.size / t:,.0f} samples/s, "
              f"{duration / t:,.0f}× real time)")
    offline_h01 = rows[1][2]

    domain = str(1 + os.getpid() % 100)
    env = dict(os.environ, ROS_DOMAIN_ID=domain)
    cmd = [sys.executable, "-m", "gaas_ros.cli", "launch", str(CONFIG / "case_study_1.yaml"), "--duration",
           str(duration), "--quiet"]
    start = time.perf_counter()
    out = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=900).stdout
    total = time.perf_counter() - start
    wall = float(re.search(r"wall time\s+([\d.]+) s", out).group(1))
    steps = int(re.search(r"^\s+steps\s+(\d+)$", out, re.M).group(1))
    print(f"live lockstep h = 0.1 (3 nodes over DDS): {steps} steps in {wall:.3f} s of stepping "
          f"({steps / wall:,.0f} steps/s, {duration / wall:.1f}× real time); {total:.1f} s with start-up and shutdown")
    print(f"live / offline sampled (same h, same steps): {wall / offline_h01:.0f}× slower per step "
          f"({wall / steps * 1e3:.2f} ms against {offline_h01 / rows[1][1] * 1e3:.3f} ms)")


if __name__ == "__main__":
    main()
