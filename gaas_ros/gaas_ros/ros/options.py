"""The one description of the run options and of the nodes' parameters: type, default, accepted values
(choices, a closed range), description and the nodes that get each. From it come the `gaas launch` flags
(cli.py), the launch file's arguments (launch/gaas.launch.py through run_description.py), the nodes'
ParameterDescriptors and `NODE --help` (ros/gaas_node.py, entry.py), and the one check of a value
(Option.check) that all of them use.

Only the standard library: the launch file imports it on a plain ROS 2 install.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from .names import LOOP, NODES

NUMBER = (int, float)
YAML_BOOLS = {False: ("off", "no", "false"), True: ("on", "yes", "true")}   # how YAML 1.1 reads these words


class OptionError(ValueError):
    """A value an Option refuses; the text names no source (the caller says: a parameter, a flag)."""


@dataclass(frozen=True)
class Option:
    """A run option (a `gaas launch --flag`, a launch argument) and the node parameter of the same name, or a
    node parameter only (launch=False). Every default, range, choice and description is written here once."""

    name: str                   # launch argument and parameter; `gaas launch --name` with '-' for '_'
    default: str                # as a launch argument ("": the scenario's value, or off; a node gets kind())
    description: str
    nodes: tuple[str, ...]      # nodes that get it as a parameter of the same name (none: used otherwise)
    kind: type = str            # the parameter's type: str, float, int or bool
    choices: tuple[str, ...] = ()
    bounds: tuple[float, float] | None = None     # closed interval of a number (for str: a number as text)
    launch: bool = True         # a run option; False: a node parameter only
    metavar: str | None = None
    positional: bool = False    # `gaas launch SCENARIO`: an argument, not a flag

    @property
    def flag(self) -> str:
        return self.name.upper() if self.positional else "--" + self.name.replace("_", "-")

    @property
    def node_default(self) -> object:
        """What a node declares: the default as `kind` ("" : kind's zero, read as 'the scenario's')."""
        if self.kind is bool:
            return self.default == "true"
        return self.kind(self.default) if self.default else self.kind()

    def allowed(self) -> str:
        """The accepted values as text: 'one of …', '[lo, hi]', or both."""
        parts = [" | ".join(self.choices)] if self.choices else []
        if self.bounds:
            parts.append(f"{'an integer' if self.kind is int else 'a number'} in [{self.bounds[0]:g}, {self.bounds[1]:g}]")
        return " or ".join(parts)

    def help(self) -> str:
        """The description with the accepted values and the default (for --help and the launch arguments)."""
        extra = [f"{self.kind.__name__}"]
        if self.allowed():
            extra.append(self.allowed())
        if not self.positional:
            extra.append(f"default {self.default!r}" if self.default else "default: empty")
        return f"{self.description} [{'; '.join(extra)}]"

    def check(self, value: object) -> object:
        """`value` (text from a command line or a launch argument, or a node parameter's value) as `kind`,
        or an OptionError saying what is accepted."""
        if self.kind is str:
            return self._check_text(value)
        if self.kind is bool:
            if isinstance(value, bool):
                return value
            if str(value).lower() in ("true", "false"):
                return str(value).lower() == "true"
            raise OptionError(f"expected true or false, got {value!r}")
        if isinstance(value, bool):
            raise OptionError(f"expected a number, got {value!r}")
        try:
            number = self.kind(value) if isinstance(value, str) or self.kind is float else value
        except (TypeError, ValueError):
            raise OptionError(f"expected {'an integer' if self.kind is int else 'a number'}, got {value!r}") from None
        if not isinstance(number, NUMBER) or (self.kind is int and number != int(number)):
            raise OptionError(f"expected {'an integer' if self.kind is int else 'a number'}, got {value!r}")
        return self._in_bounds(self.kind(number))

    def _check_text(self, value: object) -> str:
        if isinstance(value, bool):          # `-p governor:=off` arrives as YAML false: the word meant
            word = next((c for c in self.choices if c in YAML_BOOLS[value]), None)
            if word is None:
                raise OptionError(f"expected {self.allowed() or 'a string'}, got {value!r}")
            return word
        if not isinstance(value, (str, *NUMBER)):
            raise OptionError(f"expected {self.allowed() or 'a string'}, got {value!r}")
        text = value if isinstance(value, str) else str(value)      # `-p governor_fraction:=0.5`: a double
        if (text == "" and not self.default) or text in self.choices or (not self.choices and not self.bounds):
            return text
        if self.bounds:
            try:
                number = float(text)
            except ValueError:
                raise OptionError(f"expected {self.allowed()}, got {text!r}") from None
            self._in_bounds(number)
            return text
        raise OptionError(f"expected one of {', '.join(self.choices)}, got {text!r}")

    def _in_bounds(self, number: float) -> float:
        lo, hi = self.bounds or (-float("inf"), float("inf"))
        if not lo <= number <= hi:           # (also refuses nan)
            raise OptionError(f"{number:g} is outside [{lo:g}, {hi:g}]")
        return number


MODES = ("lockstep", "realtime")
EXECUTORS = ("lean", "standard")
LOOKAHEAD_MAX = 10      # lockstep: the planner's largest lookahead; a stamp further ahead is "from the future"

PARAMETERS = (
    Option("scenario", "", "scenario YAML file (the launch file's default: the package's case_study_1.yaml)", LOOP,
           positional=True),
    Option("mode", "lockstep", "lockstep (deterministic, the plant owns /clock) | realtime (wall-clock timers)",
           LOOP, choices=MODES),
    Option("method", "gaas", "interface: gaas | baseline (Girard & Pappas 2009, S = 0)", ("interface",),
           choices=("gaas", "baseline")),
    Option("record", "", "record every topic to this MCAP file (empty: no recording)", (), metavar="FILE.mcap"),
    Option("duration", "", "run length [s] (empty or 0: the scenario's simulation.duration)", LOOP, float,
           bounds=(0.0, 1e7)),
    Option("step", "", "control step h [s] (empty or 0: the scenario's simulation.step)", LOOP, float,
           bounds=(0.0, 10.0)),
    Option("governor", "", "planner's jump and rate governor (empty: the scenario's, else spread)", LOOP,
           choices=("off", "clip", "spread")),
    Option("governor_margin", "", "governor margin: the a-priori ω, or ω restarted from measured V_g (empty: "
           "the scenario's)", LOOP, choices=("apriori", "measured")),
    Option("governor_fraction", "", "jumps use at most this fraction of the Corollary's allowance; auto: the "
           "largest the sampled-data certificate admits at the step (empty: the scenario's, else auto)", LOOP,
           choices=("auto",), bounds=(0.0, 1.0), metavar="F|auto"),
    Option("namespace", "", "push every node (and its relative topics) into this namespace", ()),
    Option("executor", "lean", "spin loop of every node: lean (one reused wait set) | standard (rclpy's "
           "SingleThreadedExecutor)", NODES, choices=EXECUTORS),
    Option("lookahead", "1", "lockstep: steps the planner computes ahead of the plant (0: strictly in step)",
           ("abstract_planner",), int, bounds=(0, LOOKAHEAD_MAX), metavar="L"),
    Option("stale_timeout", "0.5", "realtime: age [s] after which a sample is stale (reported; the interface "
           "then applies stale_policy, the plant holds u)", ("interface", "plant_simulator"), float,
           bounds=(0.001, 3600.0), metavar="S"),
    Option("foreign_publishers", "refuse", "refuse: a loop topic's samples are used only from the node that "
           "should publish them (its name in this namespace, pinned to the GID of its first sample; any other "
           "publisher is reported once and refused) | accept: from any publisher (fault injection)", LOOP,
           choices=("refuse", "accept")),
    Option("stale_policy", "hold", "realtime, stale abstract samples: hold (the last valid u) | zero (u = 0)",
           ("interface",), choices=("hold", "zero")),
    Option("disturbance_scale", "", "multiplies the scenario's disturbance signal, e.g. 3 to push the run past w̄ "
           "on purpose (empty or 0: the signal's own scale)", ("plant_simulator",), float, bounds=(0.0, 1e6),
           metavar="K"),
    # node parameters only
    Option("autostart", "true", "configure and activate at start-up (plain ros2 run); false: wait for a "
           "lifecycle manager", LOOP, bool, launch=False),
    Option("qos_depth", "100", "history depth of the control-loop topics in realtime (lockstep keeps all: "
           "ros/qos.py)", LOOP, int, bounds=(1, 100000), launch=False),
    Option("expected_subscribers", "2", "plant/state subscribers to wait for before t0 (the planner and the "
           "interface; 3 with a recorder)", ("plant_simulator",), int, bounds=(0, 100), launch=False),
    Option("ready_timeout", "0", "seconds to wait for the peers before t0 (0: as long as it takes)",
           ("plant_simulator",), float, bounds=(0.0, 3600.0), launch=False),
    Option("step_timeout", "10", "lockstep: seconds without u_k after which the wait is reported (WARN, again "
           "every step_timeout); it waits on while the peers are in the graph", ("plant_simulator",), float,
           bounds=(0.01, 3600.0), launch=False),
)
BY_NAME = {o.name: o for o in PARAMETERS}
GOVERNOR = {"policy": "governor", "margin": "governor_margin", "jump_fraction": "governor_fraction"}  # its fields' options
OPTIONS = tuple(o for o in PARAMETERS if o.launch)       # the run options
OPTION_NAMES = tuple(o.name for o in OPTIONS)


def of_node(node: str) -> tuple[Option, ...]:
    """The parameters node `node` declares (the recorder: its command-line options of the same names)."""
    return tuple(o for o in PARAMETERS if node in o.nodes)


def node_help(node: str) -> str:
    """`NODE --help`: the node's parameters (name, type, default, accepted values, description)."""
    lines = [f"usage: ros2 run gaas_ros {node} --ros-args [-p NAME:=VALUE ...]", "",
             f"parameters of {node} (ROS parameters, read-only; `gaas launch` and gaas.launch.py set the run "
             "options):"]
    for o in of_node(node):
        lines.append(f"  {o.name} ({o.kind.__name__}, default {o.node_default!r}"
                     + (f"; {o.allowed()}" if o.allowed() else "") + ")")
        lines.append(f"      {o.description}")
    return "\n".join(lines)


def governor_names(where: Callable[[Option], str]) -> dict[str, str]:
    """The governor's fields (core/governor.GovernorOptions) named as the user set them (`where`: a flag, a
    parameter), for the errors of GovernorOptions.overridden."""
    return {field: where(BY_NAME[name]) for field, name in GOVERNOR.items()}


def checked(values: dict[str, object], where: Callable[[Option], str] = lambda o: o.flag) -> dict[str, object]:
    """`values` (run options) each checked by its Option; a ValueError names the option as `where` gives it."""
    unknown = set(values) - set(OPTION_NAMES)
    if unknown:
        raise ValueError(f"unknown run options {sorted(unknown)}; expected some of {OPTION_NAMES}")
    out = {}
    for k, v in values.items():
        o = BY_NAME[k]
        try:
            out[k] = None if v is None or v == "" else o.check(v)
        except OptionError as exc:
            raise ValueError(f"{where(o)}: {exc}") from None
    return out


DOCS_BEGIN, DOCS_END = "<!-- options:{} (generated: python -m gaas_ros.ros.options FILE.md) -->", "<!-- /options -->"


def markdown(table: str) -> str:
    """A docs table of the description: 'arguments' (the run options) or 'parameters' (the nodes')."""
    def cell(text: str) -> str:
        return text.replace("|", "\\|")

    if table == "arguments":
        rows = ["| argument | `gaas launch` | default | accepts | meaning |", "|---|---|---|---|---|"]
        rows += [f"| `{o.name}` | `{o.flag}` | {f'`{o.default}`' if o.default else '—'} | {cell(o.allowed())} | "
                 f"{cell(o.description)} |" for o in OPTIONS]
    else:
        rows = ["| parameter | nodes | type | default | accepts | meaning |", "|---|---|---|---|---|---|"]
        rows += [f"| `{o.name}` | {', '.join(o.nodes) if set(o.nodes) != set(LOOP) else 'all three'} | "
                 f"{o.kind.__name__} | `{o.node_default!r}` | {cell(o.allowed())} | {cell(o.description)} |"
                 for o in PARAMETERS if set(o.nodes) & set(LOOP)]
    return "\n".join(rows)


def with_tables(text: str) -> str:
    """`text` (a markdown file) with each generated table between its markers written anew."""
    for table in ("arguments", "parameters"):
        begin = DOCS_BEGIN.format(table)
        head, found, rest = text.partition(begin + "\n")
        if not found:
            raise ValueError(f"no {begin!r} line")
        _, end, tail = rest.partition(DOCS_END)
        if not end:
            raise ValueError(f"no {DOCS_END!r} after {begin!r}")
        text = f"{head}{begin}\n{markdown(table)}\n{DOCS_END}{tail}"
    return text


if __name__ == "__main__":      # python -m gaas_ros.ros.options docs/ros2.md: rewrite its tables
    import sys
    from pathlib import Path

    for name in sys.argv[1:]:
        Path(name).write_text(with_tables(Path(name).read_text()))
