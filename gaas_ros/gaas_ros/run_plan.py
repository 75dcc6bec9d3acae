"""A run before any of its processes starts: the certified scenario (resolved and verified once; the nodes read
the same certificate from core/certified.py's cache), the checks that refuse what cannot run, the step warning,
and each process's command line."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Mapping

from .core.certified import certify
from .core.errors import GaasError, InputError
from .core.governor import GovernorOptions
from .core.relation import Relation
from .core.scenario import Scenario
from .ros.options import governor_names
from .run_description import LOOP, namespace, parameters, recorder_arguments


@dataclass(frozen=True)
class RunPlan:
    path: str                   # the certified scenario file the nodes get
    scenario: Scenario
    certificate_id: str
    relation: Relation
    v0: float                   # V_g at the scenario's initial state
    governor: GovernorOptions   # the scenario's, overridden by the run's options
    mode: str

    def step_warning(self, step: float) -> str:
        """Empty, or why `step` is larger than the sampled-data certificate admits for the run's jump fraction
        (core/governor.jump_fraction, which the planner and the interface use too); h* in the text is for the
        smallest fraction the run could take (`auto`: 0, any f certified)."""
        from .core.governor import jump_fraction
        from .core.sampled import step_warning

        f, how = jump_fraction(self.relation, step, self.governor, self.v0)
        text = step_warning(self.relation, self.v0, step, f, self.governor.fraction_to_certify())
        return f"{text}; the planner and the interface use the jump fraction f = {f:.3g}, {how}" if text else ""

    def check_step(self, step: float) -> None:
        """Refuse (raise) a step the governor cannot run at: the measured margin in lockstep needs a governable h."""
        if self.governor.measures and self.mode == "lockstep":
            from .core.governor import governable_step

            governable_step(self.relation, step)


def plan(scenario_path: str, values: Mapping[str, object], log: Callable[[str], None]) -> RunPlan:
    """Certify the scenario and check the run's options against it. Raises InputError, InfeasibleError, or
    GaasError for a failed verdict, before any node starts."""
    c = certify(scenario_path, log=log)
    v = c.verification
    if not v.passed:
        raise GaasError(f"{scenario_path}: the certificate fails {v.failures()} "
                        f"(`gaas verify {scenario_path}` shows every check); no node started")
    o = {k: values.get(k) for k in ("governor", "governor_margin", "governor_fraction") if values.get(k)}
    flags = governor_names(lambda opt: opt.flag)
    governor = c.scenario.governor.overridden(o.get("governor"), o.get("governor_margin"), o.get("governor_fraction"),
                                              flags)
    mode = str(values.get("mode") or "lockstep")
    governor.check_mode(mode, flags["margin"] if "governor_margin" in o else "governor.margin")
    signal = c.scenario.disturbance_signal
    if signal is not None and signal.state_dependent and values.get("method", "gaas") != "gaas":
        raise InputError(f"{scenario_path}: disturbance.signal worst_case runs live with --method gaas only "
                         "(the plant takes e and M from the gAAS certificate); `gaas compare` runs it per method")
    return RunPlan(c.path, c.scenario, c.id, c.relation, v.bounds.initial_value, governor, mode)


def commands(values: Mapping[str, object], scenario: str, step: float | None,
             ready_timeout: float) -> dict[str, list[str]]:
    """The arguments of each process (after the executable): the loop nodes' --ros-args, the recorder's."""
    opts = {**values, "scenario": scenario}
    params = parameters(opts)
    params["plant_simulator"]["ready_timeout"] = float(ready_timeout)
    ns = namespace({"namespace": values.get("namespace")})
    out = {name: ros_args(params[name], ns) for name in LOOP}
    rec = recorder_arguments(opts, scenario, {"method": str(values.get("method") or "gaas"),
                                              "mode": str(values.get("mode") or "lockstep"),
                                              "step": str(step or values.get("step") or "")})
    if rec:
        out["recorder"] = [*rec, *ros_args({}, ns)]
    return out


def ros_args(params: Mapping[str, object], ns: str) -> list[str]:
    args = ["--ros-args"]
    for k, v in params.items():
        args += ["-p", f"{k}:={v}"]
    return args + (["-r", f"__ns:={ns}"] if ns else [])
