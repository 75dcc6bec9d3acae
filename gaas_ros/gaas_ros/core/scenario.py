"""Scenario files (YAML): systems, ε, b, a certificate or synthesis options, controller, simulation.

Every key is checked: an unknown key or a wrong type is an InputError naming its path, e.g.
`controller.gains[2]`.
"""

from __future__ import annotations

import math
import reprlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np
import yaml

from . import certificate as cf
from .certificate import Certificate
from .controllers import Controller, PiecewiseGain, Profile, constant, ramp_then_hold
from .errors import InputError
from .governor import MARGINS, POLICIES, GovernorOptions, checked_fraction
from .selection import select
from .simulation import Initial, SimOptions
from .synthesis import SynthesisOptions, SynthesisResult, synthesize
from .systems import LTI, Problem, as_vector
from .verification import INPUT_FORMS


class _Map:
    """Reads a mapping key by key and rejects what is left over."""

    def __init__(self, data: Any, path: str) -> None:
        if not isinstance(data, dict):
            raise InputError(f"{path or 'scenario'}: expected a mapping, got {type(data).__name__}")
        self.data, self.path, self.used = data, path, set()

    def key(self, k: str) -> str:
        return f"{self.path}.{k}" if self.path else k

    def get(self, k: str, conv: Callable[[Any, str], Any], default: Any = ..., ) -> Any:
        self.used.add(k)
        if k not in self.data:
            if default is ...:
                raise InputError(f"{self.key(k)}: required key is missing")
            return default
        return conv(self.data[k], self.key(k))

    def has(self, k: str) -> bool:
        return k in self.data

    def done(self) -> None:
        extra = sorted(set(map(str, self.data)) - self.used)
        if extra:
            name = extra[0] if extra[0].isprintable() and extra[0].strip() == extra[0] != "" else repr(extra[0])
            raise InputError(f"{self.key(name)}: unknown key (allowed: {', '.join(sorted(self.used))})")


_SHORT = reprlib.Repr()
_SHORT.maxstring, _SHORT.maxother, _SHORT.maxlist, _SHORT.maxdict, _SHORT.maxlevel = 40, 40, 4, 4, 2


def _show(v: Any) -> str:
    """`type value`, shortened, for messages: one line even for long strings and big structures."""
    return f"{type(v).__name__} {_SHORT.repr(v)}"


def _complex_text(v: str) -> bool:
    try:
        complex(v.replace(" ", ""))
    except ValueError:
        return False
    return "j" in v.lower()


def _number(v: Any, path: str) -> float:
    if isinstance(v, complex) or (isinstance(v, str) and _complex_text(v)):
        raise InputError(f"{path}: expected a real number, got the complex value {_SHORT.repr(v)} "
                         "(complex numbers are not allowed)")
    if isinstance(v, str) and _float_text(v):
        raise InputError(f"{path}: expected a number, got the string {_SHORT.repr(v)} (write it without quotes; "
                         "YAML reads an exponent without a dot, like 1e-3, as text: write 1.0e-3)")
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise InputError(f"{path}: expected a number, got {_show(v)}")
    try:
        x = float(v)
    except OverflowError:
        raise InputError(f"{path}: expected a finite number, got an integer beyond the float range "
                         f"({v.bit_length()} bits)") from None
    if not math.isfinite(x):
        raise InputError(f"{path}: expected a finite number, got {x}")
    return x


def _float_text(v: str) -> bool:
    try:
        float(v)
    except ValueError:
        return False
    return True


def _positive(v: Any, path: str) -> float:
    x = _number(v, path)
    if x <= 0:
        raise InputError(f"{path}: expected a positive number, got {x}")
    return x


def _int(v: Any, path: str) -> int:
    if isinstance(v, bool) or not isinstance(v, int):
        raise InputError(f"{path}: expected an integer, got {_show(v)}")
    return v


def _str(v: Any, path: str) -> str:
    if not isinstance(v, str):
        raise InputError(f"{path}: expected a string, got {_show(v)}")
    return v


def _bool(v: Any, path: str) -> bool:
    if not isinstance(v, bool):
        raise InputError(f"{path}: expected true or false, got {_show(v)}")
    return v


def _choice(options: tuple[str, ...]) -> Callable[[Any, str], str]:
    def conv(v: Any, path: str) -> str:
        s = _str(v, path)
        if s not in options:
            raise InputError(f"{path}: expected one of {', '.join(options)}, got {_SHORT.repr(s)}")
        return s
    return conv


def _numbers(v: Any, path: str, levels: int = 2) -> Any:
    """A number or lists of numbers nested at most `levels` deep (2: a matrix); checked entry by entry."""
    if isinstance(v, list):
        if levels == 0:
            raise InputError(f"{path}: expected a number, got a list (nested too deeply: a matrix is a list "
                             "of rows, [[a, b], [c, d]])")
        return [_numbers(x, f"{path}[{i}]", levels - 1) for i, x in enumerate(v)]
    return _number(v, path)


def _floats(a: np.ndarray) -> str:
    return "[" + ", ".join(f"{x:.6g}" for x in a) + "]"


def _list(v: Any, path: str) -> list:
    if not isinstance(v, list):
        raise InputError(f"{path}: expected a list, got {_show(v)}")
    return v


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

    def initial_state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(x0, x̂0, û0) with û0 from the controller (initial.uhat, if given, was checked against it)."""
        return self.initial.x, self.initial.xhat, self.controller.value(self.initial.t0, self.initial.xhat)

    def resolve(self, progress: Callable[[int, int, str], None] | None = None
                ) -> tuple[Problem, Certificate, float, SynthesisResult | None]:
        """(problem, certificate, r̄max, synthesis result or None): synthesizes if the scenario asks."""
        if self.certificate is not None:
            return self.problem, self.certificate, self.drift_budget(self.certificate), None
        assert self.synthesis is not None
        result = synthesize(self.problem, self.synthesis, progress)
        return result.problem, result.certificate, result.verification.bounds.rbar_max, result

    def drift_budget(self, cert: Certificate) -> float:
        """r̄max: the scenario's, or the whole budget a1 ε / 2."""
        return self.rbar_max if self.rbar_max is not None else cf.drift_budget(cert.a1, self.problem.epsilon)


def write_certified(source: str | Path, problem: Problem, cert: Certificate, output: str | Path,
                    rbar_max: float | None = None) -> None:
    """Copy the scenario file with `cert` (and its ε, and r̄max if given) in place of the synthesis options."""
    data = yaml.safe_load(Path(source).read_text())
    data.pop("synthesis", None)
    data["epsilon"] = float(problem.epsilon)
    if rbar_max is not None:        # synthesis.drift_fraction < 1: keep the room it left for jumps
        data["budget"] = {"rbar_max": float(rbar_max)}
    data["certificate"] = cert.to_dict()
    Path(output).write_text(yaml.safe_dump(data, sort_keys=False, allow_unicode=True))


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(f"{path}: cannot read the scenario file ({exc.strerror})") from exc
    except UnicodeDecodeError as exc:
        raise InputError(f"{path}: not UTF-8 text (byte {exc.start}: {exc.reason})") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise InputError(f"{path}: not valid YAML ({_yaml_reason(exc)})") from None
    except RecursionError:
        raise InputError(f"{path}: not valid YAML (nested too deeply)") from None
    try:
        return parse_scenario(data, source=str(p))
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None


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


def parse_scenario(data: Any, source: str = "<dict>") -> Scenario:
    top = _Map(data, "")
    name = top.get("name", _str, Path(source).stem)
    description = top.get("description", _str, "")
    concrete = _system(top.get("concrete", lambda v, k: _Map(v, k)), "concrete")
    abstract = _system(top.get("abstract", lambda v, k: _Map(v, k)), "abstract")
    epsilon = top.get("epsilon", _positive)
    b = top.get("input_bound", _positive)
    bounds = top.get("abstract_bounds", lambda v, k: _Map(v, k), None)
    xhat_max = uhat_max = None
    if bounds is not None:
        xhat_max = bounds.get("xhat_max", _positive, None)
        uhat_max = bounds.get("uhat_max", _positive, None)
        bounds.done()
    problem = Problem(concrete, abstract, epsilon, b, xhat_max, uhat_max)
    budget = top.get("budget", lambda v, k: _Map(v, k), None)
    rbar_max = None
    if budget is not None:
        rbar_max = budget.get("rbar_max", _positive, None)
        budget.done()
    input_form = top.get("input_form", _choice(INPUT_FORMS), "exact")
    cert_map = top.get("certificate", lambda v, k: _Map(v, k), None)
    syn_map = top.get("synthesis", lambda v, k: _Map(v, k), None)
    if (cert_map is None) == (syn_map is None):
        raise InputError("certificate / synthesis: give exactly one of them (a certificate to verify, "
                         "or synthesis options)")
    cert = _certificate(cert_map, problem) if cert_map is not None else None
    syn = _synthesis(syn_map) if syn_map is not None else None
    controller = _controller(top.get("controller", lambda v, k: _Map(v, k)), problem)
    init = top.get("initial", lambda v, k: _Map(v, k))
    initial = Initial(init.get("x", lambda v, k: as_vector(_numbers(v, k), k, concrete.n)),
                      init.get("xhat", lambda v, k: as_vector(_numbers(v, k), k, abstract.n)),
                      init.get("t0", _number, 0.0))
    uhat0 = init.get("uhat", lambda v, k: as_vector(_numbers(v, k), k, abstract.m), None)
    init.done()
    if uhat0 is not None:
        u0 = controller.value(initial.t0, initial.xhat)
        if not np.allclose(uhat0, u0, rtol=1e-9, atol=1e-9):
            raise InputError(f"initial.uhat: the controller gives û(t0) = {_floats(u0)}, "
                             f"the scenario says {_floats(uhat0)}")
    sim = top.get("simulation", lambda v, k: _Map(v, k), None)
    options = SimOptions()
    if sim is not None:
        options = SimOptions(duration=sim.get("duration", _positive, options.duration),
                             mode=sim.get("mode", _choice(("continuous", "sampled")), options.mode),
                             step=sim.get("step", _positive, options.step),
                             output_step=sim.get("output_step", _positive, options.output_step),
                             saturate=sim.get("saturate", _bool, options.saturate))
        sim.done()
    governor = top.get("governor", _governor, GovernorOptions())
    top.done()
    return Scenario(name, description, problem, cert, syn, rbar_max, input_form, controller, initial, uhat0,
                    options, source, governor)


def _policy(v: Any, path: str) -> str:
    """One of POLICIES; YAML 1.1 reads a bare `off` as false, which means "off" here."""
    return "off" if v is False else _choice(POLICIES)(v, path)


def _fraction(v: Any, path: str) -> float | str:
    """`auto` or a number in [0, 1]."""
    return v if v == "auto" else checked_fraction(_number(v, path), path)


def _governor(v: Any, path: str) -> GovernorOptions:
    """`governor: spread` or `governor: {policy: spread, margin: measured}`."""
    if not isinstance(v, dict):
        return GovernorOptions(policy=_policy(v, path))
    m = _Map(v, path)
    out = GovernorOptions(policy=m.get("policy", _policy, "spread"),
                          margin=m.get("margin", _choice(MARGINS), "apriori"),
                          jump_fraction=m.get("jump_fraction", _fraction, "auto"))
    m.done()
    return out


def _system(m: _Map, name: str) -> LTI:
    A, B, C = (m.get(k, _numbers) for k in ("A", "B", "C"))
    m.done()
    return LTI(A, B, C, name)


def _certificate(m: _Map, problem: Problem) -> Certificate:
    M, K, a1 = m.get("M", _numbers), m.get("K", _numbers), m.get("a1", _positive)
    given = {k: m.get(k, _numbers, None) for k in ("P", "Q", "R", "S")}
    m.done()
    if any(v is None for v in given.values()):
        sel = select(problem)     # the paper's P, Q, R, S where the scenario leaves them out
        fill = {"P": sel.P, "Q": sel.Q.base, "S": sel.SR[0].base, "R": sel.SR[1].base}
        given = {k: (fill[k] if v is None else v) for k, v in given.items()}
    return Certificate.build(problem, M, K, a1, given["P"], given["Q"], given["R"], given["S"])


def _synthesis(m: _Map) -> SynthesisOptions:
    d = SynthesisOptions()
    a1_range = m.get("a1_range", lambda v, k: tuple(_numbers(_list(v, k), k, 1)), d.a1_range)
    if len(a1_range) != 2:
        raise InputError(f"synthesis.a1_range: expected [low, high], got {list(a1_range)}")
    opts = SynthesisOptions(
        objective=m.get("objective", _choice(("max_rate", "min_epsilon")), d.objective),
        rate=m.get("rate", _positive, None),
        drift_fraction=m.get("drift_fraction", _positive, d.drift_fraction),
        a1_range=a1_range,
        a1_grid=m.get("a1_grid", _int, d.a1_grid),
        a1_refine=m.get("a1_refine", _int, d.a1_refine),
        solver=m.get("solver", _choice(("clarabel", "scs")), None),
    )
    m.done()
    return opts


def _controller(m: _Map, problem: Problem) -> Controller:
    nr, mr = problem.abstract.n, problem.abstract.m
    kind = m.get("type", _choice(("piecewise_gain", "profile", "ramp", "constant")))
    where = m.path
    if kind == "piecewise_gain":
        ctl: Controller = PiecewiseGain(nr, mr, m.get("thresholds", lambda v, k: _numbers(_list(v, k), k, 1)),
                                        m.get("gains", lambda v, k: _numbers(_list(v, k), k, 3)),
                                        m.get("component", _int, 0), where)
    elif kind == "profile":
        knots = []
        for i, knot in enumerate(m.get("knots", _list)):
            km = _Map(knot, f"{where}.knots[{i}]")
            knots.append((km.get("t", _number), km.get("u", _numbers)))
            km.done()
        ctl = Profile(nr, mr, knots, where)
    elif kind == "ramp":
        if mr != 1:
            raise InputError(f"{where}.type: ramp needs m_r = 1, the abstract system has m_r = {mr}; use a profile")
        ctl = ramp_then_hold(nr, m.get("slope", _number), m.get("until", _positive))
    else:
        ctl = constant(nr, m.get("u", lambda v, k: as_vector(_numbers(v, k), k, mr)))
    m.done()
    return ctl
