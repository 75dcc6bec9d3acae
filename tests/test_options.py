"""Issue 24: one description of the run options and the nodes' parameters (gaas_ros/ros/options.py). Each value
is checked by its Option in one way, wherever it comes from; `NODE --help` prints the node's parameters without
starting rclpy; an error in an override names the flag or the parameter the user set, not the scenario key."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from gaas_ros.cli import build_parser
from gaas_ros.core.errors import InputError
from gaas_ros.core.governor import GovernorOptions
from gaas_ros.launcher import Launch
from gaas_ros.ros.options import (BY_NAME, OPTIONS, PARAMETERS, OptionError, governor_names, markdown, of_node,
                                  with_tables)

from paths import CONFIG, ROOT

CASE1 = str(CONFIG / "case_study_1.yaml")
SCRIPTS = Path(sys.executable).parent          # the installed console scripts (.venv/bin)
FLAGS = governor_names(lambda o: o.flag)


def launch_parser():
    return build_parser()._subparsers._group_actions[0].choices["launch"]


@pytest.mark.parametrize("name, value, want", [
    ("governor_fraction", "auto", "auto"), ("governor_fraction", 0.5, "0.5"), ("governor", False, "off"),
    ("lookahead", "3", 3), ("lookahead", 2.0, 2), ("duration", 2, 2.0), ("autostart", "false", False),
])
def test_a_value_is_taken_as_its_type(name, value, want):
    got = BY_NAME[name].check(value)
    assert got == want and type(got) is type(want)


@pytest.mark.parametrize("name, value, text", [
    ("governor_fraction", "1.5", "1.5 is outside [0, 1]"),
    ("governor_fraction", "most", "expected auto or a number in [0, 1], got 'most'"),
    ("lookahead", 11, "11 is outside [0, 10]"), ("lookahead", 2.5, "expected an integer, got 2.5"),
    ("stale_timeout", "nan", "nan is outside [0.001, 3600]"), ("step", True, "expected a number, got True"),
    ("mode", "fast", "expected one of lockstep, realtime, got 'fast'"), ("mode", "", "got ''"),
    ("governor", True, "expected off | clip | spread, got True"), ("autostart", "maybe", "expected true or false"),
])
def test_a_bad_value_is_refused_saying_what_is_accepted(name, value, text):
    with pytest.raises(OptionError) as exc:
        BY_NAME[name].check(value)
    assert text in str(exc.value)


def test_the_table_is_consistent():
    assert len({o.name for o in PARAMETERS}) == len(PARAMETERS)
    for o in PARAMETERS:
        assert o.check(o.default) == o.node_default if o.default else o.node_default == o.kind()
        assert o.kind in (str, float, int, bool) and len(o.description) > 10
    assert [o.name for o in OPTIONS] == [o.name for o in PARAMETERS if o.launch]
    assert {o.name for o in of_node("abstract_planner")} >= {"scenario", "lookahead", "autostart"}


def test_the_description_imports_with_the_standard_library_only():
    """The launch file imports run_description (and so ros/options.py) on a plain ROS 2 install: -S, no
    site-packages, must do."""
    r = subprocess.run([sys.executable, "-S", "-c", "import sys; import gaas_ros.run_description; "
                        "print(sorted(m for m in sys.modules if m.startswith('gaas_ros')))"],
                       capture_output=True, text=True, env={**os.environ, "PYTHONPATH": str(ROOT / "gaas_ros")}, timeout=60)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["['gaas_ros',", "'gaas_ros.ros',", "'gaas_ros.ros.names',", "'gaas_ros.ros.options',",
                                "'gaas_ros.run_description']"]


def test_gaas_launch_flags_are_the_options():
    actions = {a.dest: a for a in launch_parser()._actions}
    for o in OPTIONS:
        a = actions[o.name]
        assert a.option_strings == ([] if o.positional else [o.flag]) and a.help == o.help()
        assert a.default == (o.check(o.default) if o.default else None)


def test_the_docs_tables_are_the_description():
    text = (ROOT / "docs" / "ros2.md").read_text()
    assert with_tables(text) == text, "docs/ros2.md: run `python -m gaas_ros.ros.options docs/ros2.md`"
    assert markdown("parameters") in text and "| `lookahead` | `--lookahead` | `1` | an integer in [0, 10] |" in text


@pytest.mark.parametrize("args, text", [
    (["--governor-fraction", "1.5"], "argument --governor-fraction: 1.5 is outside [0, 1]"),
    (["--lookahead", "11"], "argument --lookahead: 11 is outside [0, 10]"),
    (["--stale-timeout", "0"], "argument --stale-timeout: 0 is outside [0.001, 3600]"),
    (["--disturbance-scale", "-1"], "argument --disturbance-scale: -1 is outside [0, 1e+06]"),
    (["--mode", "fast"], "argument --mode: expected one of lockstep, realtime, got 'fast'"),
])
def test_a_bad_gaas_launch_flag_is_named(args, text, capsys):
    with pytest.raises(SystemExit) as exc:
        build_parser().parse_args(["launch", CASE1, *args])
    assert exc.value.code == 2 and text in capsys.readouterr().err


def test_launch_checks_the_options_it_is_given():
    with pytest.raises(InputError, match=r"^--lookahead: 11 is outside \[0, 10\]$"):
        Launch(CASE1, {"lookahead": 11})
    with pytest.raises(InputError, match=r"^unknown run options \['ready_timeout'\]"):
        Launch(CASE1, {"ready_timeout": 3})            # a node parameter, not a run option
    launch = Launch(CASE1, {"lookahead": "3", "stale_timeout": "0.2"})
    assert launch.lookahead == 3 and launch.options()["stale_timeout"] == 0.2
    assert launch.options()["mode"] == "lockstep" and launch.options()["duration"] is None


def test_an_override_error_names_the_flag_the_user_set():
    """The governor's own checks name its scenario keys (governor.margin, governor.jump_fraction); when the
    value came from a flag or a parameter, the error names that instead (or says which override met the
    scenario's value)."""
    scenario = GovernorOptions("spread", "apriori", 0.5)
    with pytest.raises(InputError, match=r"^--governor-margin: 'measured' needs mode 'lockstep'"):
        GovernorOptions("spread", "measured").check_mode("realtime", FLAGS["margin"])
    with pytest.raises(InputError, match=r"^--governor-fraction: 0.5 < 1 needs margin 'apriori'"):
        GovernorOptions().overridden(None, "measured", "0.5", FLAGS)
    with pytest.raises(InputError, match=r"^governor.jump_fraction: 0.5 < 1 .*\(with --governor-margin measured\)$"):
        scenario.overridden(None, "measured", None, FLAGS)
    parameters = governor_names(lambda o: f"parameter {o.name}")
    with pytest.raises(InputError, match=r"^parameter governor_fraction: expected 'auto' or a number"):
        scenario.overridden(None, None, "most", parameters)
    with pytest.raises(InputError, match=r"^parameter governor: expected one of"):
        scenario.overridden("sometimes", None, None, parameters)


def test_gaas_launch_names_its_flag_in_a_governor_error(tmp_path):
    """Refused before any node starts: measured needs lockstep; the error names --governor-margin (it named
    the scenario key governor.margin, which the user had not written)."""
    r = subprocess.run([sys.executable, "-m", "gaas_ros.cli", "launch", CASE1, "--mode", "realtime",
                        "--governor-margin", "measured"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 2, r.stdout + r.stderr
    assert "gaas launch: error: --governor-margin: 'measured' needs mode 'lockstep'" in r.stderr
    assert "governor.margin" not in r.stderr and "started" not in r.stdout
    with pytest.raises(InputError, match=r"^--governor-fraction: 0.5 < 1 needs margin 'apriori'"):
        Launch(CASE1, {"governor_margin": "measured", "governor_fraction": "0.5"}).certified_scenario()


def test_gaas_simulate_names_its_flag_in_a_governor_error(capsys):
    from gaas_ros.cli import main

    assert main(["simulate", CASE1, "--mode", "continuous", "--governor-margin", "measured"]) == 2
    assert "gaas simulate: error: --governor-margin: 'measured' needs simulation.mode 'sampled'" in capsys.readouterr().err


def _poisoned(tmp_path: Path) -> dict[str, str]:
    """An environment in which importing rclpy fails: what --help must not do."""
    (tmp_path / "rclpy").mkdir(exist_ok=True)
    (tmp_path / "rclpy" / "__init__.py").write_text("raise ImportError('rclpy imported')\n")
    return {**os.environ, "PYTHONPATH": str(tmp_path), "ROS_DOMAIN_ID": "231"}


@pytest.mark.parametrize("node", ["abstract_planner", "interface", "plant_simulator"])
@pytest.mark.parametrize("flag", ["--help", "-h"])
def test_node_help_lists_its_parameters_without_rclpy(node, flag, tmp_path):
    env = _poisoned(tmp_path)
    r = subprocess.run([str(SCRIPTS / node), flag], capture_output=True, text=True, env=env, timeout=60)
    assert r.returncode == 0 and r.stderr == "", r.stdout + r.stderr
    for o in of_node(node):
        line = f"  {o.name} ({o.kind.__name__}, default {o.node_default!r}" + (f"; {o.allowed()}" if o.allowed() else "")
        assert line in r.stdout and o.description in r.stdout, o.name
    assert "gaas-teardown" not in r.stdout
    # the poison works: without --help the node imports rclpy
    r = subprocess.run([str(SCRIPTS / node), "--ros-args", "-p", "autostart:=false"], capture_output=True,
                       text=True, env=env, timeout=60)
    assert r.returncode != 0 and "rclpy imported" in r.stderr


@pytest.mark.parametrize("flag", ["--help", "-h"])
def test_recorder_help_is_its_command_line_without_rclpy(flag, tmp_path):
    r = subprocess.run([str(SCRIPTS / "recorder"), flag], capture_output=True, text=True, env=_poisoned(tmp_path),
                       timeout=60)
    assert r.returncode == 0 and r.stdout.startswith("usage: gaas bag record"), r.stdout + r.stderr
    assert "--executor {lean,standard}" in r.stdout and BY_NAME["executor"].description[:30] in r.stdout
