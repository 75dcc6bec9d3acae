"""Scenario files (YAML): systems, ε, b, a certificate or synthesis options, controller, simulation.

Every key is checked: an unknown key or a wrong type is an InputError naming its path, e.g.
`controller.gains[2]` (core/fields.py). Parsing never loads cvxpy: only `Scenario.resolve()` of a
`synthesis:` scenario does (core/resolve.py), so a node that runs on a given certificate starts
without the solver stack.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np
import yaml

from . import certificate as cf
from .certificate import Certificate
from .controllers import Controller, PiecewiseGain, Profile, constant, ramp_then_hold
from .errors import InputError
from .fields import (KeyMap, boolean, choice, floats_text, integer, a_list, number, numbers, positive,
                     string)
from .governor import MARGINS, POLICIES, GovernorOptions, checked_fraction
from .selection import select
from .simulation import Initial, SimOptions
from .synthesis_options import OBJECTIVES, SynthesisOptions
from .disturbance import Signal, parse_signal
from .relation import Relation, Resolved
from .plants import PLANT_TYPES, PlantSpec, Push, actuator_ids, body_id, joint_ids, load_model
from .systems import LTI, Disturbance, Problem, as_positive, as_vector
from .verification import INPUT_FORMS


@dataclass
class Scenario:
    name: str
    description: str
    problem: Problem
    certificate: Certificate | None
    synthesis: SynthesisOptions | None
    rbar_max: float | None
    input_form: str
    controller: Controller
    initial: Initial
    initial_uhat: np.ndarray | None
    simulation: SimOptions
    source: str
    governor: GovernorOptions = GovernorOptions()
    disturbance_signal: Signal | None = None     # w(t) of runs; None: w = 0 (docs/robustness.md)
    plant: PlantSpec = PlantSpec()               # what the runs step: the LTI model or MuJoCo (docs/mujoco.md)

    def initial_state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(x0, x̂0, û0) with û0 from the controller (initial.uhat, if given, was checked against it)."""
        return self.initial.x, self.initial.xhat, self.controller.value(self.initial.t0, self.initial.xhat)

    def resolve(self, progress: Callable[[int, int, str], None] | None = None) -> Resolved:
        """The scenario's relation (problem, certificate, r̄max), synthesized if the scenario asks."""
        if self.certificate is not None:
            return Resolved(Relation(self.problem, self.certificate, self.drift_budget(self.certificate)))
        assert self.synthesis is not None
        from .resolve import synthesized    # cvxpy: only a synthesis needs it

        return synthesized(self.problem, self.synthesis, progress)

    def drift_budget(self, cert: Certificate) -> float:
        """r̄max: the scenario's, or the whole budget a1 ε / 2."""
        return self.rbar_max if self.rbar_max is not None else cf.drift_budget(cert.a1, self.problem.epsilon)


def write_certified(source: str | Path, problem: Problem, cert: Certificate, output: str | Path,
                    rbar_max: float | None = None) -> None:
    """Copy the scenario file with `cert` (and its ε and w̄, and r̄max if given) in place of the synthesis options."""
    data = yaml.safe_load(Path(source).read_text())
    data.pop("synthesis", None)
    data["epsilon"] = float(problem.epsilon)
    if problem.disturbance is not None:   # its w̄ (max_disturbance certifies one; E, if not given, is I)
        data["disturbance"] = {**(data.get("disturbance") or {}), "bound": float(problem.w_bar)}
    if rbar_max is not None:        # synthesis.drift_fraction < 1: keep the room it left for jumps
        data["budget"] = {"rbar_max": float(rbar_max)}
    _relocate_model(data, Path(source), Path(output))
    data["certificate"] = cert.to_dict()
    Path(output).write_text(yaml.safe_dump(data, sort_keys=False, allow_unicode=True))


def _relocate_model(data: dict, source: Path, output: Path) -> None:
    """A relative plant.model names a file next to the source scenario: keep it named from the output's folder."""
    plant = data.get("plant")
    if not isinstance(plant, dict) or not isinstance(plant.get("model"), str) or Path(plant["model"]).is_absolute():
        return
    model = (source.parent / plant["model"]).resolve()
    try:
        plant["model"] = str(Path(os.path.relpath(model, output.parent.resolve())))
    except ValueError:             # another drive (Windows): keep it absolute
        plant["model"] = str(model)


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(f"{path}: cannot read the scenario file ({exc.strerror})") from exc
    except UnicodeDecodeError as exc:
        raise InputError(f"{path}: not UTF-8 text (byte {exc.start}: {exc.reason})") from None
    data = read_yaml(text, str(path))
    try:
        return parse_scenario(data, source=str(p))
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader, whose constructors' own errors (a value its explicit tag cannot build:
    `!!float nan 0`, `!!int x`) become YAML errors at the value's line."""

    def construct_object(self, node: yaml.Node, deep: bool = False) -> Any:
        try:
            return super().construct_object(node, deep)
        except yaml.YAMLError:
            raise
        except (ValueError, TypeError, ArithmeticError) as exc:       # binascii.Error is a ValueError
            value = f" {node.value!r}" if isinstance(node, yaml.ScalarNode) else ""
            raise yaml.constructor.ConstructorError(None, None, f"{node.tag}{value}: {exc}", node.start_mark) from None


def read_yaml(text: str, source: str) -> Any:
    """The data of a YAML text, or an InputError naming `source` and where the YAML is wrong."""
    try:
        return yaml.load(text, Loader=_Loader)
    except yaml.YAMLError as exc:
        raise InputError(f"{source}: not valid YAML ({_yaml_reason(exc)})") from None
    except RecursionError:
        raise InputError(f"{source}: not valid YAML (nested too deeply)") from None


def _yaml_reason(exc: yaml.YAMLError) -> str:
    """The YAML error on one line: 'line 3, column 5: expected ',' or ']', but got '<stream end>''."""
    if not isinstance(exc, yaml.MarkedYAMLError):
        return " ".join(str(exc).split())
    def at(mark: Any) -> str:
        return f"line {mark.line + 1}, column {mark.column + 1}"

    out = " ".join(f"{at(exc.problem_mark) + ': ' if exc.problem_mark else ''}{exc.problem or ''}".split())
    if exc.context:
        out += f" ({' '.join(exc.context.split())}" + (f" that starts at {at(exc.context_mark)}" if exc.context_mark
                                                     else "") + ")"
    return out.strip()


def parse_scenario(data: Any, source: str = "<dict>", models: bool = True) -> Scenario:
    """`models` False: a MuJoCo plant's MJCF file is not loaded nor its names checked (a recording's
    embedded scenario, read where the model is not needed: bag tools)."""
    top = KeyMap(data, "")
    name = top.get("name", string, Path(source).stem)
    description = top.get("description", string, "")
    concrete = _system(top.get("concrete", lambda v, k: KeyMap(v, k)), "concrete")
    abstract = _system(top.get("abstract", lambda v, k: KeyMap(v, k)), "abstract")
    epsilon = top.get("epsilon", positive)
    b = top.get("input_bound", positive)
    bounds = top.get("abstract_bounds", lambda v, k: KeyMap(v, k), None)
    xhat_max = uhat_max = None
    if bounds is not None:
        xhat_max = bounds.get("xhat_max", positive, None)
        uhat_max = bounds.get("uhat_max", positive, None)
        bounds.done()
    dist_map = top.get("disturbance", lambda v, k: KeyMap(v, k), None)
    disturbance, signal = _disturbance(dist_map, concrete.n) if dist_map is not None else (None, None)
    problem = Problem(concrete, abstract, epsilon, b, xhat_max, uhat_max, disturbance)
    budget = top.get("budget", lambda v, k: KeyMap(v, k), None)
    rbar_max = None
    if budget is not None:
        rbar_max = budget.get("rbar_max", positive, None)
        budget.done()
    input_form = top.get("input_form", choice(INPUT_FORMS), "exact")
    cert_map = top.get("certificate", lambda v, k: KeyMap(v, k), None)
    syn_map = top.get("synthesis", lambda v, k: KeyMap(v, k), None)
    if (cert_map is None) == (syn_map is None):
        raise InputError("certificate / synthesis: give exactly one of them (a certificate to verify, "
                         "or synthesis options)")
    cert = _certificate(cert_map, problem) if cert_map is not None else None
    syn = _synthesis(syn_map) if syn_map is not None else None
    controller = _controller(top.get("controller", lambda v, k: KeyMap(v, k)), problem)
    init = top.get("initial", lambda v, k: KeyMap(v, k))
    initial = Initial(init.get("x", lambda v, k: as_vector(numbers(v, k), k, concrete.n)),
                      init.get("xhat", lambda v, k: as_vector(numbers(v, k), k, abstract.n)),
                      init.get("t0", number, 0.0))
    uhat0 = init.get("uhat", lambda v, k: as_vector(numbers(v, k), k, abstract.m), None)
    init.done()
    if uhat0 is not None:
        u0 = controller.value(initial.t0, initial.xhat)
        if not np.allclose(uhat0, u0, rtol=1e-9, atol=1e-9):
            raise InputError(f"initial.uhat: the controller gives û(t0) = {floats_text(u0)}, "
                             f"the scenario says {floats_text(uhat0)}")
    sim = top.get("simulation", lambda v, k: KeyMap(v, k), None)
    options = SimOptions()
    if sim is not None:
        options = SimOptions(duration=sim.get("duration", positive, options.duration),
                             mode=sim.get("mode", choice(("continuous", "sampled")), options.mode),
                             step=sim.get("step", positive, options.step),
                             output_step=sim.get("output_step", positive, options.output_step),
                             saturate=sim.get("saturate", boolean, options.saturate))
        sim.done()
    governor = top.get("governor", _governor, GovernorOptions())
    plant = top.get("plant", lambda v, k: _plant(KeyMap(v, k), concrete, Path(source).parent, models), PlantSpec())
    if plant.type != "lti" and signal is not None:
        raise InputError("disturbance.signal: a MuJoCo plant's mismatch is its own physics; drop the signal "
                         "(plant.push applies an external force)")
    top.done()
    return Scenario(name, description, problem, cert, syn, rbar_max, input_form, controller, initial, uhat0,
                    options, source, governor, signal, plant)


def _names(v: Any, path: str) -> tuple[str, ...]:
    """A non-empty list of names."""
    items = a_list(v, path)
    if not items:
        raise InputError(f"{path}: expected at least one name, got an empty list")
    return tuple(string(x, f"{path}[{i}]") for i, x in enumerate(items))


def _plant(m: KeyMap, concrete: LTI, folder: Path, models: bool = True) -> PlantSpec:
    """`plant: {type: lti}` (the default) or `{type: mujoco, model, state, input, substeps?, push?}` (docs/mujoco.md):
    the MJCF file is loaded here, so a missing file, a bad model or an unknown name is an error of the scenario."""
    kind = m.get("type", choice(PLANT_TYPES), "lti")
    if kind == "lti":
        m.done()
        return PlantSpec()
    model_key = m.key("model")
    path = Path(m.get("model", string))
    path = path if path.is_absolute() else folder / path
    state = m.get("state", _names)
    inputs = m.get("input", _names)
    substeps = m.get("substeps", integer, None)
    if substeps is not None and substeps < 1:
        raise InputError(f"{m.key('substeps')}: expected a positive integer, got {substeps}")
    push = m.get("push", lambda v, k: _push(KeyMap(v, k)), None)
    m.done()
    if models:
        model = load_model(path, model_key)
        joint_ids(model, state, m.key("state"))
        actuator_ids(model, inputs, m.key("input"))
    if 2 * len(state) != concrete.n:
        raise InputError(f"{m.key('state')}: {len(state)} joints give x of {2 * len(state)} entries (qpos, then qvel), "
                         f"concrete.A is {concrete.n}x{concrete.n}")
    if len(inputs) != concrete.m:
        raise InputError(f"{m.key('input')}: {len(inputs)} actuators, concrete.B has {concrete.m} columns")
    if push is not None and models:
        body_id(model, push.body, f"{m.key('push')}.body")
    return PlantSpec("mujoco", path.resolve(), state, inputs, substeps, push)


def _push(m: KeyMap) -> Push:
    """`plant.push: {body, force: [fx, fy, fz], torque: [tx, ty, tz], after: s}` (world frame, xfrc_applied)."""
    vec3 = lambda v, k: as_vector(numbers(v, k), k, 3)  # noqa: E731
    out = Push(m.get("body", string), m.get("force", vec3, np.zeros(3)), m.get("torque", vec3, np.zeros(3)),
               m.get("after", lambda v, k: float(as_positive(v, k, allow_zero=True)), 0.0))
    m.done()
    return out


def _disturbance(m: KeyMap, n: int) -> tuple[Disturbance, Signal | None]:
    """`disturbance: {E, bound, noise, signal}`: E defaults to I (n×n), noise to 0, no signal means w = 0."""
    E = m.get("E", numbers, None)
    dist = Disturbance(np.eye(n) if E is None else E, m.get("bound", number), m.get("noise", number, 0.0))
    dist = dist.checked(n)
    signal = m.get("signal", lambda v, k: parse_signal(v, k, dist.n_w), None)
    m.done()
    return dist, signal


def _policy(v: Any, path: str) -> str:
    """One of POLICIES; YAML 1.1 reads a bare `off` as false, which means "off" here."""
    return "off" if v is False else choice(POLICIES)(v, path)


def _fraction(v: Any, path: str) -> float | str:
    """`auto` or a number in [0, 1]."""
    return v if v == "auto" else checked_fraction(number(v, path), path)


def _governor(v: Any, path: str) -> GovernorOptions:
    """`governor: spread` or `governor: {policy: spread, margin: measured}`."""
    if not isinstance(v, dict):
        return GovernorOptions(policy=_policy(v, path))
    m = KeyMap(v, path)
    out = GovernorOptions(policy=m.get("policy", _policy, "spread"),
                          margin=m.get("margin", choice(MARGINS), "apriori"),
                          jump_fraction=m.get("jump_fraction", _fraction, "auto"))
    m.done()
    return out


def _system(m: KeyMap, name: str) -> LTI:
    A, B, C = (m.get(k, numbers) for k in ("A", "B", "C"))
    m.done()
    return LTI(A, B, C, name)


def _certificate(m: KeyMap, problem: Problem) -> Certificate:
    M, K, a1 = m.get("M", numbers), m.get("K", numbers), m.get("a1", positive)
    given = {k: m.get(k, numbers, None) for k in ("P", "Q", "R", "S")}
    m.done()
    if any(v is None for v in given.values()):
        sel = select(problem)     # the paper's P, Q, R, S where the scenario leaves them out
        fill = {"P": sel.P, "Q": sel.Q.base, "S": sel.SR[0].base, "R": sel.SR[1].base}
        given = {k: (fill[k] if v is None else v) for k, v in given.items()}
    return Certificate.build(problem, M, K, a1, given["P"], given["Q"], given["R"], given["S"])


def _synthesis(m: KeyMap) -> SynthesisOptions:
    d = SynthesisOptions()
    a1_range = m.get("a1_range", lambda v, k: tuple(numbers(a_list(v, k), k, 1)), d.a1_range)
    if len(a1_range) != 2:
        raise InputError(f"synthesis.a1_range: expected [low, high], got {list(a1_range)}")
    opts = SynthesisOptions(
        objective=m.get("objective", choice(OBJECTIVES), d.objective),
        rate=m.get("rate", positive, None),
        drift_fraction=m.get("drift_fraction", positive, d.drift_fraction),
        a1_range=a1_range,
        a1_grid=m.get("a1_grid", integer, d.a1_grid),
        a1_refine=m.get("a1_refine", integer, d.a1_refine),
        solver=m.get("solver", choice(("clarabel", "scs")), None),
    )
    m.done()
    return opts


def _controller(m: KeyMap, problem: Problem) -> Controller:
    nr, mr = problem.abstract.n, problem.abstract.m
    kind = m.get("type", choice(("piecewise_gain", "profile", "ramp", "constant")))
    where = m.path
    if kind == "piecewise_gain":
        ctl: Controller = PiecewiseGain(nr, mr, m.get("thresholds", lambda v, k: numbers(a_list(v, k), k, 1)),
                                        m.get("gains", lambda v, k: numbers(a_list(v, k), k, 3)),
                                        m.get("component", integer, 0), where)
    elif kind == "profile":
        knots = []
        for i, knot in enumerate(m.get("knots", a_list)):
            km = KeyMap(knot, f"{where}.knots[{i}]")
            knots.append((km.get("t", number), km.get("u", numbers)))
            km.done()
        ctl = Profile(nr, mr, knots, where)
    elif kind == "ramp":
        if mr != 1:
            raise InputError(f"{where}.type: ramp needs m_r = 1, the abstract system has m_r = {mr}; use a profile")
        ctl = ramp_then_hold(nr, m.get("slope", number), m.get("until", positive))
    else:
        ctl = constant(nr, m.get("u", lambda v, k: as_vector(numbers(v, k), k, mr)))
    m.done()
    return ctl
