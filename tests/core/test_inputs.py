"""Bad input gets an InputError that names what was wrong and where."""

import copy

import numpy as np
import pytest
import yaml

from gaas_ros.core.certificate import Certificate
from gaas_ros.core.controllers import PiecewiseGain, Profile
from gaas_ros.core.errors import GaasError, InputError
from gaas_ros.core.rollout import AbstractRollout
from gaas_ros.core.scenario import load_scenario, parse_scenario
from gaas_ros.core.systems import LTI, Problem

from paths import CONFIG


def test_wrong_shape_names_the_matrix_and_both_shapes():
    with pytest.raises(InputError, match=r"concrete\.B: expected shape 2x\?, got 3x1"):
        LTI([[0, 1], [0, 0]], [[0], [1], [2]], [[1, 0]], "concrete")
    with pytest.raises(InputError, match=r"concrete\.C: expected shape \?x2, got 1x3"):
        LTI([[0, 1], [0, 0]], [[0], [1]], [[1, 0, 0]], "concrete")
    with pytest.raises(InputError, match=r"concrete\.A: expected a square matrix, got 2x3"):
        LTI([[0, 1, 0], [0, 0, 1]], [[0], [1]], [[1, 0]], "concrete")


def test_non_finite_entries_are_rejected():
    with pytest.raises(InputError, match=r"abstract\.A: all entries must be finite"):
        LTI([[np.nan]], [[1]], [[1]], "abstract")


def test_problem_dimensions_are_consistent():
    c = LTI([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], "concrete")
    with pytest.raises(InputError, match=r"n_r=3 exceeds the concrete n=2"):
        Problem(c, LTI(np.eye(3), np.ones((3, 1)), np.ones((1, 3)), "abstract"), 0.5, 1.0)
    with pytest.raises(InputError, match=r"m_r=2 exceeds the concrete m=1"):
        Problem(c, LTI([[0]], [[1, 1]], [[1]], "abstract"), 0.5, 1.0)
    with pytest.raises(InputError, match=r"concrete\.C is 1x2, abstract\.C is 2x1"):
        Problem(c, LTI([[0]], [[1]], [[1], [1]], "abstract"), 0.5, 1.0)
    with pytest.raises(InputError, match=r"epsilon: expected a finite positive number"):
        Problem(c, LTI([[0]], [[1]], [[1]], "abstract"), -1, 1.0)


def test_certificate_shapes_are_checked(paper_problem):
    with pytest.raises(InputError, match=r"certificate\.K: expected shape 1x2, got 2x1"):
        Certificate.build(paper_problem, np.eye(2), [[1], [1]], 0.5, [[1], [0]], [[0]], [[0]], [[0], [1]])


def _scenario() -> dict:
    return yaml.safe_load((CONFIG / "case_study_1.yaml").read_text())


@pytest.mark.parametrize("mutate, message", [
    (lambda d: d.update(epsilon="half"), r"epsilon: expected a number, got str"),
    (lambda d: d.update(colour="red"), r"colour: unknown key"),
    (lambda d: d["controller"].update(gains=[0.004, 0.002, "x", 0.001]), r"controller\.gains\[2\]: expected a number"),
    (lambda d: d["controller"].update(thresholds=[30, 20, 10]), r"controller\.thresholds: must be strictly increasing"),
    (lambda d: d["certificate"].update(a1=True), r"certificate\.a1: expected a number, got bool"),
    (lambda d: d["concrete"].pop("B"), r"concrete\.B: required key is missing"),
    (lambda d: d["initial"].update(x=[1, 2, 3]), r"initial\.x: expected 2 entries, got 3"),
    (lambda d: d["simulation"].update(mode="fast"), r"simulation\.mode: expected one of continuous, sampled"),
    (lambda d: d["simulation"].update(dt=1), r"simulation\.dt: unknown key"),
    (lambda d: d.update(synthesis={"objective": "max_rate"}), r"give exactly one of them"),
    (lambda d: d.pop("certificate"), r"give exactly one of them"),
    (lambda d: d["certificate"].update(M=[[1, 2, 3]]), r"certificate\.M: expected shape 2x2, got 1x3"),
    (lambda d: d["controller"].update(type="pid"), r"controller\.type: expected one of"),
    (lambda d: d.update(abstract_bounds={"xhat_max": -1}), r"abstract_bounds\.xhat_max: expected a positive"),
])
def test_scenario_errors_name_the_key_path(mutate, message):
    data = copy.deepcopy(_scenario())
    mutate(data)
    with pytest.raises(InputError, match=message):
        parse_scenario(data)


def test_initial_uhat_must_match_the_controller():
    data = _scenario()
    data["initial"]["uhat"] = [0.5]
    with pytest.raises(InputError, match=r"initial\.uhat: the controller gives û\(t0\) = \[-0\.0401\]"):
        parse_scenario(data)


def test_unreadable_and_invalid_files(tmp_path):
    with pytest.raises(InputError, match="cannot read the scenario file"):
        load_scenario(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("a: [1, 2\n")
    with pytest.raises(InputError, match="not valid YAML"):
        load_scenario(bad)
    bad.write_text("- 1\n- 2\n")
    with pytest.raises(InputError, match="bad.yaml: scenario: expected a mapping"):
        load_scenario(bad)


def test_profile_knots_are_validated():
    with pytest.raises(InputError, match=r"knots\[1\]\.t: knot times must not decrease"):
        Profile(1, 1, [(1.0, [0.0]), (0.5, [1.0])])
    with pytest.raises(InputError, match=r"knots\[0\]\.u: expected 2 entries, got 1"):
        Profile(1, 2, [(0.0, [0.0])])


def test_sliding_on_a_switching_surface_is_reported():
    roll = AbstractRollout(LTI([[0.0]], [[1.0]], [[1.0]], "abstract"), _SignController(), 0.0, np.array([1.0]))
    with pytest.raises(GaasError, match="slides on"):
        roll.advance(5.0)


class _SignController(PiecewiseGain):
    """û = −1 above 0 and +1 below: a relay that slides on x̂ = 0."""

    def __init__(self) -> None:
        super().__init__(1, 1, [0.0], [0.0, 0.0])

    def mode(self, key, t):
        from gaas_ros.core.controllers import Mode
        return Mode(np.zeros((1, 1)), np.array([1.0 if key == 0 else -1.0]), np.zeros(1))
