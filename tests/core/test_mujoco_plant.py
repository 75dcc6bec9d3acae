"""core/plants.py: the LTI plant is the old exact ZOH bit for bit, the MuJoCo plant is deterministic and steps what
the scenario names, every bad `plant:` block is a one-line InputError naming its key, and the cart-pole gallery
entry keeps its guarantee offline while a pushed cart-pole is flagged by the assumption monitor (docs/mujoco.md)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import yaml

from gaas_ros.core.disturbance import held_step
from gaas_ros.core.errors import InputError
from gaas_ros.core.plants import LtiPlant, MujocoPlant, Plant, Push, make_plant
from gaas_ros.core.scenario import load_scenario, parse_scenario, write_certified
from gaas_ros.core.simulation import SimOptions, simulate
from gaas_ros.core.systems import zoh

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "config" / "examples"
MODEL = ROOT / "config" / "models" / "cartpole.xml"
CARTPOLE = EXAMPLES / "cartpole.yaml"


def _inputs(k: int, m: int, seed: int = 3) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-0.2, 0.2, size=(k, m))


def test_lti_plant_is_the_old_step_bit_for_bit() -> None:
    """Φx + Γu with zoh(A, B, h) without w, and Φx + Γu + Γ_w w with held_step(A, B, E, h) with one: what the
    plant node's advance and the sampled simulation computed before plants existed."""
    sc = load_scenario(EXAMPLES / "hill_frame.yaml")
    c, h = sc.problem.concrete, 0.01
    E = np.eye(c.n)[:, :2]
    plant = LtiPlant(c.A, c.B, E)
    assert isinstance(plant, Plant)
    Phi, Gam = zoh(c.A, c.B, h)
    Phi_w, Gam_w_u, Gam_w = held_step(c.A, c.B, E, h)
    x = sc.initial.x.copy()
    plant.reset(x)
    for u, w in zip(_inputs(50, c.m), _inputs(50, 2, seed=4)):
        x_old = Phi @ x + Gam @ u
        assert np.array_equal(plant.step(u, h), x_old)
        x_old = Phi_w @ x_old + Gam_w_u @ u
        x_old = x_old + Gam_w @ w
        assert np.array_equal(plant.step(u, h, w), x_old)
        x = x_old
    assert np.array_equal(plant.state, x)


def test_make_plant_defaults_to_the_lti_model() -> None:
    sc = load_scenario(EXAMPLES / "two_mass.yaml")
    plant = make_plant(sc)
    assert isinstance(plant, LtiPlant) and sc.plant.type == "lti"
    assert np.array_equal(plant.state, sc.initial.x)
    assert plant.labels == tuple(f"x[{i}]" for i in range(sc.problem.concrete.n))


def test_mujoco_plant_is_deterministic_and_selects_its_state() -> None:
    a = MujocoPlant(MODEL, ["slider", "hinge"], ["push"])
    b = MujocoPlant(MODEL, ["slider", "hinge"], ["push"])
    assert a.labels == ("slider.qpos", "hinge.qpos", "slider.qvel", "hinge.qvel") and (a.n, a.m) == (4, 1)
    x0 = np.array([0.1, 0.03, -0.2, 0.1])
    us = _inputs(300, 1)
    runs = []
    for plant in (a, b, a):                       # a twice: reset restores everything
        plant.reset(x0)
        runs.append(np.array([plant.step(u, 0.01) for u in us]))
    assert np.array_equal(runs[0], runs[1]) and np.array_equal(runs[0], runs[2])
    assert np.array_equal(a.data.qpos, runs[0][-1][:2]) and np.array_equal(a.data.qvel, runs[0][-1][2:])
    assert not np.allclose(runs[0][0], x0)        # it moved: the pole falls, the cart is pushed
    swapped = MujocoPlant(MODEL, ["hinge", "slider"], ["push"])     # x follows the listed order
    swapped.reset(x0[[1, 0, 3, 2]])
    assert np.array_equal(swapped.step(us[0], 0.01), runs[0][0][[1, 0, 3, 2]])


def test_the_step_must_be_a_multiple_of_the_timestep_unless_substeps_are_given() -> None:
    plant = MujocoPlant(MODEL, ["slider", "hinge"], ["push"])
    with pytest.raises(InputError, match=r"h = 0\.005 s .*timestep 0\.002 s"):
        plant.step(np.zeros(1), 0.005)
    fine = MujocoPlant(MODEL, ["slider", "hinge"], ["push"], substeps=5)
    x0 = np.array([0.0, 0.05, 0.0, 0.0])
    fine.reset(x0)
    plant.reset(x0)
    x_fine = fine.step(np.zeros(1), 0.005)        # 5 steps of 1 ms
    assert fine.model.opt.timestep == pytest.approx(0.001)
    x_coarse = plant.step(np.zeros(1), 0.006)     # 3 steps of 2 ms, still RK4: close to the fine one at 5 ms
    assert np.linalg.norm(x_fine - x_coarse) < 0.01 and not np.array_equal(x_fine, x_coarse)


def test_a_push_acts_from_its_start_on() -> None:
    push = Push("pole", np.array([0.5, 0.0, 0.0]), np.zeros(3), after=0.1)
    pushed = MujocoPlant(MODEL, ["slider", "hinge"], ["push"], push=push)
    free = MujocoPlant(MODEL, ["slider", "hinge"], ["push"])
    for p in (pushed, free):
        p.reset(np.zeros(4))
    for k in range(20):
        xp, xf = pushed.step(np.zeros(1), 0.01), free.step(np.zeros(1), 0.01)
        assert np.array_equal(xp, xf) == (k < 10)  # unpushed equilibrium until t = 0.1, pushed after


def _cartpole_data() -> dict:
    return yaml.safe_load(CARTPOLE.read_text())


def _parse(data: dict) -> None:
    parse_scenario(data, source=str(CARTPOLE))


@pytest.mark.parametrize("change, message", [
    (lambda p: p.update(model="missing.xml"), r"^plant\.model: no MJCF file .*missing\.xml$"),
    (lambda p: p.update(state=["slider", "elbow"]), r"^plant\.state\[1\]: no joint 'elbow' in the model \(joints: slider, hinge\)$"),
    (lambda p: p.update(input=["motor"]), r"^plant\.input\[0\]: no actuator 'motor' in the model \(actuators: push\)$"),
    (lambda p: p.update(state=["slider"]), r"^plant\.state: 1 joints give x of 2 entries \(qpos, then qvel\), concrete\.A is 4x4$"),
    (lambda p: p.update(state=["slider", "slider"]), r"^plant\.state: a joint is listed twice"),
    (lambda p: p.update(input=[]), r"^plant\.input: expected at least one name"),
    (lambda p: p.update(substeps=0), r"^plant\.substeps: expected a positive integer, got 0$"),
    (lambda p: p.update(type="gazebo"), r"^plant\.type: "),
    (lambda p: p.update(colour="red"), r"^plant\.colour: unknown key"),
    (lambda p: p.update(push={"body": "mast", "force": [1, 0, 0]}), r"^plant\.push\.body: no body 'mast'"),
    (lambda p: p.update(push={"body": "pole", "force": [1, 0]}), r"^plant\.push\.force: expected 3 entries"),
])
def test_bad_plant_blocks_name_their_key(change, message) -> None:
    data = _cartpole_data()
    change(data["plant"])
    with pytest.raises(InputError, match=message) as info:
        _parse(data)
    assert "\n" not in str(info.value)


def test_malformed_mjcf_and_unselectable_joints(tmp_path: Path) -> None:
    data = _cartpole_data()
    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco><worldbody><body><joint type='slide'/></body></worldbody")
    data["plant"]["model"] = str(bad)
    with pytest.raises(InputError, match=r"^plant\.model: .*bad\.xml is not a valid MJCF model \(") as info:
        _parse(data)
    assert "\n" not in str(info.value)
    free = tmp_path / "free.xml"
    free.write_text("<mujoco><worldbody><body><freejoint name='float'/><geom size='.1'/></body></worldbody>"
                    "<actuator><motor name='push' joint='float' gear='1 0 0 0 0 0'/></actuator></mujoco>")
    data["plant"].update(model=str(free), state=["float", "float"])
    with pytest.raises(InputError, match=r"^plant\.state\[0\]: joint 'float' is not a hinge or slide joint"):
        _parse(data)


def test_a_mujoco_plant_takes_no_disturbance_signal_and_runs_sampled_only() -> None:
    data = _cartpole_data()
    data["disturbance"]["signal"] = {"type": "constant", "value": [0, 0, 0, 0]}
    with pytest.raises(InputError, match=r"^disturbance\.signal: a MuJoCo plant's mismatch is its own physics"):
        _parse(data)
    sc = load_scenario(CARTPOLE)
    relation = sc.resolve().relation
    opts = dataclasses.replace(sc.simulation, mode="continuous", duration=1.0)
    with pytest.raises(InputError, match=r"^simulation\.mode: .*sampled mode only"):
        simulate(relation, sc.controller, sc.initial, opts, plant=make_plant(sc))


def _run(sc, duration: float | None = None):
    relation = sc.resolve().relation
    problem = relation.problem
    opts = sc.simulation if duration is None else dataclasses.replace(sc.simulation, duration=duration)
    return problem, simulate(relation, sc.controller, sc.initial, opts, governor=sc.governor,
                             plant=make_plant(sc))


@pytest.mark.slow
def test_cartpole_holds_epsilon_and_its_mismatch_stays_within_w_bar() -> None:
    sc = load_scenario(CARTPOLE)
    assert sc.plant.type == "mujoco" and sc.plant.model == MODEL.resolve()
    problem, res = _run(sc)
    s = res.summary()
    assert s["V_within_epsilon"] and s["output_error_within_epsilon"] and s["input_within_bound"], s
    assert s["mismatch_steps"] == 0 and s["verdict"] == "within ε", s
    assert res.assumption.shape[0] == res.t.size - 1                    # every step was tested
    assert 0 < s["max_mismatch"] <= problem.w_bar                       # MuJoCo is not its model, within w̄
    assert np.ptp(res.x[:, 0]) > 0.02                                  # the cart did travel
    problem2, again = _run(load_scenario(CARTPOLE))
    assert np.array_equal(res.x, again.x) and np.array_equal(res.u, again.u)      # deterministic end to end


@pytest.mark.slow
def test_pushed_cartpole_is_flagged_by_the_assumption_monitor() -> None:
    sc = load_scenario(EXAMPLES / "cartpole_pushed.yaml")
    assert sc.plant.push is not None
    problem, res = _run(sc)
    s = res.summary()
    after = sc.plant.push.after
    assert s["mismatch_steps"] > 0 and s["max_mismatch"] > problem.w_bar
    assert after <= s["mismatch_first_t"] <= after + 2 * sc.simulation.step     # flagged at the push's first step
    assert s["verdict"].startswith("guarantee void from t = ")
    before = res.t < after
    assert res.V[before].max() <= problem.epsilon                      # the guarantee held until the push


def test_lti_scenario_runs_are_unchanged_by_the_plant_argument() -> None:
    """An LtiPlant passed explicitly is the scenario's own model: the same bits as without one."""
    sc = load_scenario(EXAMPLES / "triple_integrator.yaml")
    relation = sc.resolve().relation
    opts = SimOptions(duration=3.0, mode="sampled", step=0.01)
    a = simulate(relation, sc.controller, sc.initial, opts)
    b = simulate(relation, sc.controller, sc.initial, opts, plant=make_plant(sc))
    assert np.array_equal(a.x, b.x) and np.array_equal(a.V, b.V)


def test_a_written_scenario_still_finds_its_model(tmp_path: Path) -> None:
    """`gaas synthesize -o` elsewhere: the relative plant.model is rewritten relative to the output's folder."""
    sc = load_scenario(CARTPOLE)
    out = tmp_path / "deep" / "cartpole.yaml"
    out.parent.mkdir()
    write_certified(CARTPOLE, sc.problem, sc.certificate, out)
    written = yaml.safe_load(out.read_text())["plant"]["model"]
    assert not Path(written).is_absolute() and load_scenario(out).plant.model == MODEL.resolve()
