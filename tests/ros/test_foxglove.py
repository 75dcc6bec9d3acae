"""Recordings open in Foxglove: a live run decoded with Foxglove's own libraries (tests/foxglove/decode.mjs
under Node.js), compared with the Python readers; the shipped layout plots fields that the recording has."""

from __future__ import annotations

import dataclasses
import json
import math
import re
import subprocess
from collections import Counter
from pathlib import Path
from typing import NamedTuple

import pytest
import yaml

from gaas_ros.bag.definitions import SEPARATOR, full_definition, msg_text
from gaas_ros.ros.run_report import delivered_counts
from gaas_ros.run_description import LOOP, parameters, recorder_arguments
from paths import CONFIG, ROOT
from reference import jump_steps
from rosproc import Watch, ros2_run, unique_domain

FOXGLOVE = ROOT / "tests" / "foxglove"
LAYOUT = CONFIG / "foxglove_layout.json"
SCENARIO = CONFIG / "case_study_1.yaml"
STEP_TOPICS = ["/abstract/state", "/abstract/input", "/plant/state", "/plant/input",
               "/interface/simulation_function", "/interface/output_error", "/clock"]
# the built-in panel types of Foxglove (foxglove/studio packages/studio-base/src/panels/index.ts)
PANEL_TYPES = {"3D", "DiagnosticStatusPanel", "DiagnosticSummary", "ImageViewPanel", "Indicator", "Gauge", "Teleop",
               "map", "Parameters", "Plot", "Publish", "RawMessages", "RosOut", "StateTransitions", "Table",
               "URDFViewer", "TopicGraph", "SourceInfo", "GlobalVariableSliderPanel", "NodePlayground", "Tab",
               "website"}


def decode(bag: Path, messages: bool = False) -> subprocess.CompletedProcess:
    """tests/foxglove/decode.mjs on a recording (Foxglove's MCAP reader and ROS 2 decoders)."""
    assert (FOXGLOVE / "node_modules" / ".gaas-stamp").is_file(), (
        f"Foxglove's decoders are not installed in {FOXGLOVE / 'node_modules'}: run the tests with ./run test, "
        "which installs them with npm ci")
    return subprocess.run(["node", str(FOXGLOVE / "decode.mjs"), str(bag), *(["--messages"] if messages else [])],
                          capture_output=True, text=True, timeout=600, cwd=FOXGLOVE)


# --- Foxglove message paths (FoxQL): the subset the layout uses -------------------------------------------------

PATH_TOKEN = re.compile(r"""\.(?P<field>[A-Za-z_]\w*)
                          |\[(?P<index>-?\d+)\]
                          |\[(?P<start>-?\d*):(?P<stop>-?\d*)\]
                          |\{(?P<key>[A-Za-z_]\w*)==(?P<literal>"(?:[^"\\]|\\.)*"|-?\d+(?:\.\d+)?)\}""", re.X)


# A path may end in one math modifier, applied to the number Foxglove's Plot makes of each value.
MODIFIERS = {"negative": lambda v: -v, "abs": abs}


def split_modifier(path: str) -> tuple[str, str | None]:
    m = re.fullmatch(r"(.*)\.@(\w+)", path)
    if not m:
        return path, None
    if m[2] not in MODIFIERS:
        raise ValueError(f"message path {path!r}: modifier @{m[2]} is not one this check knows")
    return m[1], m[2]


def parse_path(path: str) -> tuple[str, list[re.Match]]:
    """`/topic.field[0]`, `[:]` slices and `{field=="value"}` filters → (topic, tokens); a modifier is ignored."""
    path = split_modifier(path)[0]
    m = re.match(r"/[^.\[{]*", path)
    if not m:
        raise ValueError(f"message path {path!r} does not start with a topic")
    tokens, pos = [], m.end()
    while pos < len(path):
        t = PATH_TOKEN.match(path, pos)
        if not t:
            raise ValueError(f"message path {path!r}: cannot parse {path[pos:]!r}")
        tokens.append(t)
        pos = t.end()
    return m.group(0), tokens


def path_values(path: str, message: dict) -> list:
    """The values a message path picks from one decoded message; a field the message lacks is an error."""
    _, tokens = parse_path(path)
    values = [message]
    for t in tokens:
        out = []
        for v in values:
            if t["field"]:
                if not isinstance(v, dict) or t["field"] not in v:
                    raise KeyError(f"{path!r}: no field {t['field']!r} in {json.dumps(v)[:200]}")
                out.append(v[t["field"]])
            elif t["index"]:
                i = int(t["index"])
                out += [v[i]] if -len(v) <= i < len(v) else []
            elif t["key"]:
                if t["key"] not in v:
                    raise KeyError(f"{path!r}: no field {t['key']!r} to filter on in {json.dumps(v)[:200]}")
                if v[t["key"]] == json.loads(t["literal"]):
                    out.append(v)
            else:
                out += v[int(t["start"]) if t["start"] else None:int(t["stop"]) if t["stop"] else None]
        values = out
    modifier = split_modifier(path)[1]
    return [MODIFIERS[modifier](float(v)) for v in values] if modifier else values


# --- a live run --------------------------------------------------------------------------------------------------

class Recording(NamedTuple):
    bag: Path
    steps: int                      # the interface's steps (its summary)
    published: dict[str, int]       # per topic, summed over the three nodes' run reports
    recorded: dict[str, int]        # per topic, the recorder's run report


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    """Case study 1 for 20 s, lockstep, recorded: the four console scripts as `ros2 run gaas_ros …` starts them
    (--ros-args only), with the parameters and recorder arguments gaas.launch.py gives them
    (run_description.py); each loop node exits by itself, then the recorder gets SIGINT, as the launch file's
    event handler does."""
    bag = tmp_path_factory.mktemp("foxglove") / "cs1.mcap"
    values = {"scenario": str(SCENARIO), "duration": "20", "record": str(bag)}
    domain = unique_domain()
    watch = Watch(domain)
    procs = {"recorder": ros2_run("recorder", {}, domain, args=recorder_arguments(values))}
    procs.update({name: ros2_run(name, parameters(values)[name], domain) for name in LOOP})
    try:
        codes = {name: procs[name].wait(600) for name in LOOP}     # hang guard only: they end by themselves
        codes["recorder"] = procs["recorder"].interrupt(600)
        reports = {n: watch.report(n, 30) for n in procs}
    finally:
        watch.close()
        for p in procs.values():
            if p.popen.poll() is None:
                p.stop()
    out = {n: p.output for n, p in procs.items()}
    assert codes == {n: 0 for n in procs}, out
    assert all(reports.values()), out
    assert all(reports[n].unacknowledged == [] for n in LOOP), reports     # every reader had it all
    published = delivered_counts(reports, LOOP)
    return Recording(bag, reports["interface"].relation["steps"], published, reports["recorder"].counts)


@pytest.fixture(scope="module")
def foxglove(recording):
    bag = recording.bag
    r = decode(bag, messages=True)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


@pytest.fixture(scope="module")
def rosbags_messages(recording):
    from rosbags.highlevel import AnyReader

    out: dict[str, list] = {}
    with AnyReader([recording.bag]) as reader:
        for conn, _, raw in reader.messages():
            out.setdefault(conn.topic, []).append(reader.deserialize(raw, conn.msgtype))
    return out


def plain(msg):
    """A rosbags message as the JSON decode.mjs prints (fields without the constants, arrays as lists,
    non-finite floats as None)."""
    if dataclasses.is_dataclass(msg):       # rosbags annotates constants and __msgtype__ as 'ClassVar[…]'
        return {f.name: plain(getattr(msg, f.name)) for f in dataclasses.fields(msg)
                if not str(f.type).startswith(("ClassVar", "typing.ClassVar"))}
    if hasattr(msg, "tolist"):
        msg = msg.tolist()
    if isinstance(msg, list):
        return [plain(v) for v in msg]
    if isinstance(msg, float) and not math.isfinite(msg):
        return None
    return msg


def test_foxglove_decodes_every_message_of_every_channel(recording, foxglove):
    from mcap.reader import make_reader
    from mcap_ros2.reader import read_ros2_messages

    bag, steps = recording.bag, recording.steps
    with open(bag, "rb") as f:
        summary = make_reader(f).get_summary()
    channels = {ch.topic: summary.schemas[ch.schema_id].name for ch in summary.channels.values()}
    assert {t: v["schema"] for t, v in foxglove["topics"].items()} == channels
    counts = {t: v["count"] for t, v in foxglove["topics"].items()}
    sent = {t: n for t, n in counts.items() if n}             # the statistics leave out empty channels
    assert sent == foxglove["statistics"]["channelMessageCounts"]
    assert sent == Counter(m.channel.topic for m in read_ros2_messages(str(bag)))
    assert len(counts) == 10 and counts == recording.recorded      # interface/model_mismatch empty: no disturbance
    assert counts["/interface/model_mismatch"] == 0
    # what the nodes report they published on each recorded topic (their exit reports) is what the file has
    assert counts == {t: recording.published.get(t, 0) for t in counts}, recording.published
    assert steps == 201 and all(counts[t] == steps for t in STEP_TOPICS)      # one message per step, 0..200
    assert counts["/abstract/jumps"] == jump_steps(20.0)      # only for the steps with jumps
    assert counts["/diagnostics"] >= 2                        # the interface's first and last at least


def test_foxglove_values_equal_rosbags(foxglove, rosbags_messages):
    fox = {t: m for t, m in foxglove["messages"].items() if m}
    assert fox.keys() == rosbags_messages.keys()
    for topic, msgs in rosbags_messages.items():
        assert len(fox[topic]) == len(msgs), topic
        for k, (a, b) in enumerate(zip(fox[topic], msgs)):
            assert a == plain(b), f"{topic} message {k}"


def test_foxglove_sees_the_scenario(foxglove):
    scenario = yaml.safe_load(SCENARIO.read_text())
    fox = foxglove["messages"]
    assert fox["/plant/state"][0]["position"] == scenario["initial"]["x"]
    assert fox["/abstract/state"][0]["position"] == scenario["initial"]["xhat"]
    assert [m["header"]["stamp"] for m in fox["/plant/state"][:3]] == [
        {"sec": 0, "nanosec": 0}, {"sec": 0, "nanosec": 100_000_000}, {"sec": 0, "nanosec": 200_000_000}]
    assert max(abs(m["position"][0]) for m in fox["/plant/input"]) <= scenario["input_bound"]


# --- the schema text --------------------------------------------------------------------------------------------

def test_schema_text_is_what_rosbag2_writes():
    """rosbag2_cpp LocalMessageDefinitionSource::get_full_text: the .msg files as they are, each dependency after
    "\n", 80 '=' and "MSG: " + the field type as written; a message's dependencies in sorted order, depth first."""
    def section(written: str, file_type: str) -> str:
        return f"\n{SEPARATOR}\nMSG: {written}\n" + msg_text(file_type)

    header = section("std_msgs/Header", "std_msgs/msg/Header") + section("builtin_interfaces/Time",
                                                                          "builtin_interfaces/msg/Time")
    assert full_definition("sensor_msgs/msg/JointState") == msg_text("sensor_msgs/msg/JointState") + header
    assert full_definition("diagnostic_msgs/msg/DiagnosticArray") == (
        msg_text("diagnostic_msgs/msg/DiagnosticArray")
        + section("diagnostic_msgs/DiagnosticStatus", "diagnostic_msgs/msg/DiagnosticStatus")  # same package
        + section("diagnostic_msgs/KeyValue", "diagnostic_msgs/msg/KeyValue") + header)
    assert full_definition("std_msgs/msg/Float64") == msg_text("std_msgs/msg/Float64")
    assert full_definition("rosgraph_msgs/msg/Clock") == msg_text("rosgraph_msgs/msg/Clock") + section(
        "builtin_interfaces/Time", "builtin_interfaces/msg/Time")


# --- negative check: the script fails on a schema Foxglove cannot parse ------------------------------------------

def _one_message_bag(path: Path, definition: str) -> None:
    from mcap.well_known import MessageEncoding, Profile, SchemaEncoding
    from mcap.writer import CompressionType, Writer
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState

    msg = JointState()
    msg.header.stamp.sec = 7
    msg.position = [1.5, -2.25]
    with open(path, "wb") as f:
        w = Writer(f, compression=CompressionType.ZSTD)
        w.start(profile=Profile.ROS2, library="test_foxglove")
        sid = w.register_schema("sensor_msgs/msg/JointState", SchemaEncoding.ROS2, definition.encode())
        cid = w.register_channel("/plant/state", MessageEncoding.CDR, sid)
        w.add_message(cid, 1, serialize_message(msg), 1, 1)
        w.finish()


def test_decoder_rejects_the_old_dependency_heading(tmp_path):
    good = full_definition("sensor_msgs/msg/JointState")
    old = good.replace("MSG: std_msgs/Header", "MSG: std_msgs/msg/Header")   # as gaas_ros wrote it before
    assert old != good
    _one_message_bag(tmp_path / "old.mcap", old)
    r = decode(tmp_path / "old.mcap")
    assert r.returncode == 1 and not r.stdout
    assert "channel /plant/state (schema sensor_msgs/msg/JointState): schema does not parse" in r.stderr
    assert "Expected 1 top level type definition for 'std_msgs/Header' but found 0" in r.stderr
    _one_message_bag(tmp_path / "good.mcap", good)
    r = decode(tmp_path / "good.mcap", messages=True)
    assert r.returncode == 0, r.stderr
    (m,) = json.loads(r.stdout)["messages"]["/plant/state"]
    assert m["header"]["stamp"] == {"sec": 7, "nanosec": 0} and m["position"] == [1.5, -2.25]


def test_decoder_rejects_a_file_that_is_not_mcap(tmp_path):
    (tmp_path / "x.mcap").write_bytes(b"not an mcap file")
    r = decode(tmp_path / "x.mcap")
    assert r.returncode == 1 and "not a readable indexed MCAP file" in r.stderr


# --- the layout ----------------------------------------------------------------------------------------------------

def _layout_leaves(node) -> list[str]:
    if isinstance(node, str):
        return [node]
    assert set(node) >= {"first", "second", "direction"} and node["direction"] in ("row", "column"), node
    return _layout_leaves(node["first"]) + _layout_leaves(node["second"])


DISTURBANCE_PANEL = "Plot!mismatch"     # its topic and its /diagnostics key exist only with a declared disturbance


def test_layout_is_a_foxglove_layout():
    layout = json.loads(LAYOUT.read_text())
    assert set(layout) >= {"configById", "layout", "globalVariables", "userNodes", "playbackConfig"}
    leaves = _layout_leaves(layout["layout"])
    assert sorted(leaves) == sorted(layout["configById"])       # every panel placed once, none missing
    types = Counter(pid.split("!")[0] for pid in leaves)
    assert set(types) <= PANEL_TYPES, set(types) - PANEL_TYPES
    assert types["Plot"] == 6 and types["DiagnosticSummary"] == 1 and types["DiagnosticStatusPanel"] == 1
    for pid, cfg in layout["configById"].items():
        if pid.startswith("Plot!"):
            assert cfg["xAxisVal"] == "timestamp" and cfg["paths"], pid
            for p in cfg["paths"]:
                assert p["enabled"] is True and p["timestampMethod"] == "receiveTime" and p["label"], (pid, p)


def test_layout_plots_fields_the_recording_has(foxglove):
    layout = json.loads(LAYOUT.read_text())
    scenario = yaml.safe_load(SCENARIO.read_text())
    fox = foxglove["messages"]
    plotted: dict[str, list[float]] = {}
    for pid, cfg in layout["configById"].items():
        if pid == DISTURBANCE_PANEL:    # case study 1 declares no disturbance: tests/ros/test_disturbance_live.py
            continue
        for p in cfg.get("paths", []):
            topic, tokens = parse_path(p["value"])
            assert topic in fox, f"{pid}: {p['value']!r}: no topic {topic} in the recording"
            per_message = [path_values(p["value"], m) for m in fox[topic]]
            if not any(t["key"] for t in tokens):                   # unfiltered: a value in every message
                assert all(len(v) == 1 for v in per_message), (pid, p["value"])
            values = [float(v) for vs in per_message for v in vs]  # Foxglove plots numeric strings as numbers
            assert values and all(math.isfinite(v) for v in values), (pid, p["value"])
            plotted[p["value"]] = values
    # y and ŷ are x[0] and x̂[0] (C = [1 0], Ĉ = [1] in case study 1), as the plant and planner publish them
    assert plotted["/plant/state.position[0]"] == [m["position"][0] for m in fox["/plant/state"]]
    assert plotted["/abstract/state.position[0]"] == [m["position"][0] for m in fox["/abstract/state"]]
    # ε and ±b as the interface reports them on /diagnostics, not constants of one scenario
    relation = '/diagnostics.status[:]{name=="gaas_ros: interface relation"}.values[:]'
    b = scenario["input_bound"]
    assert set(plotted[relation + '{key=="epsilon"}.value']) == {scenario["epsilon"]}
    assert set(plotted[relation + '{key=="input_bound"}.value']) == {b}
    assert set(plotted[relation + '{key=="input_bound"}.value.@negative']) == {-b}
    assert len([k for k in plotted if k.startswith("/diagnostics")]) == 3
    for pid, cfg in layout["configById"].items():
        topic = cfg.get("topicToRender") or cfg.get("topicPath")
        if topic is not None:
            assert foxglove["topics"][topic]["schema"] == "diagnostic_msgs/msg/DiagnosticArray", pid
        if pid.startswith("DiagnosticStatusPanel!"):
            assert any(s["name"] == cfg["selectedName"] and s["hardware_id"] == cfg["selectedHardwareId"]
                       for m in fox[topic] for s in m["status"]), pid
