"""The MuJoCo plant against the LTI plant (core/plants.py): the cost of one held step, in this process, and
lockstep steps/s of the cart-pole run with each plant behind the interface."""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

from gaas_ros.core.plants import LtiPlant, make_plant
from gaas_ros.core.scenario import load_scenario

from .common import Row
from .lockstep import run_lockstep

CARTPOLE = Path(__file__).resolve().parents[1] / "gaas_ros" / "config" / "examples" / "cartpole.yaml"


def step_cost(plant, h: float, steps: int) -> float:
    """Seconds per held step (best of 3 rounds of `steps`), inputs from a fixed small random sequence."""
    u = np.random.default_rng(0).uniform(-0.1, 0.1, size=(steps, plant.m))
    best = float("inf")
    for _ in range(3):
        plant.reset(np.zeros(plant.n))
        start = time.perf_counter()
        for k in range(steps):
            plant.step(u[k], h)
        best = min(best, (time.perf_counter() - start) / steps)
    return best


def bench(quick: bool) -> list[Row]:
    sc = load_scenario(CARTPOLE)
    h = sc.simulation.step
    mujoco, c = make_plant(sc), sc.problem.concrete
    n = 2000 if quick else 20000
    t_mj, t_lti = step_cost(mujoco, h, n), step_cost(LtiPlant(c.A, c.B), h, n)
    substeps = int(round(h / mujoco.timestep)) if mujoco.substeps is None else mujoco.substeps
    rows = [Row(f"cart-pole plant step h = {h:g} s ({substeps} MuJoCo step{'s' if substeps != 1 else ''}), µs/step, best of 3 × {n}",
                f"MuJoCo {t_mj * 1e6:.1f}", f"LTI (exact ZOH of the linearization): {t_lti * 1e6:.1f}",
                f"{t_mj / t_lti:.1f}×", "(the cost of the physics)")]
    steps = 500 if quick else 2000
    with tempfile.TemporaryDirectory() as tmp:
        data = yaml.safe_load(CARTPOLE.read_text())
        data["plant"] = {"type": "lti"}
        lti = Path(tmp) / "cartpole_lti.yaml"
        lti.write_text(yaml.safe_dump(data))
        runs = {"mujoco": [], "lti": []}
        for _ in range(2):                       # interleaved: this machine's speed drifts within minutes
            runs["mujoco"].append(run_lockstep(steps, h, scenario=CARTPOLE)["steps_per_s"])
            runs["lti"].append(run_lockstep(steps, h, scenario=lti)["steps_per_s"])
    best = {k: max(v) for k, v in runs.items()}
    rows.append(Row(f"cart-pole lockstep loop, {steps} steps, recorder on (steps/s, best of 2)",
                    f"MuJoCo plant {best['mujoco']:.0f}", f"LTI plant: {best['lti']:.0f}",
                    f"{best['mujoco'] / best['lti']:.2f}×", "(the plant's share of a step)"))
    return rows
