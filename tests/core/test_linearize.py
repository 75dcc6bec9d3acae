"""core/linearize.py and `gaas linearize`: the central-difference (A, B) against MuJoCo's own transition
Jacobians (mjd_transitionFD + logm) and a Taylor check, the mismatch estimate, the cart-pole's declared w̄
against its certified set, and the scenario skeleton the command writes (docs/mujoco.md)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from gaas_ros.cli import main
from gaas_ros.core import linearize as lin
from gaas_ros.core.errors import InputError
from gaas_ros.core.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
MODEL = ROOT / "config" / "models" / "cartpole.xml"
CARTPOLE = ROOT / "config" / "examples" / "cartpole.yaml"


@pytest.fixture(scope="module")
def f() -> lin.Dynamics:
    return lin.Dynamics(MODEL, ("slider", "hinge"), ("push",))


def test_central_differences_agree_with_the_transition_jacobians(f: lin.Dynamics) -> None:
    """logm of mjd_transitionFD's one-step Jacobians / τ converges to the central-difference A, B as O(τ)
    (semi-implicit Euler): relative 1e-3 at the model's 2 ms, 5e-5 at 0.1 ms."""
    A, B = lin.linearize(f)
    assert A[3, 1] > 20 and B[3, 0] < 0                # the upright pole is unstable, a push tips it back
    errors = []
    for tau in (2e-3, 1e-4):
        At, Bt = lin.transition_linearization(f, timestep=tau)
        errors.append(max(np.abs(At - A).max() / np.abs(A).max(), np.abs(Bt - B).max() / np.abs(B).max()))
    assert errors[1] < 1e-4 and errors[0] < 2e-3
    assert 10 < errors[0] / errors[1] < 40             # first order in τ: 20× smaller for a 20× smaller τ


def test_the_linearization_is_the_derivative_of_f(f: lin.Dynamics) -> None:
    """f(x0 + δ) − f(x0) − [A B]δ is second order in δ (a Taylor check with steps unlike linearize's)."""
    A, B = lin.linearize(f)
    rng = np.random.default_rng(1)
    d = rng.normal(size=5)
    d /= np.linalg.norm(d)
    rest = [np.linalg.norm(f(s * d[:4], s * d[4:]) - f(f.x0, f.u0) - s * (A @ d[:4] + B @ d[4:])) for s in (1e-2, 1e-3)]
    assert rest[1] < rest[0] / 50                      # ~100×: quadratic
    assert np.array_equal(A[:2], np.hstack([np.zeros((2, 2)), np.eye(2)]))    # qpos' = qvel exactly


def test_the_mismatch_estimate(f: lin.Dynamics) -> None:
    A, B = lin.linearize(f)
    assert lin.mismatch(f, A, B, f.x0[None], f.u0[None])[0] == 0.0       # an equilibrium: f = 0 there
    small = lin.mismatch_estimate(f, A, B, np.full(4, 0.01), 0.1, samples=500)
    large = lin.mismatch_estimate(f, A, B, np.full(4, 0.1), 1.0, samples=500)
    assert 0 < small < large / 100                                        # cubic in the box's size
    assert lin.mismatch_estimate(f, A, B, np.full(4, 0.1), 1.0, samples=500) == large       # seeded
    rng = np.random.default_rng(0)
    M = np.diag([1.0, 4.0, 9.0, 16.0])
    pts = lin.ellipsoid_samples(np.zeros(4), M, 0.5, 200, rng)
    q = np.einsum("ij,jk,ik->i", pts, M, pts)
    assert q.max() <= 0.25 * (1 + 1e-12) and np.sum(np.isclose(q, 0.25)) >= 100


def test_cartpole_declares_more_than_the_mismatch_on_its_certified_set(f: lin.Dynamics) -> None:
    """The declared w̄ covers the largest sampled mismatch over V_g ≤ ε with u = u_g, with its margin 1.5."""
    sc = load_scenario(CARTPOLE)
    relation = sc.resolve().relation
    problem, cert = relation.problem, relation.cert
    sampled = lin.certified_mismatch(f, problem, cert, samples=4000)
    assert 0 < sampled and lin.SAFETY * sampled <= problem.w_bar * (1 + 1e-3)


def test_gaas_linearize_writes_a_scenario_that_loads(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "sub" / "cp.yaml"
    out.parent.mkdir()
    rc = main(["linearize", str(MODEL), "--state", "slider", "hinge", "--input", "push", "--box", "0.01",
               "--samples", "200", "--epsilon", "0.05", "--input-bound", "1", "-o", str(out), "--json"])
    assert rc == 0
    report = json.loads(capsys.readouterr().out)
    data = yaml.safe_load(out.read_text())
    assert not Path(data["plant"]["model"]).is_absolute()                # relative to the written file
    sc = load_scenario(out)                                              # every key parses, the model resolves
    assert sc.plant.model == MODEL.resolve() and sc.synthesis is not None
    assert np.allclose(sc.problem.concrete.A, report["A"]) and sc.problem.w_bar == pytest.approx(report["w_bar"])
    assert report["w_bar"] == pytest.approx(1.5 * report["sampled_mismatch"])
    assert sc.problem.concrete.C.tolist() == [[1.0, 0.0, 0.0, 0.0]]
    assert "an estimate, not a proof" in out.read_text().lower()


def test_the_skeleton_has_at_most_m_abstract_integrators(tmp_path: Path) -> None:
    """Two outputs, one input: one integrator, ŷ = (p̂, 0), as the cart-pole's spec."""
    out = tmp_path / "cp.yaml"
    assert main(["linearize", str(MODEL), "--state", "slider", "hinge", "--input", "push", "--samples", "50",
                 "--output-C", "[[1, 0, 0, 0], [0, 5, 0, 0]]", "-o", str(out)]) == 0
    sc = load_scenario(out)
    assert sc.problem.abstract.C.tolist() == [[1.0], [0.0]] and sc.problem.abstract.m == 1


@pytest.mark.parametrize("extra, message", [
    (["--state", "slider", "elbow"], "--state[1]: no joint 'elbow'"),
    (["--input", "motor"], "--input[0]: no actuator 'motor'"),
    (["--output-C", "[[1, 0]]"], "--output-C: expected shape ?x4, got 1x2"),
    (["--box", "0.1", "0.1"], "--box: expected 1 or 4 non-negative half-widths"),
    (["--qpos", "0"], "--qpos: expected 2 entries, got 1"),
])
def test_gaas_linearize_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture, extra: list[str], message: str) -> None:
    args = {"--state": ["slider", "hinge"], "--input": ["push"]}
    i = 0
    while i < len(extra):                           # the case's options replace the defaults
        j = i + 1
        while j < len(extra) and not extra[j].startswith("--"):
            j += 1
        args[extra[i]] = extra[i + 1:j]
        i = j
    argv = ["linearize", str(MODEL), "-o", str(tmp_path / "x.yaml"), "--samples", "10"]
    for k, v in args.items():
        argv += [k, *v]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_missing_model_is_an_input_error(tmp_path: Path) -> None:
    with pytest.raises(InputError, match=r"^MODEL: no MJCF file"):
        lin.Dynamics(tmp_path / "none.xml", ("slider",), ("push",))


def test_gaas_linearize_certified_checks_the_declared_bound(capsys: pytest.CaptureFixture) -> None:
    argv = ["linearize", str(MODEL), "--state", "slider", "hinge", "--input", "push", "--certified", str(CARTPOLE),
            "--samples", "1000", "--json"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["covered"] and 1.5 * out["sampled_mismatch"] <= out["w_bar"] == 0.015
    assert main(argv + ["--margin", "3"]) == 1                  # 3 × 0.009 > 0.015: not covered
