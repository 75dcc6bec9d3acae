"""Issue 11 (4, live): the nodes gaas.launch.py describes, started as launch_ros's Node action starts them.

The launch package is not installable here: the launch file runs against the stand-ins of
tests/test_launch_description.py, and each Node it asks for is started the way launch_ros (jazzy,
launch_ros/actions/node.py) does it:

* the command: the Node's `prefix` (shlex-split), the executable found in the package's lib directory (ExecutableInPackage: `which` in
  <prefix>/lib/gaas_ros, where setup.cfg installs the console scripts; here the venv's bin, beside the
  interpreter), then `arguments`, then `--ros-args`, `-r __node:=NAME`, `-r __ns:=/NS` (only with a
  namespace), and `--params-file FILE` for each parameter dictionary;
* FILE: yaml.dump({KEY: {"ros__parameters": params}}, default_flow_style=False), KEY the node's full name
  /NS/NAME when name and namespace are both given, else "/**"; each string value is written as YAML and
  read back (normalize_parameter_dict, evaluate_parameter_dict), numbers and booleans are kept;
* the environment: the launching shell's (launch passes os.environ on) with the launch file's
  SetEnvironmentVariable applied;
* the end: the launch file's own OnProcessExit callback is called as each loop node exits; when it returns
  EmitEvent(Shutdown), every process still running gets SIGINT (ExecuteLocal on Shutdown). launch would send
  SIGTERM 5 s later (sigterm_timeout); a hang guard here only, since no test may depend on timing.
"""

from __future__ import annotations

import shlex
import shutil
import signal
import subprocess
import sys
import time
import types
from pathlib import Path

import pytest
import yaml

from gaas_ros.ros.run_report import delivered_counts
from gaas_ros.run_description import LOOP, RECORDED, parameters
from paths import CONFIG
from rosproc import Process, Watch, shell_env, unique_domain
from test_launch_description import launch_file

SCENARIO = CONFIG / "case_study_1.yaml"
DURATION = 3.0
STEP_TOPICS = ["abstract/state", "abstract/input", "plant/state", "plant/input", "interface/simulation_function",
               "interface/output_error", "/clock"]            # one message per step (lockstep)
HANG = 600.0           # s: hang guard only (a loaded, shared machine); nothing waits for a time to pass


def absolute(namespace: str | None) -> str | None:
    """launch_ros: make_namespace_absolute(prefix_namespace(None, ns)), without a ros_namespace to push."""
    if namespace is None:
        return None
    ns = namespace if namespace.startswith("/") else "/" + namespace
    return ns if ns == "/" else ns.rstrip("/")


def full_name(namespace: str | None, name: str | None) -> str | None:
    """launch_ros: prefix_namespace(namespace, name); None unless both are given (the node's name is then
    not fully specified, and its parameters go under "/**")."""
    ns = absolute(namespace)
    if ns is None or name is None:
        return None
    return f"{'' if ns == '/' else ns}/{name}"


def evaluated(name: str, value):
    """A parameter dictionary's value as launch_ros evaluates it: a string through YAML, numbers and booleans
    as they are (evaluate_parameter_dict raises TypeError on anything else)."""
    if isinstance(value, str):
        value = yaml.safe_load(yaml.dump(value))
    if type(value) not in (bool, int, float, str):
        raise TypeError(f"parameter {name}: launch_ros does not take a {type(value).__name__} ({value!r})")
    return value


def node_command(node, directory: Path) -> list[str]:
    kw = node.kwargs
    executable = shutil.which(kw["executable"], path=str(Path(sys.executable).parent))
    assert executable, f"no console script {kw['executable']} beside {sys.executable}"
    prefix = shlex.split(kw["prefix"]) if kw.get("prefix") else []      # launch: shlex-split, then the command
    command = [*prefix, executable, *(str(a) for a in kw.get("arguments") or []), "--ros-args"]
    if kw.get("name") is not None:
        command += ["-r", f"__node:={kw['name']}"]
    if absolute(kw.get("namespace")) is not None:
        command += ["-r", f"__ns:={absolute(kw['namespace'])}"]
    for k, params in enumerate(kw.get("parameters") or []):
        assert isinstance(params, dict), params          # the launch file gives dictionaries only
        key = full_name(kw.get("namespace"), kw.get("name")) or "/**"
        path = directory / f"launch_params_{kw['name']}_{k}"
        with open(path, "w") as h:
            yaml.dump({key: {"ros__parameters": {n: evaluated(n, v) for n, v in params.items()}}}, h,
                      default_flow_style=False)
        command += ["--params-file", str(path)]
    return command


def is_shutdown(lf, actions) -> bool:
    return any(isinstance(a, lf.kinds["EmitEvent"]) and isinstance(a.kwargs["event"], lf.kinds["Shutdown"])
               for a in actions or [])


def launch(values: dict[str, str], tmp_path: Path):
    """gaas.launch.py with these launch arguments, run to its end: (launch file, processes by node name, the
    on_exit results in exit order, the recorder's code after SIGINT or None if it did not exit, the run
    reports by process)."""
    with pytest.MonkeyPatch.context() as mp:
        lf = launch_file(mp, values)
    domain = unique_domain()
    env = {**shell_env(domain), **lf.environment}
    watch = Watch(domain, namespace=values.get("namespace", ""))
    procs = {name: Process([], domain, command=node_command(node, tmp_path), base=env)
             for name, node in lf.nodes.items()}             # in the launch file's order, all at once
    exits: list[tuple[str, int, bool]] = []                   # (node, exit code, the handler shut down)
    recorder_code = None
    try:
        end = time.monotonic() + HANG
        while not any(shut for *_, shut in exits) and time.monotonic() < end:
            for name in LOOP:
                if name not in {n for n, *_ in exits} and procs[name].popen.poll() is not None:
                    code = procs[name].wait(30)
                    event = types.SimpleNamespace(action=lf.nodes[name], returncode=code)
                    exits.append((name, code, is_shutdown(lf, lf.on_exit(lf.nodes[name])(event, None))))
            time.sleep(0.05)
        # Shutdown: SIGINT to every process still running (after a clean run: the recorder only)
        running = {n: p for n, p in procs.items() if p.popen.poll() is None}
        for p in running.values():
            p.popen.send_signal(signal.SIGINT)
        for name, p in running.items():
            try:
                code = p.wait(HANG)
            except subprocess.TimeoutExpired:
                continue                                      # still running: stopped below, None returned
            if name == "recorder":
                recorder_code = code
        reports = {n: watch.report(n, 30) for n in procs}
    finally:
        watch.close()
        for p in procs.values():
            if p.popen.poll() is None:
                p.stop()
    return lf, procs, exits, recorder_code, reports


@pytest.mark.parametrize("namespace", [None, "ns1"])
def test_the_launch_files_nodes_started_as_launch_ros_starts_them(tmp_path, namespace):
    from mcap.reader import make_reader

    bag = tmp_path / "out" / "run.mcap"                   # the launch file makes the directory
    values = {"scenario": str(SCENARIO), "duration": str(DURATION), "record": str(bag)}
    if namespace:
        values["namespace"] = namespace
    lf, procs, exits, recorder_code, reports = launch(values, tmp_path)
    out = {n: p.output for n, p in procs.items()}

    # the command lines are launch_ros's: the namespace's remapping only with a namespace, one params file
    # per loop node, keyed by its full name when it has a namespace
    for name, p in procs.items():
        args = p.popen.args[p.popen.args.index("--ros-args"):]
        assert args[:3] == ["--ros-args", "-r", f"__node:={name}"], args
        assert (f"__ns:=/{namespace}" in args) == bool(namespace) and sum("__ns:=" in a for a in args) <= 1, args
        assert args.count("--params-file") == (name != "recorder"), args
    for name in LOOP:             # the file launch_ros writes: the parameters of the run, typed as given
        written = yaml.safe_load(Path(procs[name].popen.args[-1]).read_text())
        key = f"/{namespace}/{name}" if namespace else "/**"
        assert written == {key: {"ros__parameters": parameters(values)[name]}}, written
    assert parameters(values)["plant_simulator"]["expected_subscribers"] == 3       # the recorder is a reader

    # every loop node exits 0 by itself; the launch file's handler shuts the launch down at the third exit only
    assert sorted(n for n, *_ in exits) == sorted(LOOP), out
    assert [(code, shut) for _, code, shut in exits] == [(0, False), (0, False), (0, True)], (exits, out)
    for name in LOOP:
        assert reports[name] is not None, out[name]              # its run report: it ended its run
    assert recorder_code == 0, out["recorder"]

    # steps: the duration from the params file, the step from the scenario (its own duration is 1200 s)
    h = yaml.safe_load(SCENARIO.read_text())["simulation"]["step"]
    steps = round(DURATION / h) + 1
    assert reports["interface"].relation["steps"] == steps, out["interface"]

    topics = [spec.split(":")[0] for spec in RECORDED]      # relative ones under the namespace, as resolved
    resolved = {t: t if t.startswith("/") else f"/{namespace}/{t}" if namespace else f"/{t}" for t in topics}
    with open(bag, "rb") as f:
        summary = make_reader(f).get_summary()
    channels = {ch.id: ch.topic for ch in summary.channels.values()}
    counts = {channels[c]: n for c, n in summary.statistics.channel_message_counts.items()}
    counts.update({t: 0 for t in channels.values() if t not in counts})
    assert set(counts) == set(resolved.values()), counts                 # every recorded topic, nothing else
    assert all(counts[resolved[t]] == steps for t in STEP_TOPICS), counts
    assert counts["/diagnostics"] >= 2, counts
    assert reports["recorder"].counts == counts, out["recorder"]
    # what the nodes report they published, every reader acknowledged, is what was recorded
    published = delivered_counts(reports, LOOP)
    assert published is not None, reports
    assert {t: published.get(t, 0) for t in counts} == counts, (published, counts)
